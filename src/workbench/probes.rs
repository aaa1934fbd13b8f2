//! Probes: markers that follow a material particle and record its history.

use crate::io::Frame;
use crate::sim::Particles;
use glam::DVec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeSample {
    pub time: f64,
    pub position: DVec3,
    /// von Mises stress (Pa).
    pub von_mises: f64,
    pub plastic_strain: f64,
    /// Temperature (K).
    pub temperature: f64,
}

#[derive(Debug, Clone)]
pub struct Probe {
    /// The particle's stable id.
    pub id: u32,
    pub history: Vec<ProbeSample>,
}

impl Probe {
    pub fn new(id: u32) -> Self {
        Probe {
            id,
            history: Vec::new(),
        }
    }

    /// Record the probe's particle from a kept frame (frames are in id order).
    pub fn record_frame(&mut self, f: &Frame) {
        let i = self.id as usize;
        let (Some(x), Some(vm), Some(ep), Some(t)) = (
            f.positions.get(i),
            f.values[0].get(i),
            f.values[1].get(i),
            f.values[3].get(i),
        ) else {
            return;
        };
        self.history.push(ProbeSample {
            time: f.time,
            position: DVec3::new(x[0] as f64, x[1] as f64, x[2] as f64),
            von_mises: *vm as f64,
            plastic_strain: *ep as f64,
            temperature: *t as f64,
        });
    }
}

#[derive(Debug, Clone, Default)]
pub struct Probes {
    pub probes: Vec<Probe>,
}

impl Probes {
    /// Place a probe on the particle nearest `point` (a click in the viewport); returns its id.
    pub fn place_nearest(&mut self, p: &Particles, point: DVec3) -> Option<u32> {
        let i = (0..p.len()).min_by(|&a, &b| {
            p.x[a]
                .distance_squared(point)
                .total_cmp(&p.x[b].distance_squared(point))
        })?;
        let id = p.id[i];
        if !self.probes.iter().any(|pr| pr.id == id) {
            self.probes.push(Probe::new(id));
        }
        Some(id)
    }

    pub fn remove(&mut self, id: u32) -> bool {
        let before = self.probes.len();
        self.probes.retain(|p| p.id != id);
        self.probes.len() != before
    }

    /// Record every probe's particle at `time` (particles may have been re-sorted).
    pub fn record(&mut self, p: &Particles, time: f64) {
        if self.probes.is_empty() {
            return;
        }
        let order = p.index_of_ids();
        for probe in &mut self.probes {
            let i = order[probe.id as usize] as usize;
            probe.history.push(ProbeSample {
                time,
                position: p.x[i],
                von_mises: p.von_mises(i),
                plastic_strain: p.eps_p[i],
                temperature: p.temp[i],
            });
        }
    }

    /// Forget samples after `time` (play resumes from an earlier live state).
    pub fn truncate_after(&mut self, time: f64) {
        for probe in &mut self.probes {
            probe.history.retain(|s| s.time <= time);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::cpu::CpuSolver;
    use crate::sim::{build, Solver};

    #[test]
    fn a_probe_follows_its_particle_through_re_sorting() {
        let loaded = crate::scenario::load(
            "silk-orthogonal",
            &[
                "workpiece.spacing=0.4e-6".into(),
                "kinematics.start_gap=0.0".into(),
                "kinematics.cutting_speed=50".into(),
            ],
        )
        .unwrap();
        let (p, m) = build(&loaded.scenario, &loaded.base_dir).unwrap();
        let mut solver = CpuSolver::new(m, p);
        let mut probes = Probes::default();
        // Near the cutting edge: 1 um in front of the tool, at the depth of cut.
        let tool = solver.model.tool.as_ref().unwrap().position;
        let id = probes
            .place_nearest(&solver.particles, tool + DVec3::new(-1e-6, 0.0, 0.0))
            .unwrap();
        assert_eq!(
            probes.place_nearest(&solver.particles, tool + DVec3::new(-1e-6, 0.0, 0.0)),
            Some(id)
        );
        for _ in 0..120 {
            solver.step().unwrap();
            let t = solver.time();
            probes.record(solver.particles(), t);
        }
        let h = &probes.probes[0].history;
        assert_eq!(h.len(), 120);
        let p = &solver.particles;
        let i = p.index_of_ids()[id as usize] as usize;
        assert_eq!(
            h.last().unwrap().position,
            p.x[i],
            "the probe reads its own particle after re-sorts"
        );
        assert!(
            h.last().unwrap().von_mises > 0.0,
            "stress reaches the probe near the edge"
        );
        probes.truncate_after(h[59].time);
        assert_eq!(probes.probes[0].history.len(), 60);
        assert!(probes.remove(id) && probes.probes.is_empty());
    }
}
