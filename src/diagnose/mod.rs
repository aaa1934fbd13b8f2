//! The diagnosis: where simulation and recording disagree (compare), and later what physics was
//! left out. Headless; the workbench only shows it.

pub mod bench;
pub mod catalogue;
pub mod compare;
pub mod comparison;
pub mod deciding_cut;
pub mod diagnosis;
pub mod margins;
pub mod nose_study;
pub mod pooling;
pub mod rank;
pub mod real;
pub mod refit;
pub mod report;
pub mod series;
pub mod simulate;
pub mod synth;
pub mod verdict_report;
