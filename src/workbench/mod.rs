//! The workbench's engine-free model: what the Bevy app (issue 4) shows and edits, kept out
//! of the engine so that it is tested without it. Fields with units and colour maps, the
//! timeline of kept frames with a memory budget that spills to disk, and probes that follow
//! particles and record their history.

pub mod camera;
pub mod fields;
pub mod probes;
pub mod render;
pub mod shell;
pub mod timeline;
pub mod worker;
