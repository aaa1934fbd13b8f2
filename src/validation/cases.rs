//! The verification cases themselves.

use super::{scenario_from, solver_for, step_until, Check, Mode, Size};
use crate::sim::analysis::chip_geometry;
use crate::sim::flags;
use crate::sim::Solver;
use glam::DVec3;
use std::time::Instant;

#[allow(clippy::too_many_arguments)]
fn check(
    case: &'static str,
    quantity: &str,
    measured: f64,
    expected: f64,
    unit: &'static str,
    tolerance: f64,
    solver: &crate::sim::cpu::CpuSolver,
    started: Instant,
) -> Check {
    Check {
        case,
        quantity: quantity.to_string(),
        measured,
        expected,
        unit,
        tolerance,
        mode: Mode::Relative,
        particles: solver.particles.len(),
        steps: solver.steps_done(),
        wall_seconds: started.elapsed().as_secs_f64(),
    }
}

/// Gray, Monaghan & Swift (2001) oscillating plate: a cantilever plate clamped over its
/// first 0.04 m, given the first bending mode's velocity. Period against thin-plate theory.
pub fn oscillating_plate(size: Size) -> Vec<Check> {
    let (l, hgt) = (0.2, 0.02);
    let per_h = if size == Size::Fast { 6.0 } else { 12.0 };
    let dx = hgt / per_h;
    let clamp: f64 = 0.04;
    let layers = (clamp / dx).round() as usize;
    let (rho, e, nu) = (1000.0, 2.0e6, 0.3975);
    let text = format!(
        r#"
name = "plate"
[workpiece]
dimension = "plane-strain"
origin = [{ox}, 0.0, 0.0]
size = [{sx}, {hgt}, 0.0]
spacing = {dx}
fixed_faces = ["left"]
fixed_layers = {layers}
[material]
density = {rho}
youngs_modulus = {e}
poisson_ratio = {nu}
law = "elastic"
[kinematics]
end_time = 1.0
[solver]
av_alpha = 0.05
av_beta = 0.0
xsph = 0.0
"#,
        ox = -clamp,
        sx = l + clamp,
    );
    let s = scenario_from(&text, &[]);
    let kl = 1.875f64;
    let k = kl / l;
    let omega = (e * hgt * hgt * k.powi(4) / (12.0 * rho * (1.0 - nu * nu))).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let mut solver = solver_for(&s);
    let c0 = solver.model.material.wave_speed(293.15);
    let amp = 0.01 * c0;
    let f = |x: f64| {
        (kl.sin() + kl.sinh()) * ((k * x).cos() - (k * x).cosh())
            - (kl.cos() + kl.cosh()) * ((k * x).sin() - (k * x).sinh())
    };
    let fl = f(l);
    for i in 0..solver.particles.len() {
        let x = solver.particles.x[i].x;
        if x > 0.0 && solver.particles.flags[i] & flags::FIX_X == 0 {
            solver.particles.v[i].y = amp * f(x) / fl;
        }
    }
    // Tip particle: the free end, mid-height.
    let tip = (0..solver.particles.len())
        .max_by(|&a, &b| {
            let pa = solver.particles.x[a];
            let pb = solver.particles.x[b];
            (pa.x - (pa.y - hgt / 2.0).abs()).total_cmp(&(pb.x - (pb.y - hgt / 2.0).abs()))
        })
        .unwrap();
    let tip_id = solver.particles.id[tip];
    let started = Instant::now();
    let mut crossings = Vec::new();
    let mut last_v = f64::NAN;
    let mut last_t = 0.0;
    step_until(&mut solver, 1.3 * period, |s, st| {
        let i = s.particles.id.iter().position(|&id| id == tip_id).unwrap();
        let v = s.particles.v[i].y;
        if last_v.is_finite() && last_v > 0.0 && v <= 0.0 || last_v < 0.0 && v >= 0.0 {
            let tc = last_t + (st.time - last_t) * last_v / (last_v - v);
            crossings.push(tc);
        }
        last_v = v;
        last_t = st.time;
    });
    let measured = if crossings.len() >= 2 {
        2.0 * (crossings[1] - crossings[0])
    } else {
        f64::NAN
    };
    vec![check(
        "plate",
        "first-mode period",
        measured,
        period,
        "s",
        0.05,
        &solver,
        started,
    )]
}

/// A plane longitudinal wave driven by a piston into a wide block: the front (half the piston
/// speed) must travel at the P-wave speed sqrt((K + 4G/3) / rho).
pub fn wave_speed(size: Size) -> Vec<Check> {
    let (nx, ny) = if size == Size::Fast {
        (120.0, 60.0)
    } else {
        (240.0, 120.0)
    };
    let dx = 1e-4;
    let (rho, e, nu): (f64, f64, f64) = (7800.0, 200e9, 0.3);
    let text = format!(
        r#"
name = "wave"
[workpiece]
dimension = "plane-strain"
size = [{sx}, {sy}, 0.0]
spacing = {dx}
fixed_faces = ["left"]
fixed_layers = 2
[material]
density = {rho}
youngs_modulus = {e}
poisson_ratio = {nu}
law = "elastic"
[kinematics]
end_time = 1.0
"#,
        sx = nx * dx,
        sy = ny * dx,
    );
    let s = scenario_from(&text, &[]);
    let mut solver = solver_for(&s);
    let k = e / (3.0 * (1.0 - 2.0 * nu));
    let g = e / (2.0 * (1.0 + nu));
    let cp = ((k + 4.0 / 3.0 * g) / rho).sqrt();
    let v0 = 1e-4 * cp;
    for i in 0..solver.particles.len() {
        if solver.particles.flags[i] & flags::FIX_X != 0 {
            solver.particles.v_fixed[i] = DVec3::new(v0, 0.0, 0.0);
            solver.particles.v[i] = solver.particles.v_fixed[i];
        }
    }
    // Two stations on the centre line.
    let yc = 0.5 * ny * dx;
    let stations = [0.3 * nx * dx, 0.7 * nx * dx];
    let ids: Vec<u32> = stations
        .iter()
        .map(|&xs| {
            let p = &solver.particles;
            let i = (0..p.len())
                .min_by(|&a, &b| {
                    let da = (p.x[a] - DVec3::new(xs, yc, 0.0)).length();
                    let db = (p.x[b] - DVec3::new(xs, yc, 0.0)).length();
                    da.total_cmp(&db)
                })
                .unwrap();
            p.id[i]
        })
        .collect();
    let x_st: Vec<f64> = ids
        .iter()
        .map(|&id| {
            let p = &solver.particles;
            p.x[p.id.iter().position(|&q| q == id).unwrap()].x
        })
        .collect();
    let started = Instant::now();
    let mut arrival = [f64::NAN; 2];
    let mut last = [0.0f64; 2];
    let mut last_t = 0.0;
    let t_end = 0.85 * nx * dx / cp;
    step_until(&mut solver, t_end, |s, st| {
        for (k, &id) in ids.iter().enumerate() {
            let i = s.particles.id.iter().position(|&q| q == id).unwrap();
            let v = s.particles.v[i].x;
            if arrival[k].is_nan() && v >= 0.5 * v0 {
                arrival[k] = last_t + (st.time - last_t) * (0.5 * v0 - last[k]) / (v - last[k]);
            }
            last[k] = v;
        }
        last_t = st.time;
    });
    let measured = (x_st[1] - x_st[0]) / (arrival[1] - arrival[0]);
    vec![check(
        "wave",
        "P-wave front speed",
        measured,
        cp,
        "m/s",
        0.05,
        &solver,
        started,
    )]
}

/// A free body with a rotating, shearing velocity field: total momentum must not change.
pub fn momentum_free_body(size: Size) -> Vec<Check> {
    let n = if size == Size::Fast { 20.0 } else { 40.0 };
    let dx = 1e-3 / n;
    let text = format!(
        r#"
name = "momentum"
[workpiece]
dimension = "plane-strain"
size = [1e-3, 1e-3, 0.0]
spacing = {dx}
[material]
density = 7800.0
youngs_modulus = 200e9
poisson_ratio = 0.3
law = "bilinear"
[material.bilinear]
yield_stress = 300e6
tangent_modulus = 1e9
[kinematics]
end_time = 1.0
"#
    );
    let s = scenario_from(&text, &[]);
    let mut solver = solver_for(&s);
    let mut seed: u64 = 99;
    for i in 0..solver.particles.len() {
        let x = solver.particles.x[i] - DVec3::new(5e-4, 5e-4, 0.0);
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        let r = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        solver.particles.v[i] =
            DVec3::new(-x.y, x.x, 0.0) * 2e5 + DVec3::new(x.y * 1e5, 30.0 * r, 0.0);
    }
    let p0: DVec3 = (0..solver.particles.len())
        .map(|i| solver.particles.v[i] * solver.particles.m[i])
        .sum();
    let scale: f64 = (0..solver.particles.len())
        .map(|i| solver.particles.v[i].length() * solver.particles.m[i])
        .sum();
    let started = Instant::now();
    let mut steps = 0;
    while steps < 200 {
        if let Err(e) = solver.step() {
            super::set_run_error(e.to_string());
            break;
        }
        steps += 1;
    }
    let p1: DVec3 = (0..solver.particles.len())
        .map(|i| solver.particles.v[i] * solver.particles.m[i])
        .sum();
    let mut c = check(
        "momentum",
        "|P(200 steps) - P(0)| / sum m|v|",
        (p1 - p0).length() / scale,
        0.0,
        "",
        1e-12,
        &solver,
        started,
    );
    c.mode = Mode::Absolute;
    vec![c]
}

/// Gray, Monaghan & Swift (2001) colliding rubber rings: total energy through the collision.
pub fn rubber_rings(size: Size) -> Vec<Check> {
    let (ri, ro) = (0.03, 0.04);
    let dx = if size == Size::Fast {
        1.25e-3
    } else {
        0.625e-3
    };
    let (rho, e, nu): (f64, f64, f64) = (1200.0, 1.0e7, 0.3975);
    let k = e / (3.0 * (1.0 - 2.0 * nu));
    let g = e / (2.0 * (1.0 + nu));
    let c = ((k + 4.0 / 3.0 * g) / rho).sqrt();
    let v = 0.059 * c;
    let gap = ro + 1.5 * dx;
    let t_end = 2.5 * (2.0 * ro) / v;
    let text = format!(
        r#"
name = "rings"
[workpiece]
dimension = "plane-strain"
shape = "annulus"
origin = [{a}, 0.0, 0.0]
inner_radius = {ri}
outer_radius = {ro}
velocity = [{v}, 0.0, 0.0]
spacing = {dx}
[[extra_bodies]]
shape = "annulus"
origin = [{b}, 0.0, 0.0]
inner_radius = {ri}
outer_radius = {ro}
velocity = [{mv}, 0.0, 0.0]
[material]
density = {rho}
youngs_modulus = {e}
poisson_ratio = {nu}
law = "elastic"
[kinematics]
end_time = {t_end}
[solver]
correction = false
"#,
        a = -gap,
        b = gap,
        mv = -v,
    );
    let s = scenario_from(&text, &[]);
    let mut solver = solver_for(&s);
    let started = Instant::now();
    let e0: f64 = (0..solver.particles.len())
        .map(|i| 0.5 * solver.particles.m[i] * solver.particles.v[i].length_squared())
        .sum();
    let mut worst: f64 = 0.0;
    let mut min_ke = f64::INFINITY;
    let hist = step_until(&mut solver, t_end, |_, st| {
        let total = st.kinetic + st.internal;
        if (total - e0).abs() > worst.abs() {
            worst = total - e0;
        }
        min_ke = min_ke.min(st.kinetic);
    });
    let _ = hist;
    let mut out = vec![check(
        "rings",
        "max |E_total - E_0| / E_0 through the collision",
        (e0 + worst) / e0,
        1.0,
        "",
        0.02,
        &solver,
        started,
    )];
    // The rings must actually collide: kinetic energy drops well below its initial value.
    let mut collided = check(
        "rings",
        "min kinetic / initial kinetic (< 0.8 shows a collision)",
        min_ke / e0,
        0.4,
        "",
        0.4,
        &solver,
        started,
    );
    collided.mode = Mode::Absolute;
    out.push(collided);
    out
}

/// Homogeneous uniaxial compression of a block between frictionless platens: the axial
/// stress against the flow law's curve at three strains.
pub fn compression(
    size: Size,
    label: &'static str,
    material: &str,
    rate: f64,
    temperature: f64,
    theory: &dyn Fn(f64, f64) -> f64,
) -> Vec<Check> {
    let n = if size == Size::Fast { 8.0 } else { 14.0 };
    let l = 4e-6;
    let dx = l / n;
    let base = format!(
        r#"
name = "compression"
[workpiece]
dimension = "3d"
size = [{l}, {l}, {l}]
spacing = {dx}
initial_temperature = {temperature}
{material}
[kinematics]
end_time = 1.0
[solver]
xsph = 0.0
artificial_stress = 0.0
"#
    );
    let s0 = scenario_from(&base, &[]);
    let c = crate::material::Material::from_scenario(&s0.material, 1.0, 1.0, 300.0)
        .wave_speed(temperature);
    let eps_end = 0.22;
    // Mass scaling keeps the loading at least 50 elastic transits long.
    let ms = ((eps_end * c / (50.0 * l * rate)).powi(2)).clamp(1.0, 1e6);
    let s = scenario_from(&base, &[format!("solver.mass_scaling={ms}")]);
    let mut solver = solver_for(&s);
    let young = solver.model.material.youngs_at(temperature);
    let nu = solver.model.material.poisson;
    let p = &mut solver.particles;
    let (ymin, ymax) =
        p.x.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x.y), b.max(x.y))
            });
    let centre = DVec3::new(0.5 * l, 0.0, 0.5 * l);
    let top_speed = rate * l;
    for i in 0..p.len() {
        let x = p.x[i];
        let rel = x - centre;
        p.v[i] = DVec3::new(nu * rate * rel.x, -rate * (x.y - ymin), nu * rate * rel.z)
            * (l / (ymax - ymin + dx));
        if x.y >= ymax - 0.5 * dx {
            p.flags[i] |= flags::FIX_Y;
            p.v_fixed[i] = DVec3::new(0.0, -top_speed * (ymax - ymin) / (ymax - ymin + dx), 0.0);
            p.v[i].y = p.v_fixed[i].y;
        } else if x.y <= ymin + 0.5 * dx {
            p.flags[i] |= flags::FIX_Y;
            p.v_fixed[i] = DVec3::ZERO;
            p.v[i].y = 0.0;
        }
    }
    let started = Instant::now();
    // Distance between the platen layers' centres: the length that deforms.
    let l0 = ymax - ymin;
    // Equivalent plastic strains at which the curve is compared.
    let targets = [0.03, 0.06, 0.09];
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let speed = top_speed * (ymax - ymin) / (ymax - ymin + dx);
    let _ = l;
    let t_end = l0 * (1.0 - (-eps_end).exp()) / speed;
    // (mean plastic strain, flow stress, mean plastic strain rate)
    let mut window: Vec<(f64, f64, f64)> = Vec::new();
    step_until(&mut solver, t_end, |s, st| {
        let length = l0 - speed * st.time;
        let strain = (l0 / length).ln();
        // Volume-averaged axial stress of the block between the platen layers.
        let p = &s.particles;
        let (mut sum, mut sum_ep, mut sum_rate, mut vol) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..p.len() {
            if p.flags[i] & flags::FIX_Y == 0 {
                let v = p.m[i] / p.rho[i];
                // Axial minus mean lateral stress: the flow stress of an axisymmetric state,
                // free of the hydrostatic part the platen layers superpose (J2 is pressure independent).
                let st = p.s[i];
                sum += -(st.y_axis.y - 0.5 * (st.x_axis.x + st.z_axis.z)) * v;
                sum_ep += p.eps_p[i] * v;
                sum_rate += p.eps_p_rate[i] * v;
                vol += v;
            }
        }
        let _ = strain;
        window.push((sum_ep / vol, sum / vol, sum_rate / vol));
    });
    if std::env::var("SWARF_DEBUG").is_ok() {
        let p = &solver.particles;
        let mut sig = glam::DMat3::ZERO;
        let mut q = 0.0;
        let mut cnt = 0.0;
        for i in 0..p.len() {
            if p.flags[i] & flags::FIX_Y == 0 {
                sig += p.stress(i);
                q += p.von_mises(i);
                cnt += 1.0;
            }
        }
        eprintln!(
            "{label}: mean stress {:?} mean q {:e}",
            sig * (1.0 / cnt),
            q / cnt
        );
    }
    // Average the stress in a small strain window around each target to remove ringing.
    // Johnson-Cook sees the plastic strain rate (docs/physics.md): its curve is read at the
    // block's mean plastic rate, which trails the imposed rate while the elastic strain still
    // grows; Cowper-Symonds sees the total rate (LS-DYNA MAT_003), the imposed one.
    let plastic_rate_law = matches!(
        solver.model.material.flow,
        crate::material::FlowLaw::JohnsonCook { .. }
    );
    let mut rates = Vec::new();
    for &t in &targets {
        let pts: Vec<(f64, f64)> = window
            .iter()
            .filter(|(e, _, _)| (e - t).abs() < 0.005)
            .map(|(_, s, r)| (*s, *r))
            .collect();
        let n = pts.len().max(1) as f64;
        let mean = pts.iter().map(|p| p.0).sum::<f64>() / n;
        let mean_rate = pts.iter().map(|p| p.1).sum::<f64>() / n;
        samples.push((t, mean));
        rates.push(if plastic_rate_law { mean_rate } else { rate });
    }
    samples
        .iter()
        .zip(rates)
        .map(|(&(eps_p, stress), rate)| {
            let _ = young;
            check(
                "compression",
                &format!("{label}: axial - lateral stress at plastic strain {eps_p:.2}"),
                stress,
                theory(eps_p, rate),
                "Pa",
                0.02,
                &solver,
                started,
            )
        })
        .collect()
}

/// A 4 um cube on a fixed bottom layer, compressed by a rigid box platen moving down at
/// 20 m/s for 0.8 um; `material` is the [material] table (and any further tables).
fn platen_compression(
    size: Size,
    name: &str,
    material: &str,
) -> (crate::sim::cpu::CpuSolver, Instant) {
    let n = if size == Size::Fast { 8.0 } else { 14.0 };
    let l = 4e-6;
    let text = format!(
        r#"
name = "{name}"
[workpiece]
dimension = "3d"
size = [{l}, {l}, {l}]
spacing = {dx}
fixed_faces = ["bottom"]
fixed_layers = 1
{material}
[tool]
kind = "box"
box_min = [-1e-6, {top}, -1e-6]
box_max = [5e-6, 6e-6, 5e-6]
[kinematics]
end_time = 1.0
"#,
        dx = l / n,
        top = l + 0.3 * l / n,
    );
    let s = scenario_from(&text, &[]);
    let mut solver = solver_for(&s);
    solver.model.tool.as_mut().unwrap().velocity = DVec3::new(0.0, -20.0, 0.0);
    let started = Instant::now();
    step_until(&mut solver, 0.8e-6 / 20.0, |_, _| {});
    (solver, started)
}

/// Adiabatic compression with plastic heating: every particle's temperature rise must equal
/// eta_TQ / (rho c_p) * integral of sigma_y d eps_p for the bilinear law, (sigma0 eps + E_p eps^2 / 2).
pub fn adiabatic_heating(size: Size) -> Vec<Check> {
    let (sy, et, e, rho, cp): (f64, f64, f64, f64, f64) = (70e6, 172.4e6, 5.2e9, 1400.0, 1500.0);
    let ep = et * e / (e - et);
    let material = format!(
        r#"[material]
density = {rho}
youngs_modulus = {e}
poisson_ratio = 0.3
law = "bilinear"
specific_heat = {{ form = "constant", value = {cp} }}
[material.bilinear]
yield_stress = {sy}
tangent_modulus = {et}
beta = 1.0
[thermal]
enabled = true
taylor_quinney = 0.9
[solver]
# Mass-scaled on purpose: the heating must follow the real heat capacity (docs/physics.md).
mass_scaling = 25.0"#
    );
    let (solver, started) = platen_compression(size, "heating", &material);
    let mass_scaling = solver.model.scenario.solver.mass_scaling;
    assert!(
        mass_scaling > 10.0,
        "the heating case is meant to run mass-scaled ({mass_scaling})"
    );
    let p = &solver.particles;
    // The heating uses the density of each step; elastic waves make it differ from the final
    // density by about p/K, so compare the mean error over the plastically deformed particles.
    let (mut err, mut hot): (f64, usize) = (0.0, 0);
    for i in 0..p.len() {
        let epsp = p.eps_p[i];
        if epsp > 0.01 {
            hot += 1;
            // Against the real density: mass scaling (used by the platen case) must not change
            // the heat capacity.
            let rho_real = p.rho[i] / mass_scaling;
            let expect = 0.9 / (rho_real * cp) * (sy * epsp + 0.5 * ep * epsp * epsp);
            err += ((p.temp[i] - 293.15) - expect).abs() / expect;
        }
    }
    let mut c = check(
        "heating",
        "mean relative error of the plastic temperature rise (particles with eps_p > 0.01)",
        if hot > 0 { err / hot as f64 } else { f64::NAN },
        0.0,
        "",
        0.02,
        &solver,
        started,
    );
    c.mode = Mode::Absolute;
    vec![c]
}

/// Friction heating: an elastic block under a box sliding over it with friction; the heat
/// the workpiece gains must be the set fraction of the friction work.
pub fn friction_heating(size: Size) -> Vec<Check> {
    let n = if size == Size::Fast { 10.0 } else { 20.0 };
    let (l, dx) = (4e-6, 4e-6 / n);
    let text = format!(
        r#"
name = "friction"
[workpiece]
dimension = "plane-strain"
size = [{l}, {h}, 0.0]
spacing = {dx}
width = 1e-6
fixed_faces = ["bottom", "left"]
fixed_layers = 2
[material]
density = 2000.0
youngs_modulus = 10e9
poisson_ratio = 0.3
law = "elastic"
specific_heat = {{ form = "constant", value = 700.0 }}
[tool]
kind = "box"
box_min = [-2e-6, {lo}, -1e-6]
box_max = [6e-6, 3e-6, 1e-6]
[kinematics]
end_time = 1.0
[contact]
friction = 0.4
[thermal]
enabled = true
friction_heat_fraction = 0.3
"#,
        h = l / 2.0,
        lo = l / 2.0 + 0.1 * dx,
    );
    let s = scenario_from(&text, &[]);
    let mut solver = solver_for(&s);
    solver.model.tool.as_mut().unwrap().velocity = DVec3::new(-5.0, -2.0, 0.0);
    let started = Instant::now();
    let heat_of = |s: &crate::sim::cpu::CpuSolver| {
        let p = &s.particles;
        (0..p.len())
            .map(|i| p.m[i] * 700.0 * (p.temp[i] - 293.15))
            .sum::<f64>()
            * s.model.force_scale
    };
    // The tool presses in for 0.05 us while it slides, then slides at constant depth to
    // 0.15 us. Heat and work are compared over the sliding at constant depth only (from
    // 0.06 us): while the tool presses in, the surface under it bulges sideways, so the slip
    // is not the tool's speed there.
    let (t_press, t_from, t_end) = (0.05e-6, 0.06e-6, 0.15e-6);
    let mut heat_from = None;
    let hist = step_until(&mut solver, t_end, |s, st| {
        if st.time > t_press {
            s.model.tool.as_mut().unwrap().velocity.y = 0.0;
        }
        if st.time >= t_from && heat_from.is_none() {
            heat_from = Some((st.time, heat_of(s)));
        }
    });
    let (t_snap, heat_snap) = heat_from.unwrap_or((f64::NAN, f64::NAN));
    let heat = heat_of(&solver) - heat_snap;
    // The friction work from the tool's side, independent of the contact's own friction
    // accumulator: the tangential force on the tool times the tool's sliding speed, summed
    // over the same steps (at constant depth the elastic block's surface barely moves).
    let tool_work: f64 = hist
        .iter()
        .filter(|h| h.time > t_snap)
        .map(|h| h.tool_force.x * 5.0 * h.dt)
        .sum::<f64>();
    let mut c = check(
        "friction",
        "heat gained / (0.3 x tangential tool force x sliding distance)",
        heat / (0.3 * tool_work),
        1.0,
        "",
        0.01,
        &solver,
        started,
    );
    if tool_work <= 0.0 {
        c.measured = f64::NAN;
    }
    vec![c]
}

/// Failure strain damage: particles that pass it fail, and a failed particle carries no
/// deviatoric stress and no tension.
pub fn damage_failure(size: Size) -> Vec<Check> {
    let material = r#"[material]
density = 1400.0
youngs_modulus = 5.2e9
poisson_ratio = 0.3
law = "bilinear"
damage = { kind = "failure-strain", failure_strain = 0.08 }
[material.bilinear]
yield_stress = 70e6"#;
    let (solver, started) = platen_compression(size, "damage", material);
    let p = &solver.particles;
    let failed: Vec<usize> = (0..p.len())
        .filter(|&i| p.flags[i] & flags::FAILED != 0)
        .collect();
    let worst_shear = failed.iter().map(|&i| p.von_mises(i)).fold(0.0, f64::max);
    let most_tension = failed.iter().map(|&i| -p.p[i]).fold(0.0, f64::max);
    let unfailed_over = (0..p.len())
        .filter(|&i| p.flags[i] & flags::FAILED == 0 && p.eps_p[i] > 0.08 + 1e-9)
        .count();
    let mut a = check(
        "damage",
        "failed particles",
        failed.len() as f64,
        1.0,
        "",
        0.0,
        &solver,
        started,
    );
    a.mode = Mode::AtLeast;
    let mut b = check(
        "damage",
        "largest von Mises stress + tension in a failed particle",
        worst_shear + most_tension,
        0.0,
        "Pa",
        0.0,
        &solver,
        started,
    );
    b.mode = Mode::Absolute;
    let mut c = check(
        "damage",
        "particles past the failure strain that did not fail",
        unfailed_over as f64,
        0.0,
        "",
        0.0,
        &solver,
        started,
    );
    c.mode = Mode::Absolute;
    vec![a, b, c]
}

const SILK: &str = r#"
[material]
density = 1400.0
youngs_modulus = 5.2e9
poisson_ratio = 0.3
"#;

/// Every flow law: bilinear, Cowper-Symonds at two rates, Johnson-Cook at two temperatures.
pub fn compression_all(size: Size) -> Vec<Check> {
    let mut out = Vec::new();
    let (sy, et, e) = (70e6, 172.4e6, 5.2e9);
    let ep = et * e / (e - et);
    let bilinear = format!(
        "{SILK}law = \"bilinear\"\n[material.bilinear]\nyield_stress = {sy}\ntangent_modulus = {et}\nbeta = 1.0\n"
    );
    out.extend(compression(
        size,
        "bilinear",
        &bilinear,
        1e6,
        293.15,
        &|epsp, _| sy + ep * epsp,
    ));
    let cs = format!(
        "{SILK}law = \"cowper-symonds\"\n[material.bilinear]\nyield_stress = {sy}\ntangent_modulus = {et}\nbeta = 1.0\n[material.cs]\np = 7.0\nd = 1140.0\n"
    );
    for rate in [1e4, 1e6] {
        let label = if rate < 1e5 {
            "Cowper-Symonds at 1e4 1/s"
        } else {
            "Cowper-Symonds at 1e6 1/s"
        };
        out.extend(compression(size, label, &cs, rate, 293.15, &|epsp, r| {
            (1.0 + (r / 1140.0).powf(1.0 / 7.0)) * (sy + ep * epsp)
        }));
    }
    let jc = r#"
[material]
density = 2328.0
youngs_modulus = 129.09e9
poisson_ratio = 0.273
law = "johnson-cook"
[material.jc]
a = 896.394e6
b = 529.273e6
n = 0.3758
c = 0.4242
m = 1.0
reference_strain_rate = 1.0
reference_temperature = 300.0
melting_temperature = 1688.15
"#;
    for temp in [300.0, 900.0] {
        let label = if temp < 500.0 {
            "Johnson-Cook at 300 K"
        } else {
            "Johnson-Cook at 900 K"
        };
        out.extend(compression(size, label, jc, 1e5, temp, &|epsp, r| {
            let ts = ((temp - 300.0) / (1688.15 - 300.0)).clamp(0.0, 1.0);
            (896.394e6 + 529.273e6 * epsp.powf(0.3758)) * (1.0 + 0.4242 * r.ln()) * (1.0 - ts)
        }));
    }
    out
}

/// Taylor bar impact, copper (Wilkins & Guinan 1973 conditions): final length 0.66 L0.
pub fn taylor_bar(size: Size) -> Vec<Check> {
    let (r0, l0, v) = (3.2e-3, 32.4e-3, 227.0);
    let dx = if size == Size::Fast {
        r0 / 3.0
    } else {
        r0 / 6.0
    };
    let text = format!(
        r#"
name = "taylor"
[workpiece]
dimension = "3d"
shape = "cylinder"
origin = [0.0, {y0}, 0.0]
outer_radius = {r0}
size = [0.0, {l0}, 0.0]
velocity = [0.0, {mv}, 0.0]
spacing = {dx}
[material]
density = 8930.0
youngs_modulus = 117e9
poisson_ratio = 0.35
law = "bilinear"
[material.bilinear]
yield_stress = 0.4e9
tangent_modulus = 0.1e9
beta = 1.0
[tool]
kind = "box"
box_min = [-0.03, -0.01, -0.03]
box_max = [0.03, 0.0, 0.03]
[kinematics]
end_time = 100e-6
[contact]
friction = 0.0
[solver]
# alpha = 1 dissipates enough impact energy to shorten the bar's plastic flow by 7 %
# (docs/validation.md, sensitivity table); 0.2 keeps the run stable.
av_alpha = 0.2
"#,
        y0 = 0.5 * dx,
        mv = -v,
    );
    // Checked at alpha = 0.2; reported at the built-in cutting scenarios' own stabilisation
    // (read from the built-in), which dissipates more.
    let (cutting, described) = super::cutting_stabilisation();
    let runs: [(String, Vec<String>, bool); 2] = [
        (
            "final length / L0 (AV alpha = 0.2, beta = 1)".into(),
            vec![],
            true,
        ),
        (
            format!("final length / L0 at the cutting settings ({described})"),
            cutting,
            false,
        ),
    ];
    let mut out = Vec::new();
    for (label, sets, checked) in runs {
        let s = scenario_from(&text, &sets);
        let mut solver = solver_for(&s);
        let started = Instant::now();
        step_until(&mut solver, 100e-6, |_, _| {});
        let p = &solver.particles;
        let (lo, hi) =
            p.x.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x.y), b.max(x.y))
                });
        let length = hi - lo + dx;
        let mut c = check(
            "taylor",
            &label,
            length / l0,
            0.66,
            "",
            0.05,
            &solver,
            started,
        );
        if !checked {
            c.mode = Mode::Reported;
        }
        out.push(c);
    }
    out
}

/// 1-D transient conduction: a sine temperature profile decays as exp(-alpha pi^2 t / L^2).
/// The boundary layers are held at the analytic solution; interior against theory.
pub fn heat_conduction(size: Size) -> Vec<Check> {
    let l = 0.01;
    let n = if size == Size::Fast { 40.0 } else { 80.0 };
    let dx = l / n;
    let mut out = Vec::new();
    for scheme in ["brookshaw", "pse"] {
        let layers = 4usize;
        let pad = layers as f64 * dx;
        let text = format!(
            r#"
name = "heat"
[workpiece]
dimension = "plane-strain"
origin = [{ox}, {ox}, 0.0]
size = [{sx}, {sy}, 0.0]
spacing = {dx}
fixed_temperature_faces = ["left", "right", "bottom", "top"]
fixed_layers = {layers}
initial_temperature = 300.0
[material]
density = 1000.0
youngs_modulus = 1e9
poisson_ratio = 0.3
law = "elastic"
specific_heat = {{ form = "constant", value = 1000.0 }}
conductivity = {{ form = "constant", value = 1.0 }}
[kinematics]
end_time = 1.0
[thermal]
enabled = true
conduction = "{scheme}"
[solver]
mechanics = false
"#,
            ox = -pad,
            sx = l + 2.0 * pad,
            sy = 10.0 * dx + 2.0 * pad,
        );
        let s = scenario_from(&text, &[]);
        let mut solver = solver_for(&s);
        let alpha = 1.0 / (1000.0 * 1000.0);
        let exact = |x: f64, t: f64| {
            300.0
                + 100.0
                    * (std::f64::consts::PI * x / l).sin()
                    * (-alpha * std::f64::consts::PI.powi(2) * t / (l * l)).exp()
        };
        for i in 0..solver.particles.len() {
            solver.particles.temp[i] = exact(solver.particles.x[i].x, 0.0);
        }
        let t_end = l * l / (alpha * std::f64::consts::PI.powi(2));
        let started = Instant::now();
        step_until(&mut solver, t_end, |s, st| {
            for i in 0..s.particles.len() {
                if s.particles.flags[i] & flags::FIX_T != 0 {
                    s.particles.temp[i] = exact(s.particles.x[i].x, st.time);
                }
            }
        });
        let t = solver.time();
        let p = &solver.particles;
        let mut worst: f64 = 0.0;
        for i in 0..p.len() {
            if p.flags[i] & flags::FIX_T == 0 {
                worst = worst.max((p.temp[i] - exact(p.x[i].x, t)).abs());
            }
        }
        let amplitude = exact(0.5 * l, t) - 300.0;
        let label = if scheme == "pse" {
            "PSE: max interior error / current amplitude"
        } else {
            "Brookshaw: max interior error / current amplitude"
        };
        let mut c = check(
            "heat",
            label,
            worst / amplitude,
            0.0,
            "",
            0.02,
            &solver,
            started,
        );
        c.mode = Mode::Absolute;
        out.push(c);
    }
    out
}

/// Free thermal expansion: an unconstrained elastic block raised uniformly by 1000 K (no
/// conduction, no other load) settles at the thermal strain alpha dT in every direction and no
/// stress (the stress-free density follows the temperature; docs/physics.md). Two spacings.
pub fn thermal_expansion(size: Size) -> Vec<Check> {
    let alpha = 2.6e-6;
    let dt_heat = 1000.0;
    let spacings: &[f64] = if size == Size::Fast {
        &[1.0e-6, 0.8e-6]
    } else {
        &[0.5e-6, 0.25e-6]
    };
    let mut out = Vec::new();
    for &dx in spacings {
        let text = format!(
            r#"
name = "expansion"
[workpiece]
dimension = "3d"
size = [8e-6, 8e-6, 8e-6]
spacing = {dx}
initial_temperature = 300.0
[material]
density = 2328.0
youngs_modulus = 130e9
poisson_ratio = 0.27
law = "elastic"
thermal_expansion = {{ form = "constant", value = {alpha} }}
[kinematics]
end_time = 1.0
[thermal]
enabled = true
conduction = "none"
"#
        );
        let s = scenario_from(&text, &[]);
        let mut solver = solver_for(&s);
        for t in solver.particles.temp.iter_mut() {
            *t += dt_heat;
        }
        // Start positions by particle id (the solver re-sorts its arrays).
        let mut x0 = vec![DVec3::ZERO; solver.particles.len()];
        for (i, &id) in solver.particles.id.iter().enumerate() {
            x0[id as usize] = solver.particles.x[i];
        }
        let c0 = x0.iter().fold(DVec3::ZERO, |a, b| a + *b) / x0.len() as f64;
        // A hundred wave transits; the strain and pressure are averaged over the last half.
        let c = solver.model.material.wave_speed(300.0);
        let t_end = 100.0 * 8e-6 / c;
        let started = Instant::now();
        let (mut strain, mut pressure, mut samples) = (0.0, 0.0, 0usize);
        step_until(&mut solver, t_end, |s, st| {
            if st.time < 0.5 * t_end {
                return;
            }
            let p = &s.particles;
            let c1 = p.x.iter().fold(DVec3::ZERO, |a, b| a + *b) / p.len() as f64;
            // The dilation that best maps the start onto now: sum(r . r0) / sum(r0 . r0) - 1.
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..p.len() {
                let r0 = x0[p.id[i] as usize] - c0;
                let r = p.x[i] - c1;
                num += r.dot(r0);
                den += r0.dot(r0);
            }
            strain += num / den - 1.0;
            pressure += p.p.iter().map(|v| v.abs()).sum::<f64>() / p.len() as f64;
            samples += 1;
        });
        let strain = strain / samples.max(1) as f64;
        let pressure = pressure / samples.max(1) as f64;
        out.push(check(
            "expansion",
            &format!("free thermal strain after 1000 K at dx = {} um", dx * 1e6),
            strain,
            alpha * dt_heat,
            "",
            0.05,
            &solver,
            started,
        ));
        // Against the pressure the same heating gives a fully held block, 3 K alpha dT.
        let (_, k) = solver.model.material.moduli(300.0);
        let mut c = check(
            "expansion",
            &format!(
                "mean |pressure| / held-block pressure at dx = {} um",
                dx * 1e6
            ),
            pressure / (3.0 * k * alpha * dt_heat),
            0.0,
            "",
            0.05,
            &solver,
            started,
        );
        c.mode = Mode::Absolute;
        out.push(c);
    }
    out
}

/// The silk scenario at coarse resolution: a chip forms above the uncut surface ahead of
/// the tool, and the cutting force is positive and steady within ±30 % after entry.
pub fn silk_cut(size: Size) -> Vec<Check> {
    let (dx, travel) = if size == Size::Fast {
        ("0.4e-6", "8e-6")
    } else {
        ("0.25e-6", "14.85e-6")
    };
    let loaded = crate::scenario::load(
        "silk-orthogonal",
        &[
            format!("workpiece.spacing={dx}"),
            format!("kinematics.travel={travel}"),
            "workpiece.size=[16e-6, 8e-6, 0.0]".into(),
        ],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut solver = solver_for(&loaded.scenario);
    let started = Instant::now();
    let end = solver.model.end_time;
    let hist = step_until(&mut solver, end, |_, _| {});
    let doc = solver.model.depth_of_cut;
    let v = solver.model.tool.as_ref().unwrap().velocity.length();
    // Entry: the tool has travelled two depths of cut into the workpiece.
    let entry = (2.0 * doc + solver.model.spacing) / v;
    let after: Vec<f64> = hist
        .iter()
        .filter(|h| h.time > entry)
        .map(|h| h.tool_force.x)
        .collect();
    let mean = after.iter().sum::<f64>() / after.len().max(1) as f64;
    let blocks = 8;
    let per = after.len() / blocks;
    let worst_block = (0..blocks)
        .map(|b| {
            let s = &after[b * per..(b + 1) * per];
            (s.iter().sum::<f64>() / s.len() as f64 - mean).abs() / mean.abs()
        })
        .fold(0.0, f64::max);
    let chip = chip_geometry(&solver.model, &solver.particles);
    let p = &solver.particles;
    let tool_x = solver.model.tool.as_ref().unwrap().position.x;
    let above = (0..p.len())
        .filter(|&i| p.x[i].y > solver.model.surface_y + 0.5 * doc && p.x[i].x < tool_x + 2.0 * doc)
        .count();
    let at_least = |quantity: &str, measured: f64, bound: f64, unit: &'static str| {
        let mut c = check(
            "silk-cut", quantity, measured, bound, unit, 0.0, &solver, started,
        );
        c.mode = Mode::AtLeast;
        c
    };
    let mut out = vec![
        at_least(
            "particles above the uncut surface + doc/2 ahead of the tool",
            above as f64,
            20.0,
            "",
        ),
        at_least("mean cutting force after entry", mean, 1e-12, "N"),
        at_least(
            "chip thickness ratio (a chip was found in front of the rake face)",
            chip.as_ref().map_or(f64::NAN, |c| c.thickness / doc),
            1.0,
            "",
        ),
    ];
    let mut c = check(
        "silk-cut",
        "largest block-mean deviation of cutting force from its mean",
        worst_block,
        0.0,
        "",
        0.3,
        &solver,
        started,
    );
    c.mode = Mode::Absolute;
    out.push(c);
    out
}
