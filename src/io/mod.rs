//! Outputs: per-step CSV, VTK snapshot series (.vtu + .pvd), the snapshot store, and the
//! run directory that keeps a killed run from leaving files that look complete.

mod csv_out;
mod rundir;
mod snapshot;
mod vtk;

pub use csv_out::StepCsv;
pub use rundir::{RunDir, RunStatus};
pub use snapshot::{Frame, SnapshotReader, SnapshotWriter, FIELDS};
pub use vtk::{write_frame_vtu, write_pvd, write_vtu};
