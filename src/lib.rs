//! swarf: SPH simulation of chip formation in ultra-precision cutting and single-grain scratching.
//!
//! The physics core (`scenario`, `material`, `sim`, `tool`, `io`) has no engine dependencies.

#[cfg(feature = "workbench")]
pub mod app;
pub mod batch;
pub mod bench;
pub mod diagnose;
pub mod io;
pub mod material;
pub mod recording;
pub mod run;
pub mod scenario;
pub mod sim;
pub mod tool;
pub mod units;
pub mod validation;
pub mod workbench;
