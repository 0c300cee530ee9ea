//! Triangle meshes from OBJ files (user-supplied houses, e.g. converted Matterport3D scans, and
//! the procedural houses), turned z-up and scaled to metres.

use std::path::Path;

use crate::config::environment::UpAxis;

/// A triangle mesh in metres, z up.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    /// Vertex positions [m].
    pub vertices: Vec<[f64; 3]>,
    /// Triangles, as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Axis-aligned bounds (min, max).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for i in 0..3 {
                lo[i] = lo[i].min(v[i]);
                hi[i] = hi[i].max(v[i]);
            }
        }
        (lo, hi)
    }
}

/// Why a mesh could not be read or used: its file where there is one, the line where its text
/// is at fault, and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshError {
    /// The mesh file.
    pub path: Option<std::path::PathBuf>,
    /// The 1-based line of the file or text.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl MeshError {
    /// An error of the mesh as a whole.
    pub fn new(message: impl Into<String>) -> Self {
        Self { path: None, line: None, message: message.into() }
    }

    /// An error at `line` of the text.
    pub fn at_line(line: usize, message: impl Into<String>) -> Self {
        Self { path: None, line: Some(line), message: message.into() }
    }

    /// The same error, in the file `path`.
    pub fn in_file(self, path: &Path) -> Self {
        Self { path: Some(path.to_path_buf()), ..self }
    }
}

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(path) = &self.path {
            write!(f, "{}: ", path.display())?;
        }
        if let Some(line) = self.line {
            write!(f, "line {line}: ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for MeshError {}

/// Reads an OBJ: `v x y z` vertices and `f` faces (polygons are fanned into triangles; `v/vt/vn`
/// and negative indices are understood; other statements are ignored).
pub fn read_obj(path: &Path, up: UpAxis, scale: f64) -> Result<TriMesh, MeshError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        MeshError::new(match e.kind() {
            std::io::ErrorKind::NotFound => "no such mesh file".to_string(),
            _ => e.to_string(),
        })
        .in_file(path)
    })?;
    parse_obj(&text, up, scale).map_err(|e| e.in_file(path))
}

/// Parses OBJ `text` (vertices and faces; faces of more than three corners fanned), `up` turned to z, scaled to metres.
pub fn parse_obj(text: &str, up: UpAxis, scale: f64) -> Result<TriMesh, MeshError> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let line_no = number + 1;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let coords: Vec<f64> = words
                    .take(3)
                    .map(|w| {
                        w.parse::<f64>().map_err(|_| MeshError::at_line(line_no, format!("{w:?} is not a number")))
                    })
                    .collect::<Result<_, _>>()?;
                let [x, y, z] = <[f64; 3]>::try_from(coords)
                    .map_err(|_| MeshError::at_line(line_no, "a vertex needs x, y and z"))?;
                let (x, y, z) = match up {
                    UpAxis::Z => (x, y, z),
                    // y up → z up: (x, y, z) ↦ (x, −z, y).
                    UpAxis::Y => (x, -z, y),
                };
                vertices.push([x * scale, y * scale, z * scale]);
            }
            Some("f") => {
                let indices: Vec<u32> = words
                    .map(|w| {
                        let first = w.split('/').next().unwrap_or("");
                        let i: i64 = first
                            .parse()
                            .map_err(|_| MeshError::at_line(line_no, format!("{w:?} is not a vertex index")))?;
                        let resolved = if i < 0 { vertices.len() as i64 + i } else { i - 1 };
                        if resolved < 0 || resolved >= vertices.len() as i64 {
                            return Err(MeshError::at_line(
                                line_no,
                                format!("vertex {i} does not exist ({} so far)", vertices.len()),
                            ));
                        }
                        Ok(resolved as u32)
                    })
                    .collect::<Result<_, _>>()?;
                if indices.len() < 3 {
                    return Err(MeshError::at_line(line_no, "a face needs at least 3 vertices"));
                }
                for k in 1..indices.len() - 1 {
                    triangles.push([indices[0], indices[k], indices[k + 1]]);
                }
            }
            _ => {}
        }
    }
    if triangles.is_empty() {
        return Err(MeshError::new("the mesh has no faces"));
    }
    Ok(TriMesh { vertices, triangles })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_faces_polygons_slashes_and_negative_indices() {
        let text = "# a square and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\nv \
            0 0 1\nf -1 1 2\n";
        let m = parse_obj(text, UpAxis::Z, 2.0).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [4, 0, 1]]);
        assert_eq!(m.vertices[2], [2.0, 2.0, 0.0]);
        let y_up = parse_obj("v 1 2 3\nv 0 0 0\nv 1 0 0\nf 1 2 3\n", UpAxis::Y, 1.0).unwrap();
        assert_eq!(y_up.vertices[0], [1.0, -3.0, 2.0]);
    }

    #[test]
    fn malformed_and_empty_meshes_are_clear_errors() {
        assert_eq!(
            parse_obj("v 0 0 zero\n", UpAxis::Z, 1.0).unwrap_err().to_string(),
            "line 1: \"zero\" is not a number"
        );
        assert_eq!(
            parse_obj("v 0 0 0\nf 1 2 3\n", UpAxis::Z, 1.0).unwrap_err(),
            MeshError::at_line(2, "vertex 2 does not exist (1 so far)")
        );
        assert_eq!(parse_obj("# nothing\nv 0 0 0\n", UpAxis::Z, 1.0).unwrap_err().to_string(), "the mesh has no faces");
        let missing = read_obj(Path::new("/nonexistent/house.obj"), UpAxis::Z, 1.0).unwrap_err();
        assert_eq!(missing.to_string(), "/nonexistent/house.obj: no such mesh file");
        assert_eq!(missing.path.as_deref(), Some(Path::new("/nonexistent/house.obj")));
    }
}
