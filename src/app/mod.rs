//! The Bevy workbench (issue 4, in progress). Built only with `--features workbench`.

pub mod screenshot;
