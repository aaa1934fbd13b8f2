//! Per-step CSV of time, tool position, forces and energies (through the csv crate).

use crate::sim::StepStats;
use std::path::Path;

pub struct StepCsv {
    w: csv::Writer<std::fs::File>,
}

pub const HEADER: &[&str] = &[
    "step",
    "time_s",
    "dt_s",
    "tool_x_m",
    "tool_y_m",
    "tool_z_m",
    "cutting_force_N",
    "normal_force_N",
    "passive_force_N",
    "kinetic_energy_J",
    "internal_energy_J",
    "plastic_work_J",
    "contact_energy_J",
    "friction_work_J",
    "external_work_J",
    "max_temperature_K",
    "max_von_mises_Pa",
    "max_pressure_Pa",
    "particles_in_contact",
];

impl StepCsv {
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut w = csv::Writer::from_path(path).map_err(std::io::Error::other)?;
        w.write_record(HEADER).map_err(std::io::Error::other)?;
        Ok(StepCsv { w })
    }

    pub fn row(&mut self, s: &StepStats) -> std::io::Result<()> {
        let f = |v: f64| format!("{v:.9e}");
        self.w
            .write_record([
                s.step.to_string(),
                f(s.time),
                f(s.dt),
                f(s.tool_position.x),
                f(s.tool_position.y),
                f(s.tool_position.z),
                f(s.tool_force.x),
                f(s.tool_force.y),
                f(s.tool_force.z),
                f(s.kinetic),
                f(s.internal),
                f(s.plastic),
                f(s.contact),
                f(s.friction),
                f(s.external),
                f(s.max_temperature),
                f(s.max_von_mises),
                f(s.max_pressure),
                s.particles_in_contact.to_string(),
            ])
            .map_err(std::io::Error::other)
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}
