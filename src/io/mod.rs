//! Outputs: per-step CSV, PNG plots and particle pictures (`plot`), VTK snapshot series (.vtu + .pvd), the snapshot store, and the
//! run directory that keeps a killed run from leaving files that look complete; text files read
//! whatever their encoding (`read_text`).

mod csv_out;
pub mod plot;
mod rundir;
#[cfg(test)]
pub(crate) mod scratch_dir;
mod snapshot;
mod text;
mod vtk;

pub use csv_out::StepCsv;
pub use rundir::{io_message, is_run_output, RunDir, RunDirError, RunStatus, LOCK_FILE};
pub use snapshot::{field_value, Frame, SnapshotReader, SnapshotWriter, FIELDS};
pub use text::read_text;
pub use vtk::{write_frame_vtu, write_pvd, write_vtu};
