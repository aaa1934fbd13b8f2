//! Rigid tools: triangle meshes with signed-distance queries, parametric shapes, mesh import.

mod mesh;
pub mod nose_section;
mod parametric;
mod stl;

pub mod grain;

pub use mesh::{Contact, TriMesh};
pub use parametric::{box_mesh, grain_mesh, wedge_mesh, wedge_profile};
pub use stl::{load_stl, write_stl};
