//! The demonstration dataset on disk: one Parquet file with one row per control step, and a
//! JSON metadata file beside it (`demonstrations.parquet` + `demonstrations.json`).
//!
//! Columns (docs/datasets.md):
//!
//! | column | type | meaning |
//! |---|---|---|
//! | `episode_id` | u64 | unique per episode in the file |
//! | `step` | u32 | control step within the episode, from 0 |
//! | `expert_id` | str | the expert that acted (`small_quad`, `large_quad`, `wheeled`) |
//! | `robot_group` | str | the same group, as the config spells it (`SmallQuad`) |
//! | `robot_kind` | str | `Quadruped` or `Wheeled` |
//! | `embodiment_id` | u64 | the template sample the robot was |
//! | `level` | u32 | curriculum level of the subfield |
//! | `success` | bool | whether the episode ended at the goal |
//! | one list column per observation slice | list<f32> | `goal` (2), `proprioception` (30), … |
//! | `action` | list<f32> | the unified 14-d action taken at this step |
//! | `action_mask` | list<bool> | which of the 14 dimensions this robot uses |
//!
//! With the paper's sizes the observation slices are `goal` (2), `proprioception` (30),
//! `history` (220) and `laser` (128).

use std::io::Cursor;
use std::path::{Path, PathBuf};

use polars::prelude::*;
use serde::{Deserialize, Serialize};

use xnav_core::config::robot::RobotGroup;
use xnav_core::fsutil::write_atomic;
use xnav_core::task::demos::{DemoEpisode, DemoSet};
use xnav_core::task::layout::{Layout, unified_action_layout};

/// The `format` a dataset's metadata names; another is refused.
pub const FORMAT: &str = "xnav-demonstrations-1";

/// The dataset's file name in its folder; `run`, `collect`, `train policy` and `verify` all use it.
pub const DATASET_FILE: &str = "demonstrations.parquet";

/// A problem with a dataset file, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct DataError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong with it, or what reading or writing it said.
    pub message: String,
}

fn error(path: &Path, message: impl std::fmt::Display) -> DataError {
    DataError { path: path.to_path_buf(), message: message.to_string() }
}

/// One observation slice as the dataset stores it: its name and width.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SliceMeta {
    /// The slice's name in the layout (`goal`, `laser`, …), also its column's.
    pub name: String,
    /// Values per step.
    pub len: usize,
}

/// What one expert contributed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpertContribution {
    /// The expert's group (`wheeled`, `small_quad`, `large_quad`).
    pub expert_id: String,
    /// FNV-1a of the expert policy's files (`policy.json`, `model.bpk`).
    pub checkpoint_hash: String,
    /// The curriculum level it was collected at.
    pub level: u32,
    /// Episodes screened.
    pub episodes_run: usize,
    /// Of those, successful.
    pub successes: usize,
    /// Episodes written to the dataset.
    pub kept: usize,
    /// Steps of the kept episodes.
    pub steps: usize,
}

/// The metadata file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetMeta {
    /// [`FORMAT`].
    pub format: String,
    /// The unified observation's slices, in order.
    pub observation_slices: Vec<SliceMeta>,
    /// Width of the unified action.
    pub action_size: usize,
    /// Episodes in the file.
    pub episodes: usize,
    /// Steps in the file, one row each.
    pub steps: usize,
    /// What each expert contributed.
    pub experts: Vec<ExpertContribution>,
    /// The command line that collected it.
    pub command: String,
    /// The experiment's resolved settings (RON) the dataset was collected under.
    pub resolved_config: String,
}

impl DatasetMeta {
    /// The slices of `layout`, as the metadata records them.
    pub fn slices_of(layout: &Layout) -> Vec<SliceMeta> {
        layout.slices.iter().map(|s| SliceMeta { name: s.name.to_string(), len: s.len }).collect()
    }
}

/// The metadata file that belongs to a dataset file.
pub fn meta_path(parquet: &Path) -> PathBuf {
    parquet.with_extension("json")
}

fn list_f32(name: &str, rows: usize, width: usize, values: impl Fn(usize) -> Vec<f32>) -> Column {
    let mut b = ListPrimitiveChunkedBuilder::<Float32Type>::new(name.into(), rows, rows * width, DataType::Float32);
    for r in 0..rows {
        b.append_slice(&values(r));
    }
    b.finish().into_series().into_column()
}

/// Writes the dataset and its metadata, each through a temporary file and a rename.
pub fn write(path: &Path, set: &DemoSet, meta: &DatasetMeta) -> Result<(), DataError> {
    let d = set.observation_size();
    let a = unified_action_layout().size();
    let rows: Vec<(usize, usize)> =
        set.episodes.iter().enumerate().flat_map(|(e, ep)| (0..ep.steps()).map(move |t| (e, t))).collect();
    let n = rows.len();
    let ep = |r: usize| &set.episodes[rows[r].0];
    let mut columns = vec![
        Column::new("episode_id".into(), rows.iter().map(|&(e, _)| set.episodes[e].episode_id).collect::<Vec<u64>>()),
        Column::new("step".into(), rows.iter().map(|&(_, t)| t as u32).collect::<Vec<u32>>()),
        Column::new("expert_id".into(), (0..n).map(|r| ep(r).expert_id.as_str()).collect::<Vec<&str>>()),
        Column::new("robot_group".into(), (0..n).map(|r| format!("{:?}", ep(r).group)).collect::<Vec<String>>()),
        Column::new("robot_kind".into(), (0..n).map(|r| format!("{:?}", ep(r).kind())).collect::<Vec<String>>()),
        Column::new("embodiment_id".into(), (0..n).map(|r| ep(r).embodiment_id).collect::<Vec<u64>>()),
        Column::new("level".into(), (0..n).map(|r| ep(r).level).collect::<Vec<u32>>()),
        Column::new("success".into(), (0..n).map(|r| ep(r).success).collect::<Vec<bool>>()),
    ];
    for slice in &set.observation.slices {
        columns.push(list_f32(slice.name, n, slice.len, |r| {
            let (e, t) = rows[r];
            let row = &set.episodes[e].observations[t * d..(t + 1) * d];
            row[slice.start..slice.start + slice.len].to_vec()
        }));
    }
    columns.push(list_f32("action", n, a, |r| {
        let (e, t) = rows[r];
        set.episodes[e].actions[t * a..(t + 1) * a].to_vec()
    }));
    let mut mask = ListBooleanChunkedBuilder::new("action_mask".into(), n, n * a);
    for r in 0..n {
        mask.append_iter(ep(r).action_mask().into_iter().map(Some));
    }
    columns.push(mask.finish().into_series().into_column());
    let mut df = DataFrame::new(n, columns).map_err(|e| error(path, e))?;
    let mut bytes = Cursor::new(Vec::new());
    ParquetWriter::new(&mut bytes).finish(&mut df).map_err(|e| error(path, e))?;
    write_atomic(path, bytes.get_ref()).map_err(|e| error(path, e))?;
    let meta_file = meta_path(path);
    write_atomic(&meta_file, serde_json::to_string_pretty(meta).expect("serializes").as_bytes())
        .map_err(|e| error(&meta_file, e))
}

/// The metadata beside dataset `path`, its format checked.
pub fn read_meta(path: &Path) -> Result<DatasetMeta, DataError> {
    let meta_file = meta_path(path);
    let text = std::fs::read_to_string(&meta_file)
        .map_err(|e| error(&meta_file, format!("{e} (every dataset has its metadata file beside it)")))?;
    let meta: DatasetMeta = serde_json::from_str(&text).map_err(|e| error(&meta_file, e))?;
    if meta.format != FORMAT {
        return Err(error(&meta_file, format!("format {:?} is not a demonstration dataset ({FORMAT})", meta.format)));
    }
    Ok(meta)
}

fn read_frame(path: &Path) -> Result<DataFrame, DataError> {
    read_parquet(path)
}

/// The Parquet file at `path` as a frame. polars' reader panics on some damaged files (a bad
/// thrift footer, a page shorter than its header says: found by `tests/fuzz.rs`); that is an
/// error here, like any other unreadable file.
pub(crate) fn read_parquet(path: &Path) -> Result<DataFrame, DataError> {
    let file = std::fs::File::open(path).map_err(|e| error(path, e))?;
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| ParquetReader::new(file).finish())) {
        Ok(result) => result.map_err(|e| error(path, format!("not a readable Parquet file: {e}"))),
        Err(panic) => {
            let why = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(error(path, format!("not a readable Parquet file (the reader failed: {why})")))
        }
    }
}

fn column<'a>(df: &'a DataFrame, path: &Path, name: &str) -> Result<&'a Column, DataError> {
    df.column(name).map_err(|_| error(path, format!("has no column {name:?}; columns: {:?}", df.get_column_names())))
}

/// A list<f32> column as one flat vector, checking that every row holds `width` values.
fn flat_f32(df: &DataFrame, path: &Path, name: &str, width: usize) -> Result<Vec<f32>, DataError> {
    let col = column(df, path, name)?;
    let list =
        col.list().map_err(|_| error(path, format!("column {name:?} is {}, expected a list of f32", col.dtype())))?;
    let mut out = Vec::with_capacity(df.height() * width);
    for (row, item) in list.amortized_iter().enumerate() {
        let Some(item) = item else { return Err(error(path, format!("column {name:?} is empty in row {row}"))) };
        let series = item.as_ref();
        if series.len() != width {
            return Err(error(
                path,
                format!("column {name:?} holds {} values in row {row}, expected {width}", series.len()),
            ));
        }
        let values =
            series.f32().map_err(|_| error(path, format!("column {name:?} holds {}, expected f32", series.dtype())))?;
        out.extend(values.iter().map(|v| v.unwrap_or(f32::NAN)));
    }
    Ok(out)
}

fn values<'a, T: PolarsDataType>(
    df: &'a DataFrame,
    path: &Path,
    name: &str,
    get: impl Fn(&'a Series) -> PolarsResult<&'a ChunkedArray<T>>,
) -> Result<&'a ChunkedArray<T>, DataError> {
    let col = column(df, path, name)?;
    get(col.as_materialized_series()).map_err(|_| error(path, format!("column {name:?} has type {}", col.dtype())))
}

fn group_named(name: &str) -> Option<RobotGroup> {
    RobotGroup::ALL.into_iter().find(|g| format!("{g:?}") == name)
}

/// Reads a dataset collected for `expected` (the experiment's unified observation layout). A
/// dataset of another layout is rejected, naming the slice and both sizes.
pub fn read(path: &Path, expected: &Layout) -> Result<(DemoSet, DatasetMeta), DataError> {
    let meta = read_meta(path)?;
    let want = DatasetMeta::slices_of(expected);
    if meta.observation_slices != want {
        let detail = want
            .iter()
            .zip(&meta.observation_slices)
            .find(|(w, h)| w != h)
            .map(|(w, h)| {
                format!(
                    "slice {:?} has {} values in the dataset where this experiment's unified space has {:?} with {}",
                    h.name, h.len, w.name, w.len
                )
            })
            .unwrap_or_else(|| {
                format!(
                    "{} observation slices in the dataset, {} in this experiment",
                    meta.observation_slices.len(),
                    want.len()
                )
            });
        return Err(error(
            path,
            format!(
                "the dataset's observations do not match the experiment: {detail}; collect the demonstrations again \
                    for this experiment"
            ),
        ));
    }
    let a = unified_action_layout().size();
    if meta.action_size != a {
        return Err(error(path, format!("actions have {} dimensions, the unified action has {a}", meta.action_size)));
    }
    let df = read_frame(path)?;
    let n = df.height();
    let slices: Vec<Vec<f32>> =
        expected.slices.iter().map(|s| flat_f32(&df, path, s.name, s.len)).collect::<Result<_, _>>()?;
    let actions = flat_f32(&df, path, "action", a)?;
    let episode_id = values(&df, path, "episode_id", |s| s.u64())?;
    let step = values(&df, path, "step", |s| s.u32())?;
    let expert_id = values(&df, path, "expert_id", |s| s.str())?;
    let group = values(&df, path, "robot_group", |s| s.str())?;
    let embodiment = values(&df, path, "embodiment_id", |s| s.u64())?;
    let level = values(&df, path, "level", |s| s.u32())?;
    let success = values(&df, path, "success", |s| s.bool())?;
    let d = expected.size();
    let mut episodes: Vec<DemoEpisode> = Vec::new();
    for r in 0..n {
        let id = episode_id.get(r).unwrap_or_default();
        let t = step.get(r).unwrap_or_default() as usize;
        if t == 0 {
            let name = group.get(r).unwrap_or_default();
            let g = group_named(name).ok_or_else(|| {
                error(path, format!("row {r}: unknown robot_group {name:?} (known: SmallQuad, LargeQuad, Wheeled)"))
            })?;
            episodes.push(DemoEpisode {
                episode_id: id,
                expert_id: expert_id.get(r).unwrap_or_default().to_string(),
                group: g,
                embodiment_id: embodiment.get(r).unwrap_or_default(),
                level: level.get(r).unwrap_or_default(),
                success: success.get(r).unwrap_or_default(),
                final_goal_distance: f64::NAN,
                observations: Vec::new(),
                actions: Vec::new(),
            });
        }
        let Some(episode) = episodes.last_mut().filter(|e| e.episode_id == id && e.steps() == t) else {
            return Err(error(
                path,
                format!(
                    "row {r}: episode {id} step {t} is out of order (rows must run step 0, 1, … within each episode)"
                ),
            ));
        };
        for (slice, values) in expected.slices.iter().zip(&slices) {
            episode.observations.extend_from_slice(&values[r * slice.len..(r + 1) * slice.len]);
        }
        debug_assert_eq!(episode.observations.len(), (t + 1) * d);
        episode.actions.extend_from_slice(&actions[r * a..(r + 1) * a]);
    }
    Ok((DemoSet { observation: expected.clone(), episodes }, meta))
}

/// Summary statistics of one column or slice.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SliceStats {
    /// The slice or column.
    pub name: String,
    /// Values per step.
    pub len: usize,
    /// Mean over every finite value of every step.
    pub mean: f64,
    /// Standard deviation, likewise.
    pub std: f64,
    /// The smallest finite value.
    pub min: f64,
    /// The largest finite value.
    pub max: f64,
}

/// What `dataset info` shows of a dataset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetInfo {
    /// The Parquet file.
    pub file: String,
    /// Rows, one per step.
    pub rows: usize,
    /// Episodes, counted from the rows' episode ids.
    pub episodes: usize,
    /// Of those, the ones that ended at the goal.
    pub successful_episodes: usize,
    /// From the metadata.
    pub experts: Vec<ExpertContribution>,
    /// Each observation slice's statistics, then the action's.
    pub slices: Vec<SliceStats>,
}

fn stats(name: &str, len: usize, values: &[f32]) -> SliceStats {
    let finite: Vec<f64> = values.iter().filter(|v| v.is_finite()).map(|&v| f64::from(v)).collect();
    let n = finite.len().max(1) as f64;
    let mean = finite.iter().sum::<f64>() / n;
    let var = finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    SliceStats {
        name: name.into(),
        len,
        mean,
        std: var.sqrt(),
        min: finite.iter().copied().fold(f64::INFINITY, f64::min),
        max: finite.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

/// Counts and per-slice statistics, from the file and its metadata alone.
pub fn info(path: &Path) -> Result<DatasetInfo, DataError> {
    let meta = read_meta(path)?;
    let df = read_frame(path)?;
    let mut slices = Vec::new();
    for s in &meta.observation_slices {
        slices.push(stats(&s.name, s.len, &flat_f32(&df, path, &s.name, s.len)?));
    }
    let actions = flat_f32(&df, path, "action", meta.action_size)?;
    let mask_col = column(&df, path, "action_mask")?;
    let mask = mask_col.list().map_err(|_| error(path, "column \"action_mask\" is not a list"))?;
    let mut used = Vec::new();
    for (row, item) in mask.amortized_iter().enumerate() {
        let item = item.ok_or_else(|| error(path, format!("column \"action_mask\" is empty in row {row}")))?;
        let series = item.as_ref();
        let bools = series.bool().map_err(|_| error(path, "column \"action_mask\" does not hold booleans"))?;
        for (k, m) in bools.iter().enumerate() {
            if m == Some(true) {
                used.push(actions[row * meta.action_size + k]);
            }
        }
    }
    slices.push(stats("action (masked)", meta.action_size, &used));
    let success = values(&df, path, "success", |s| s.bool())?;
    let step = values(&df, path, "step", |s| s.u32())?;
    let starts: Vec<usize> = (0..df.height()).filter(|&r| step.get(r) == Some(0)).collect();
    Ok(DatasetInfo {
        file: path.display().to_string(),
        rows: df.height(),
        episodes: starts.len(),
        successful_episodes: starts.iter().filter(|&&r| success.get(r) == Some(true)).count(),
        experts: meta.experts,
        slices,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use xnav_core::task::layout::Layout;

    fn layout() -> Layout {
        Layout::from_terms(&[("goal", 2), ("laser", 3)])
    }

    fn episode(id: u64, group: RobotGroup, steps: usize) -> DemoEpisode {
        let d = layout().size();
        DemoEpisode {
            episode_id: id,
            expert_id: group.snake_name().into(),
            group,
            embodiment_id: 40 + id,
            level: 2,
            success: id.is_multiple_of(2),
            final_goal_distance: f64::NAN,
            observations: (0..steps * d).map(|i| (id * 100 + i as u64) as f32 * 0.5).collect(),
            actions: (0..steps * 14).map(|i| (i as f32).sin()).collect(),
        }
    }

    fn meta(layout: &Layout) -> DatasetMeta {
        DatasetMeta {
            format: FORMAT.into(),
            observation_slices: DatasetMeta::slices_of(layout),
            action_size: 14,
            episodes: 2,
            steps: 7,
            experts: Vec::new(),
            command: "test".into(),
            resolved_config: String::new(),
        }
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xnav-data-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir.join("demonstrations.parquet")
    }

    #[test]
    fn a_written_dataset_reads_back_unchanged() {
        let path = temp("roundtrip");
        let set = DemoSet {
            observation: layout(),
            episodes: vec![episode(0, RobotGroup::Wheeled, 3), episode(1, RobotGroup::SmallQuad, 4)],
        };
        write(&path, &set, &meta(&layout())).unwrap();
        let (back, m) = read(&path, &layout()).unwrap();
        assert_eq!(m, meta(&layout()));
        assert_eq!(back.episodes.len(), 2);
        for (a, b) in set.episodes.iter().zip(&back.episodes) {
            assert_eq!(
                (a.episode_id, &a.expert_id, a.group, a.embodiment_id, a.level, a.success),
                (b.episode_id, &b.expert_id, b.group, b.embodiment_id, b.level, b.success)
            );
            assert_eq!(a.observations, b.observations);
            assert_eq!(a.actions, b.actions);
        }
        let info = info(&path).unwrap();
        assert_eq!((info.rows, info.episodes, info.successful_episodes), (7, 2, 1));
        let goal = &info.slices[0];
        assert_eq!((goal.name.as_str(), goal.len), ("goal", 2));
        // The masked action statistics see 2 values per wheeled step and 12 per quadruped step.
        let expected: Vec<f32> = (0..3 * 14)
            .filter(|i| i % 14 < 2)
            .chain((0..4 * 14).filter(|i| i % 14 >= 2))
            .map(|i| (i as f32).sin())
            .collect();
        let max = expected.iter().copied().fold(f32::MIN, f32::max);
        assert_eq!(info.slices.last().unwrap().max, f64::from(max));
        let _ = std::fs::remove_dir_all(path.parent().unwrap());
    }

    #[test]
    fn a_dataset_of_another_layout_is_rejected_naming_the_slice() {
        let path = temp("layout");
        let set = DemoSet { observation: layout(), episodes: vec![episode(0, RobotGroup::Wheeled, 2)] };
        write(&path, &set, &meta(&layout())).unwrap();
        let other = Layout::from_terms(&[("goal", 2), ("laser", 128)]);
        let e = read(&path, &other).unwrap_err().to_string();
        assert!(
            e.contains("demonstrations.parquet") && e.contains("\"laser\" has 3 values") && e.contains("with 128"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(path.parent().unwrap());
    }

    #[test]
    fn rows_of_the_wrong_width_are_rejected_with_the_row() {
        let path = temp("width");
        // The metadata claims 3 laser values; the rows hold 4.
        let wide = Layout::from_terms(&[("goal", 2), ("laser", 4)]);
        let mut e = episode(0, RobotGroup::Wheeled, 2);
        e.observations = vec![0.0; 2 * 6];
        write(&path, &DemoSet { observation: wide, episodes: vec![e] }, &meta(&layout())).unwrap();
        let err = read(&path, &layout()).unwrap_err().to_string();
        assert!(err.contains("column \"laser\" holds 4 values in row 0, expected 3"), "{err}");
        let _ = std::fs::remove_dir_all(path.parent().unwrap());
    }

    #[test]
    fn a_missing_metadata_file_is_named() {
        let path = temp("nometa");
        let err = read(&path, &layout()).unwrap_err().to_string();
        assert!(err.contains("demonstrations.json") && err.contains("metadata"), "{err}");
    }
}
