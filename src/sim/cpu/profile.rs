//! Wall time per pass of the CPU step, for `swarf bench --profile` (issue 20: say where the
//! time goes before and after each change).

use std::time::{Duration, Instant};

/// The passes of one CPU step, in the order they run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    /// Cell sort and permutation of the particle arrays (every `solver.resort_every` steps).
    Resort,
    /// Cell list, pair list, kernel values and gradients.
    Neighbours,
    /// The artificial stress (the Randles–Libersky correction matrices are formed in the
    /// force pass's pair loop since 2026-12-21; before, this pass formed them too).
    ArtificialStress,
    /// Momentum and energy rates, conduction.
    Forces,
    /// Penalty contact with the tool.
    Contact,
    /// Velocity update.
    Kick,
    /// Velocity gradient and XSPH.
    VelocityGradient,
    /// Density, stress, flow rule, damage, heating, equation of state.
    Update,
    /// Position update, ejected particles, step statistics, the finiteness and energy checks,
    /// the next time step.
    Drift,
}

impl Pass {
    pub const ALL: [Pass; 9] = [
        Pass::Resort,
        Pass::Neighbours,
        Pass::ArtificialStress,
        Pass::Forces,
        Pass::Contact,
        Pass::Kick,
        Pass::VelocityGradient,
        Pass::Update,
        Pass::Drift,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Pass::Resort => "resort",
            Pass::Neighbours => "neighbours",
            Pass::ArtificialStress => "artificial stress",
            Pass::Forces => "forces",
            Pass::Contact => "contact",
            Pass::Kick => "kick",
            Pass::VelocityGradient => "velocity gradient",
            Pass::Update => "update",
            Pass::Drift => "drift + checks",
        }
    }
}

/// Accumulated wall time per pass since the last reset.
#[derive(Debug, Clone, Default)]
pub struct PassTimes {
    total: [Duration; 9],
    last: Option<Instant>,
}

impl PassTimes {
    /// Start timing the step's first pass.
    pub fn start(&mut self) {
        self.last = Some(Instant::now());
    }

    /// The pass that just ended: its time since the previous mark is added to it.
    pub fn mark(&mut self, pass: Pass) {
        let now = Instant::now();
        if let Some(t) = self.last {
            self.total[pass as usize] += now - t;
        }
        self.last = Some(now);
    }

    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// (pass name, seconds) in step order.
    pub fn seconds(&self) -> Vec<(&'static str, f64)> {
        Pass::ALL
            .iter()
            .map(|&p| (p.name(), self.total[p as usize].as_secs_f64()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_add_to_the_pass_that_ended() {
        let mut t = PassTimes::default();
        t.start();
        std::thread::sleep(Duration::from_millis(5));
        t.mark(Pass::Forces);
        t.mark(Pass::Update);
        let s = t.seconds();
        let forces = s.iter().find(|(n, _)| *n == "forces").unwrap().1;
        let update = s.iter().find(|(n, _)| *n == "update").unwrap().1;
        assert!(forces >= 0.005, "forces {forces}");
        assert!(update < forces, "update {update}");
        t.reset();
        assert!(t.seconds().iter().all(|(_, s)| *s == 0.0));
    }
}
