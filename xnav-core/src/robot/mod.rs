//! Robots independent of the simulator: the concrete [`model::RobotModel`], built from a fixed
//! robot file, a template sample (Table I, eq. 2) or a URDF.

pub mod model;
pub mod sample;
pub mod stance;
pub mod urdf;

use std::path::Path;

use crate::config::robot::RobotFile;
pub use model::RobotModel;

/// A robot file turned into one concrete model: the robot itself, or a template's template robot.
/// `ron_dir` is the folder of the RON file (URDF paths are relative to it).
pub fn model_of(name: &str, file: &RobotFile, ron_dir: &Path) -> Result<(RobotModel, Vec<String>), urdf::UrdfError> {
    Ok(match file {
        RobotFile::Quadruped(r) => (model::quadruped_from_body(name, &r.body), Vec::new()),
        RobotFile::Wheeled(r) => (model::wheeled_from_body(name, &r.body), Vec::new()),
        RobotFile::QuadrupedTemplate(t) => (model::quadruped_from_body(name, &t.template), Vec::new()),
        RobotFile::WheeledTemplate(t) => (model::wheeled_from_body(name, &t.template), Vec::new()),
        RobotFile::Urdf(u) => {
            let import = urdf::import(name, u, ron_dir)?;
            (import.model, import.warnings)
        }
    })
}

/// Sample `index` of a template as a concrete model, or `None` when the file is not a template.
pub fn sampled_model(name: &str, file: &RobotFile, seed: u64, index: usize) -> Option<RobotModel> {
    match file {
        RobotFile::QuadrupedTemplate(t) => {
            let (_, body) = sample::sample_quadruped(name, t, seed, index);
            Some(model::quadruped_from_body(&format!("{name}#{index}"), &body))
        }
        RobotFile::WheeledTemplate(t) => {
            let (_, body) = sample::sample_wheeled(name, t, seed, index);
            Some(model::wheeled_from_body(&format!("{name}#{index}"), &body))
        }
        _ => None,
    }
}
