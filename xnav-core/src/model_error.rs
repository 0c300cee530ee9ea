//! Why a robot or a house could not be built from its files: the file's name and the typed
//! error underneath, which callers wrap with `#[from]`.

use crate::robot::urdf::UrdfError;
use crate::world::mesh::MeshError;

/// Why a robot or a house could not be built from its files.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A robot's URDF, or a file it names, could not be read or turned into a model.
    #[error("robot {robot}: {source}")]
    Robot {
        /// The robot, as it was named (a name or a path).
        robot: String,
        /// What is wrong with it.
        source: UrdfError,
    },
    /// A house's mesh could not be read or built.
    #[error("house {house}: {source}")]
    House {
        /// The house, as it was named.
        house: String,
        /// What is wrong with its mesh.
        source: MeshError,
    },
}
