//! The CPU reference back end: rayon-parallel loops over cell-sorted particles.
//!
//! One step (velocities staggered half a step behind positions, as in the
//! central-difference scheme of explicit codes):
//! 1. neighbours and cached kernel gradients on x^n, Randles-Libersky correction;
//! 2. forces from sigma^n (stress, artificial viscosity, artificial stress), heat conduction;
//! 3. penalty contact with Coulomb friction against the tool;
//! 4. v^{n+1/2} = v^{n-1/2} + dt a^n, fixed components held;
//! 5. velocity gradient from v^{n+1/2}, XSPH;
//! 6. density, Jaumann stress rate, radial return, damage, heating, equation of state;
//! 7. x^{n+1} = x^n + dt (v^{n+1/2} + XSPH), tool advanced, CFL time step.

mod contact;
mod forces;
mod profile;
mod scatter;
mod space;
mod update;

pub use profile::{Pass, PassTimes};

use super::kernel::Kernel;
use super::neighbours::Neighbours;
use super::particles::{flags, Particles};
use super::setup::Model;
use super::{SimError, Solver, StepStats};
use glam::{DMat3, DVec3};
use rayon::prelude::*;

pub struct CpuSolver {
    pub model: Model,
    pub particles: Particles,
    nb: Neighbours,
    /// Inverse Randles-Libersky correction matrix per particle.
    minv: Vec<DMat3>,
    /// Gray-Monaghan artificial stress tensor per particle.
    art: Vec<DMat3>,
    acc: Vec<DVec3>,
    heat: Vec<f64>,
    /// Viscous/artificial-stress heating rate (W/kg).
    visc_heat: Vec<f64>,
    grad_v: Vec<DMat3>,
    /// Uncorrected velocity gradient with m_j / rho_i weights, for the energy equation.
    grad_v_energy: Vec<DMat3>,
    xsph: Vec<DVec3>,
    /// m / rho per particle for this step's pair passes.
    vol: Vec<f64>,
    time: f64,
    step: u64,
    dt: f64,
    plastic_work: f64,
    /// Particles that left the domain and were frozen at its edge (debris).
    ejected: u64,
    /// Of those, the ones that had not failed when they left (the instability count).
    ejected_intact: u64,
    contact_work: f64,
    external_work: f64,
    initial_energy: f64,
    w_dp: f64,
    pse_factor: f64,
    pool: Option<rayon::ThreadPool>,
    /// Wall time per pass (for `swarf bench --profile`).
    pub times: PassTimes,
}

impl CpuSolver {
    pub fn new(model: Model, particles: Particles) -> Self {
        let n = particles.len();
        let threads = model.scenario.solver.threads;
        let pool = (threads > 0).then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("thread pool")
        });
        let k: Kernel = model.kernel;
        let mut s = CpuSolver {
            w_dp: k.w(model.spacing),
            pse_factor: 2.0 / (k.second_moment() * k.h * k.h),
            model,
            particles,
            nb: Neighbours::default(),
            minv: vec![DMat3::IDENTITY; n],
            art: vec![DMat3::ZERO; n],
            acc: vec![DVec3::ZERO; n],
            heat: vec![0.0; n],
            visc_heat: vec![0.0; n],
            grad_v: vec![DMat3::ZERO; n],
            grad_v_energy: vec![DMat3::ZERO; n],
            xsph: vec![DVec3::ZERO; n],
            vol: Vec::with_capacity(n),
            time: 0.0,
            step: 0,
            dt: 0.0,
            plastic_work: 0.0,
            ejected: 0,
            ejected_intact: 0,
            contact_work: 0.0,
            external_work: 0.0,
            initial_energy: 0.0,
            pool,
            times: PassTimes::default(),
        };
        s.initial_energy = s.kinetic_energy();
        s.dt = s.stable_dt();
        s
    }

    /// Kinetic energy of the current velocities (J; plane strain: times the width).
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .into_par_iter()
            .map(|i| 0.5 * p.m[i] * p.v[i].length_squared())
            .sum::<f64>()
            * self.model.force_scale
    }

    /// Mean neighbour count of the last neighbour build.
    pub fn mean_neighbours(&self) -> f64 {
        self.nb.mean_neighbours()
    }

    /// Current time-step size (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The CFL time step: cfl * h / (c + |v|) over all particles, with the speed of the tool.
    fn stable_dt(&self) -> f64 {
        crate::sim::timestep::stable_dt(&self.model, &self.particles)
    }

    /// Run `f` — one step, or a loop of steps with whatever it does between them
    /// ([`Solver::stepping`] for a caller that holds the CPU back end itself) — on a worker
    /// thread of the solver's pool: its own, or rayon's global one when `solver.threads` is 0.
    /// The step's parallel passes then start from inside the pool: called from outside it,
    /// each pass would be handed to the pool and waited for, a hand-over per pass (about a
    /// dozen a step). Inside `f` the pool is taken out, so a step run there starts in place (no
    /// hand-over per step either). The same threads do the same work either way.
    pub fn stepping_in_pool<R: Send>(&mut self, f: impl FnOnce(&mut Self) -> R + Send) -> R {
        match self.pool.take() {
            Some(pool) => {
                let r = pool.install(|| f(self));
                self.pool = Some(pool);
                r
            }
            // On a worker thread already this runs `f` in place; from any other thread it
            // hands `f` to the global pool and waits.
            None => rayon::scope(|_| f(self)),
        }
    }

    fn do_step(&mut self) -> Result<StepStats, SimError> {
        if self.step == 0 {
            // The state may have been edited after construction (initial fields).
            self.initial_energy = self.kinetic_energy();
            self.dt = self.stable_dt();
        }
        let dt = self.dt;
        let mech = self.model.scenario.solver.mechanics;
        self.times.start();
        if self
            .step
            .is_multiple_of(self.model.scenario.solver.resort_every)
        {
            self.resort()?;
        }
        self.times.mark(Pass::Resort);
        self.build_neighbours()?;
        self.volumes();
        self.times.mark(Pass::Neighbours);
        if mech {
            self.artificial_stress();
        }
        self.times.mark(Pass::ArtificialStress);
        self.forces();
        self.times.mark(Pass::Forces);
        let contact = if mech {
            self.contact(dt)
        } else {
            Default::default()
        };
        self.times.mark(Pass::Contact);
        let (kinetic, reaction_moving, constraint_power) = self.kick(dt);
        self.times.mark(Pass::Kick);
        if mech {
            self.velocity_gradient();
        }
        self.times.mark(Pass::VelocityGradient);
        let plastic = self.constitutive(dt);
        self.plastic_work += plastic;
        self.times.mark(Pass::Update);
        self.drift(dt);
        let scale = self.model.force_scale;
        self.contact_work += contact.dissipated * scale;
        let tool_power = contact
            .force_on_tool
            .dot(self.model.tool.as_ref().map_or(DVec3::ZERO, |t| t.velocity));
        self.external_work += -(tool_power * scale) * dt + constraint_power * scale * dt;
        if let Some(t) = self.model.tool.as_mut() {
            let lift = t.advance(dt, contact.force_on_tool * scale);
            self.external_work -= contact.force_on_tool.y * scale * lift;
        }
        self.time += dt;
        self.step += 1;
        self.freeze_ejected()?;
        let stats = self.reduce(dt, kinetic * scale, contact, reaction_moving * scale);
        self.check(&stats)?;
        self.dt = self.stable_dt();
        self.times.mark(Pass::Drift);
        Ok(stats)
    }

    fn resort(&mut self) -> Result<(), SimError> {
        let (step, time) = (self.step, self.time);
        let k = self.model.kernel;
        let perm = self
            .nb
            .cell_order(&self.particles.x, &k)
            .map_err(|e| SimError::Neighbours {
                step,
                time,
                message: e.to_string(),
            })?;
        self.particles.permute(&perm);
        Ok(())
    }

    fn build_neighbours(&mut self) -> Result<(), SimError> {
        let (step, time) = (self.step, self.time);
        let k = self.model.kernel;
        self.nb
            .build(&self.particles.x, &k)
            .map_err(|e| SimError::Neighbours {
                step,
                time,
                message: e.to_string(),
            })
    }

    /// Advance velocities; returns (kinetic energy at step n, reaction on moving constraints, their power).
    fn kick(&mut self, dt: f64) -> (f64, DVec3, f64) {
        let p = &mut self.particles;
        let acc = &self.acc;
        let fixed_axes = [flags::FIX_X, flags::FIX_Y, flags::FIX_Z];
        let (ke, reaction, power) = (0..p.len())
            .into_par_iter()
            .zip(p.v.par_iter_mut())
            .map(|(i, v)| {
                let f = p.flags[i];
                let old = *v;
                let mut nv = old + acc[i] * dt;
                let mut react = DVec3::ZERO;
                for (axis, bit) in fixed_axes.iter().enumerate() {
                    if f & bit != 0 {
                        nv[axis] = p.v_fixed[i][axis];
                        react[axis] = -p.m[i] * acc[i][axis];
                    }
                }
                *v = nv;
                let moving = p.v_fixed[i] != DVec3::ZERO && f & flags::FIX_ALL != 0;
                let r = if moving { react } else { DVec3::ZERO };
                (0.5 * p.m[i] * old.dot(nv), r, react.dot(p.v_fixed[i]))
            })
            .reduce(
                || (0.0, DVec3::ZERO, 0.0),
                |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2),
            );
        (ke, reaction, power)
    }

    fn drift(&mut self, dt: f64) {
        let p = &mut self.particles;
        let xsph = &self.xsph;
        let flags_ = &p.flags;
        let v = &p.v;
        p.x.par_iter_mut().enumerate().for_each(|(i, x)| {
            let mut dv = xsph[i];
            let f = flags_[i];
            if f & flags::FIX_X != 0 {
                dv.x = 0.0;
            }
            if f & flags::FIX_Y != 0 {
                dv.y = 0.0;
            }
            if f & flags::FIX_Z != 0 {
                dv.z = 0.0;
            }
            *x += (v[i] + dv) * dt;
        });
    }

    fn reduce(
        &self,
        dt: f64,
        kinetic: f64,
        c: contact::ContactResult,
        reaction: DVec3,
    ) -> StepStats {
        let p = &self.particles;
        let (internal, tmax, vm, pmax) = (0..p.len())
            .into_par_iter()
            .map(|i| {
                (
                    p.m[i] * p.e[i],
                    p.temp[i],
                    crate::material::flow_von_mises(&p.s[i]),
                    p.p[i],
                )
            })
            .reduce(
                || (0.0, f64::NEG_INFINITY, 0.0, f64::NEG_INFINITY),
                |a, b| (a.0 + b.0, a.1.max(b.1), a.2.max(b.2), a.3.max(b.3)),
            );
        let scale = self.model.force_scale;
        StepStats {
            step: self.step,
            time: self.time,
            dt,
            tool_position: self.model.tool.as_ref().map_or(DVec3::ZERO, |t| t.position),
            tool_force: c.force_on_tool * scale,
            reaction_moving: reaction,
            kinetic,
            internal: internal * scale,
            plastic: self.plastic_work * scale,
            contact: self.contact_work + c.stored * scale,
            friction: self.contact_work,
            external: self.external_work,
            max_temperature: tmax,
            max_von_mises: vm,
            max_pressure: pmax,
            particles_in_contact: c.count,
        }
    }

    /// A particle thrown out of the domain (debris, as LS-DYNA deactivates SPH particles that
    /// leave its box) is frozen at the domain's edge: fixed, failed, no stress, no velocity.
    /// More than 1 % of the particles thrown out intact is an instability and stops the run;
    /// failed particles that leave are fragments of a fracture and only counted.
    fn freeze_ejected(&mut self) -> Result<(), SimError> {
        let (lo, hi) = self.model.domain;
        let p = &mut self.particles;
        let out: Vec<usize> = (0..p.len())
            .into_par_iter()
            .filter(|&i| p.x[i].is_finite() && (p.x[i].cmplt(lo).any() || p.x[i].cmpgt(hi).any()))
            .collect();
        if out.is_empty() {
            return Ok(());
        }
        let intact: Vec<usize> = out
            .iter()
            .copied()
            .filter(|&i| p.flags[i] & flags::FAILED == 0)
            .collect();
        if self.ejected_intact + intact.len() as u64 > (p.len() as u64 / 100).max(1) {
            let i = intact[0];
            let x = p.x[i];
            return Err(SimError::LeftDomain {
                step: self.step,
                time: self.time,
                id: p.id[i],
                x: x.x,
                y: x.y,
                z: x.z,
            });
        }
        for i in out {
            p.x[i] = p.x[i].clamp(lo, hi);
            p.v[i] = DVec3::ZERO;
            p.v_fixed[i] = DVec3::ZERO;
            p.s[i] = DMat3::ZERO;
            p.back[i] = DMat3::ZERO;
            p.p[i] = 0.0;
            p.flags[i] |= flags::FIX_ALL | flags::FAILED;
            self.ejected += 1;
        }
        self.ejected_intact += intact.len() as u64;
        Ok(())
    }

    fn check(&self, stats: &StepStats) -> Result<(), SimError> {
        // Particles out of the domain were dealt with by `freeze_ejected`.
        let p = &self.particles;
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            !(p.x[i].is_finite()
                && p.v[i].is_finite()
                && p.s[i].is_finite()
                && p.rho[i].is_finite()
                && p.temp[i].is_finite())
        });
        if let Some(i) = bad {
            let (step, time, id) = (self.step, self.time, p.id[i]);
            let field = if !p.x[i].is_finite() {
                "position"
            } else if !p.v[i].is_finite() {
                "velocity"
            } else if !p.s[i].is_finite() {
                "stress"
            } else if !p.rho[i].is_finite() {
                "density"
            } else {
                "temperature"
            };
            return Err(SimError::NonFinite {
                step,
                time,
                id,
                field,
            });
        }
        let energy = stats.kinetic + stats.internal + stats.contact;
        let input = self.initial_energy + stats.external.max(0.0);
        if self.step > 50
            && energy > 1.5 * input + 1e-3 * self.initial_energy.abs() + 1e-30
            && energy > 1e-300
        {
            return Err(SimError::EnergyGrowth {
                step: self.step,
                time: self.time,
                energy,
                input,
            });
        }
        Ok(())
    }
}

impl Solver for CpuSolver {
    fn step(&mut self) -> Result<StepStats, SimError> {
        self.stepping_in_pool(|s| s.do_step())
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn steps_done(&self) -> u64 {
        self.step
    }
    fn ejected(&self) -> u64 {
        self.ejected
    }
    fn particles(&mut self) -> &Particles {
        &self.particles
    }
    fn model(&self) -> &Model {
        &self.model
    }
    fn backend_name(&self) -> String {
        let threads = self
            .pool
            .as_ref()
            .map_or_else(rayon::current_num_threads, |p| p.current_num_threads());
        format!("cpu ({threads} threads)")
    }
    fn stepping(&mut self, steps: &mut (dyn FnMut(&mut dyn Solver) + Send)) {
        self.stepping_in_pool(|s| steps(s))
    }
}

/// A coarse silk cut for the unit tests: 1 µm spacing, the tool at the block from the start,
/// one thread, `sets` on top, `steps` steps; the solver and the mean cutting force (N) over
/// the last half.
#[cfg(test)]
pub(crate) fn coarse_silk_cut(sets: &[&str], steps: usize) -> (CpuSolver, f64) {
    let mut all: Vec<String> = [
        "workpiece.spacing=1e-6",
        "kinematics.start_gap=0.0",
        "solver.threads=1",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    all.extend(sets.iter().map(|s| s.to_string()));
    let l = crate::scenario::load("silk-orthogonal", &all).unwrap();
    let (p, m) = crate::sim::build(&l.scenario, &l.base_dir).unwrap();
    let mut s = CpuSolver::new(m, p);
    let fx: Vec<f64> = (0..steps).map(|_| s.step().unwrap().tool_force.x).collect();
    let half = &fx[steps / 2..];
    (s, half.iter().sum::<f64>() / half.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(extra: &[&str]) -> CpuSolver {
        let text = r#"
name = "block"
[workpiece]
dimension = "plane-strain"
size = [4e-6, 4e-6, 0.0]
spacing = 0.5e-6
width = 1e-6
[material]
density = 2000.0
youngs_modulus = 10e9
poisson_ratio = 0.3
law = "elastic"
[kinematics]
end_time = 1.0
"#;
        let sets: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
        let s = crate::scenario::parse(text, "test", &sets).unwrap();
        let (p, m) = crate::sim::build(&s, std::path::Path::new(".")).unwrap();
        CpuSolver::new(m, p)
    }

    /// A loop of steps through `Solver::stepping` runs on a worker of the solver's pool (its
    /// own at `solver.threads = 1`, the global one at 0) and gives the state of the same steps
    /// taken one by one, bit for bit.
    #[test]
    fn stepping_runs_on_a_pool_worker_and_changes_no_bit() {
        for threads in ["solver.threads=1", "solver.threads=0"] {
            let spin = |s: &mut CpuSolver| {
                let n = s.particles.len();
                for i in 0..n {
                    let x = s.particles.x[i];
                    s.particles.v[i] = DVec3::new(-x.y, x.x, 0.0) * 1e5;
                }
            };
            let mut a = block(&[threads]);
            let mut b = block(&[threads]);
            spin(&mut a);
            spin(&mut b);
            for _ in 0..20 {
                a.step().unwrap();
            }
            let mut on_worker = Vec::new();
            b.stepping(&mut |s: &mut dyn Solver| {
                for _ in 0..20 {
                    on_worker.push(rayon::current_thread_index().is_some());
                    s.step().unwrap();
                }
            });
            assert!(
                on_worker.iter().all(|&w| w),
                "{threads}: not on a pool worker"
            );
            assert_eq!(a.steps_done(), b.steps_done());
            assert_eq!(a.particles.x, b.particles.x, "{threads}");
            assert_eq!(a.particles.v, b.particles.v, "{threads}");
            assert_eq!(a.particles.s, b.particles.s, "{threads}");
        }
    }

    /// Each pair evaluated once and scattered in blocks fixed by the neighbour list: a cut
    /// of several blocks gives the same state, bit for bit, on one thread and on three.
    #[test]
    fn the_pair_loops_give_the_same_bits_at_any_thread_count() {
        let sets = ["workpiece.spacing=0.35e-6"];
        let (one, f1) = coarse_silk_cut(&sets, 150);
        let (three, f3) = coarse_silk_cut(&[sets[0], "solver.threads=3"], 150);
        let n = one.particles.len();
        let block = one.nb.span.max(scatter::MIN_BLOCK);
        assert!(
            n > 4 * block,
            "{n} particles in blocks of {block}: too few blocks"
        );
        assert_eq!(three.backend_name(), "cpu (3 threads)");
        assert_eq!(f1.to_bits(), f3.to_bits());
        assert_eq!(one.particles.x, three.particles.x);
        assert_eq!(one.particles.v, three.particles.v);
        assert_eq!(one.particles.s, three.particles.s);
        assert_eq!(one.particles.e, three.particles.e);
    }

    /// In a block pulled apart, an intact particle dilates while a failed one keeps at least
    /// its reference density (a crack opens around it; docs/physics.md, failure).
    #[test]
    fn a_failed_particle_does_not_dilate() {
        let mut s = block(&[]);
        let n = s.particles.len();
        let c = (0..n)
            .map(|i| s.particles.x[i])
            .fold(DVec3::ZERO, |a, x| a + x)
            / n as f64;
        let near = |s: &CpuSolver, skip: Option<usize>| {
            (0..n)
                .filter(|&i| Some(i) != skip)
                .min_by(|&a, &b| {
                    (s.particles.x[a] - c)
                        .length()
                        .total_cmp(&(s.particles.x[b] - c).length())
                })
                .unwrap()
        };
        let failed = near(&s, None);
        let intact = near(&s, Some(failed));
        s.particles.flags[failed] |= flags::FAILED;
        for i in 0..n {
            let d = s.particles.x[i] - c;
            s.particles.v[i] = DVec3::new(d.x, d.y, 0.0) * 2e7;
        }
        let rho0 = s.particles.rho[failed];
        let (id_f, id_i) = (s.particles.id[failed], s.particles.id[intact]);
        // Ten steps: the block is still opening (it rings back later).
        for _ in 0..10 {
            s.step().unwrap();
        }
        // The solver reorders particles; find them again by id.
        let at = |id| (0..n).find(|&k| s.particles.id[k] == id).unwrap();
        let (ri, rf) = (s.particles.rho[at(id_i)], s.particles.rho[at(id_f)]);
        assert!(
            ri < 0.999 * rho0,
            "the intact particle did not dilate: {ri} kg/m3"
        );
        assert!(
            rf >= rho0,
            "the failed particle dilated to {rf} kg/m3 (< {rho0})"
        );
    }

    /// A particle thrown clear of the domain is frozen at its edge and the run goes on; more
    /// than 1 % of them thrown out intact stops it with the particle named (failed ones are
    /// fragments and do not count).
    #[test]
    fn ejected_particles_are_frozen_and_too_many_stop_the_run() {
        let mut s = block(&[]);
        s.step().unwrap();
        let n = s.particles.len();
        // Lift `count` top-layer particles (after `skip`) clear of the block, beyond the
        // kernel's reach, and throw them upward; returns their ids.
        let throw = |s: &mut CpuSolver, skip: usize, count: usize, fail: bool| {
            let mut top: Vec<usize> = (0..n)
                .filter(|&k| s.particles.flags[k] & flags::FAILED == 0)
                .collect();
            top.sort_by(|&a, &b| s.particles.x[b].y.total_cmp(&s.particles.x[a].y));
            let mut ids = Vec::new();
            for &k in top.iter().skip(skip).take(count) {
                s.particles.x[k].y += 3e-6;
                s.particles.v[k] = DVec3::new(0.0, 1e4, 0.0);
                if fail {
                    s.particles.flags[k] |= flags::FAILED;
                }
                ids.push(s.particles.id[k]);
            }
            ids
        };
        let first = throw(&mut s, 0, 1, false)[0];
        let mut steps = 0;
        while s.ejected() == 0 && steps < 200 {
            s.step().unwrap();
            steps += 1;
        }
        assert_eq!(
            s.ejected(),
            1,
            "the particle was not ejected in {steps} steps"
        );
        let i = (0..n).find(|&i| s.particles.id[i] == first).unwrap();
        let (lo, hi) = s.model.domain;
        assert!(s.particles.x[i].cmpge(lo).all() && s.particles.x[i].cmple(hi).all());
        assert!(s.particles.flags[i] & flags::FAILED != 0);
        assert_eq!(s.particles.v[i], DVec3::ZERO);
        // Two failed particles thrown out are fragments: counted, and the run goes on.
        throw(&mut s, 1, 2, true);
        for _ in 0..200 {
            if s.ejected() == 3 {
                break;
            }
            s.step().unwrap();
        }
        assert_eq!(s.ejected(), 3, "the failed fragments were not frozen");
        // Now throw out two intact (more than 1 % of 64 with the first): an instability.
        throw(&mut s, 1, 2, false);
        let err = (0..200)
            .find_map(|_| s.step().err())
            .expect("the run stops");
        assert!(matches!(err, SimError::LeftDomain { .. }), "{err}");
    }

    fn stretched(extra: &[&str], rate: f64, steps: usize) -> CpuSolver {
        let mut s = block(extra);
        let n = s.particles.len();
        let c = s.particles.x.iter().fold(DVec3::ZERO, |a, x| a + *x) / n as f64;
        for i in 0..n {
            let d = s.particles.x[i] - c;
            s.particles.v[i] = DVec3::new(d.x * 0.3, d.y, 0.0) * rate;
        }
        for _ in 0..steps {
            s.step().unwrap();
        }
        s
    }

    /// The brittle model at a strength no stress reaches is the base run, bit for bit (the
    /// diagnosis switches it on from there).
    #[test]
    fn brittle_fracture_out_of_reach_is_the_base_run_exactly() {
        let brittle = "material.damage={ kind = \"brittle\", tensile_strength = 1e15, fracture_toughness = 1e15 }";
        let a = stretched(&[], 2e7, 60);
        let b = stretched(&[brittle], 2e7, 60);
        assert!(b.particles.damage.iter().all(|&d| d == 0.0));
        for i in 0..a.particles.len() {
            assert_eq!(
                a.particles.x[i], b.particles.x[i],
                "position of particle {i}"
            );
            assert_eq!(a.particles.s[i], b.particles.s[i], "stress of particle {i}");
            assert_eq!(
                a.particles.p[i], b.particles.p[i],
                "pressure of particle {i}"
            );
            assert_eq!(a.particles.e[i], b.particles.e[i], "energy of particle {i}");
        }
    }

    /// Pulled apart, brittle material cracks and loses its tension; pushed together again, the
    /// cracked material carries compression (the crack closes).
    #[test]
    fn brittle_cracks_in_tension_and_closes_in_compression() {
        let brittle = "material.damage={ kind = \"brittle\", tensile_strength = 20e6, fracture_toughness = 0.02e6 }";
        let s = stretched(&[brittle], 2e7, 150);
        let n = s.particles.len();
        let cracked = (0..n).filter(|&i| s.particles.damage[i] >= 1.0).count();
        assert!(cracked > n / 4, "only {cracked} of {n} particles cracked");
        let most_tension = (0..n)
            .filter(|&i| s.particles.damage[i] >= 1.0)
            .map(|i| -s.particles.p[i])
            .fold(0.0, f64::max);
        assert!(
            most_tension <= 0.0,
            "a cracked particle carries {most_tension} Pa of tension"
        );
        // Cracked all through and pushed together, the material carries compression (the
        // cracks close) and a frictional shear strength.
        let mut s = block(&[brittle]);
        let n = s.particles.len();
        let c = s.particles.x.iter().fold(DVec3::ZERO, |a, x| a + *x) / n as f64;
        for i in 0..n {
            s.particles.damage[i] = 1.0;
            s.particles.flags[i] |= flags::FAILED;
            let d = s.particles.x[i] - c;
            s.particles.v[i] = -DVec3::new(d.x * 0.3, d.y, 0.0) * 2e7;
        }
        // The free block bounces back within a wave transit: take the most over the steps.
        let (mut pressed, mut sheared) = (0, 0);
        for _ in 0..60 {
            s.step().unwrap();
            let p = &s.particles;
            pressed = pressed.max((0..n).filter(|&i| p.p[i] > 20e6).count());
            sheared = sheared.max((0..n).filter(|&i| p.von_mises(i) > 1e6).count());
        }
        assert!(
            pressed > n / 4,
            "{pressed} of {n} cracked particles took compression"
        );
        assert!(
            sheared > 0,
            "no cracked particle kept a frictional shear stress"
        );
    }
}
