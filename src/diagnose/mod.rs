//! The diagnosis: where simulation and recording disagree (compare), and later what physics was
//! left out. Headless; the workbench only shows it.

pub mod compare;
pub mod report;
pub mod simulate;
