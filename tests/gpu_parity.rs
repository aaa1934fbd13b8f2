//! CPU/GPU parity: the same scenario on both back ends for 200 steps. Needs a GPU adapter;
//! on a machine without one, Mesa's lavapipe (apt-get install mesa-vulkan-drivers libvulkan1).
//! A missing adapter fails the test with that message; it never passes silently.

use glam::DVec3;
use swarf::sim::cpu::CpuSolver;
use swarf::sim::gpu::GpuSolver;
use swarf::sim::{build, Particles, Solver};
use swarf::validation::scenario_from;

fn rel_l2(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    if den == 0.0 {
        // A field that stays zero on the reference: its absolute norm must be round-off.
        return if num.sqrt() < 1e-9 { 0.0 } else { num.sqrt() };
    }
    (num / den).sqrt()
}

fn flat_v(v: &[DVec3]) -> Vec<f64> {
    v.iter().flat_map(|x| [x.x, x.y, x.z]).collect()
}

struct Parity {
    displacement: f64,
    velocity: f64,
    stress: f64,
    plastic: f64,
    temperature: f64,
    heated: bool,
    failed: (usize, usize),
}

/// Run both back ends from the same start; `init` sets initial fields on the particles.
fn run_pair(text: &str, overrides: &[String], init: &dyn Fn(&mut Particles)) -> Parity {
    let s = scenario_from(text, overrides);
    let (mut p, m) = build(&s, std::path::Path::new(".")).unwrap();
    init(&mut p);
    let x0 = p.x.clone();
    let mut cpu = CpuSolver::new(m.clone(), p.clone());
    let mut gpu = GpuSolver::with_default_adapter(m, p)
        .unwrap_or_else(|e| panic!("GPU back end unavailable: {e}"));
    for _ in 0..200 {
        cpu.step().unwrap();
        gpu.step().unwrap();
    }
    let (tc, tg) = (cpu.time(), gpu.time());
    assert!(
        (tc - tg).abs() <= 1e-3 * tc,
        "simulated times differ: cpu {tc:e} s, gpu {tg:e} s"
    );
    // The CPU back end re-sorts its particles; compare in id order.
    let c = cpu.particles().clone();
    let order = c.index_of_ids();
    let g = gpu.particles().clone();
    let pick = |v: &Vec<DVec3>| -> Vec<DVec3> { order.iter().map(|&k| v[k as usize]).collect() };
    let cx = pick(&c.x);
    let disp_c: Vec<DVec3> = cx.iter().zip(&x0).map(|(a, b)| *a - *b).collect();
    let disp_g: Vec<DVec3> = g.x.iter().zip(&x0).map(|(a, b)| *a - *b).collect();
    let stress = |p: &Particles, idx: &dyn Fn(usize) -> usize| -> Vec<f64> {
        (0..p.len())
            .flat_map(|k| {
                let s = p.stress(idx(k));
                [
                    s.x_axis.x, s.y_axis.y, s.z_axis.z, s.y_axis.x, s.z_axis.x, s.z_axis.y,
                ]
            })
            .collect()
    };
    let sc = stress(&c, &|k| order[k] as usize);
    let sg = stress(&g, &|k| k);
    let epc: Vec<f64> = order.iter().map(|&k| c.eps_p[k as usize]).collect();
    Parity {
        displacement: rel_l2(&flat_v(&disp_g), &flat_v(&disp_c)),
        velocity: rel_l2(&flat_v(&g.v), &flat_v(&pick(&c.v))),
        stress: rel_l2(&sg, &sc),
        plastic: if epc.iter().any(|&e| e > 0.0) {
            rel_l2(&g.eps_p, &epc)
        } else {
            0.0
        },
        temperature: {
            let tc: Vec<f64> = order.iter().map(|&k| c.temp[k as usize] - 293.15).collect();
            let tg: Vec<f64> = g.temp.iter().map(|t| t - 293.15).collect();
            if tc.iter().any(|&t| t != 0.0) {
                rel_l2(&tg, &tc)
            } else {
                0.0
            }
        },
        heated: c.temp.iter().any(|&t| t > 293.15 + 1e-9),
        failed: (
            c.flags
                .iter()
                .filter(|&&f| f & swarf::sim::flags::FAILED != 0)
                .count(),
            g.flags
                .iter()
                .filter(|&&f| f & swarf::sim::flags::FAILED != 0)
                .count(),
        ),
    }
}

fn block(dim: &str, law: &str) -> String {
    let size = if dim == "3d" {
        "[12e-6, 12e-6, 12e-6]"
    } else {
        "[40e-6, 40e-6, 0.0]"
    };
    format!(
        r#"
name = "parity"
[workpiece]
dimension = "{dim}"
size = {size}
spacing = 1e-6
fixed_faces = ["bottom"]
fixed_layers = 2
[material]
density = 2700.0
youngs_modulus = 70e9
poisson_ratio = 0.33
{law}
[kinematics]
end_time = 1.0
"#
    )
}

const BILINEAR: &str = "law = \"bilinear\"\n[material.bilinear]\nyield_stress = 200e6\ntangent_modulus = 1e9\nbeta = 0.5\n";
const CS: &str = "law = \"cowper-symonds\"\n[material.bilinear]\nyield_stress = 200e6\ntangent_modulus = 1e9\n[material.cs]\np = 7.0\nd = 1140.0\n";
const JC: &str = "law = \"johnson-cook\"\n[material.jc]\na = 300e6\nb = 400e6\nn = 0.4\nc = 0.02\nm = 1.0\nreference_temperature = 293.15\nmelting_temperature = 900.0\n";
const ELASTIC: &str = "law = \"elastic\"\n";

/// A swirling, compressing velocity field that drives every particle plastic within 200 steps.
fn swirl(p: &mut Particles) {
    let c = p.x.iter().fold(DVec3::ZERO, |a, b| a + *b) / p.len() as f64;
    for i in 0..p.len() {
        if p.flags[i] & swarf::sim::flags::FIX_X != 0 {
            continue;
        }
        let r = p.x[i] - c;
        let v = DVec3::new(-r.y, r.x, 0.0) * 2e7 + DVec3::new(0.0, -r.y, 0.0) * 3e7;
        p.v[i] = if p.x[i].z == 0.0 && c.z == 0.0 {
            v.with_z(0.0)
        } else {
            v + DVec3::new(0.0, 0.0, r.x * 1e7)
        };
    }
}

fn assert_parity(label: &str, r: Parity) {
    println!(
        "{label}: displacement {:.2e}, velocity {:.2e}, stress {:.2e}, plastic strain {:.2e}, temperature rise {:.2e}, failed cpu/gpu {}/{}",
        r.displacement, r.velocity, r.stress, r.plastic, r.temperature, r.failed.0, r.failed.1
    );
    let (fc, fg) = r.failed;
    assert!(
        (fc as f64 - fg as f64).abs() <= 0.01 * fc.max(1) as f64 + 1.0,
        "{label}: {fc} particles failed on the CPU, {fg} on the GPU"
    );
    for (what, v) in [
        ("displacement", r.displacement),
        ("velocity", r.velocity),
        ("stress", r.stress),
        ("plastic strain", r.plastic),
        ("temperature rise", r.temperature),
    ] {
        assert!(
            v < 1e-3,
            "{label}: relative L2 difference of {what} is {v:.3e} (allowed 1e-3)"
        );
    }
}

#[test]
fn parity_every_flow_law_plane_strain_and_3d() {
    for dim in ["plane-strain", "3d"] {
        for (name, law) in [
            ("elastic", ELASTIC),
            ("bilinear", BILINEAR),
            ("cowper-symonds", CS),
            ("johnson-cook", JC),
        ] {
            assert_parity(
                &format!("{dim} {name}"),
                run_pair(&block(dim, law), &[], &swirl),
            );
        }
    }
}

#[test]
fn parity_with_damage_and_thermal() {
    let damage =
        vec!["material.damage={ kind = \"failure-strain\", failure_strain = 0.02 }".to_string()];
    let r = run_pair(&block("plane-strain", BILINEAR), &damage, &swirl);
    assert!(r.failed.0 > 0, "the damage case must fail some particles");
    assert_parity("plane-strain bilinear + failure strain", r);
    let thermal = vec!["thermal.enabled=true".to_string()];
    let r = run_pair(&block("plane-strain", JC), &thermal, &swirl);
    assert!(
        r.heated,
        "plastic heating must raise the temperature in the thermal case"
    );
    assert_parity("plane-strain johnson-cook + plastic heating", r);
    assert_parity(
        "3d johnson-cook + plastic heating",
        run_pair(&block("3d", JC), &thermal, &swirl),
    );
    // Thermal expansion and melting: started just below the melting range, the plastic heat
    // carries particles into it, and the heated material expands.
    let melt = vec![
        "thermal.enabled=true".to_string(),
        "material.thermal_expansion={ form = \"constant\", value = 2e-5 }".to_string(),
        "material.melting={ temperature = 600.0, latent_heat = 4e4, range = 20.0 }".to_string(),
    ];
    let hot = |p: &mut Particles| {
        swirl(p);
        for t in p.temp.iter_mut() {
            *t = 589.0;
        }
    };
    let r = run_pair(&block("plane-strain", JC), &melt, &hot);
    assert_parity("plane-strain johnson-cook + expansion + melting", r);
    // Regularised brittle fracture: the swirl's tension cracks particles on both back ends.
    let brittle = vec![
        "material.damage={ kind = \"brittle\", tensile_strength = 150e6, fracture_toughness = 0.2e6 }"
            .to_string(),
    ];
    let r = run_pair(&block("plane-strain", BILINEAR), &brittle, &swirl);
    assert!(r.failed.0 > 0, "the brittle case must crack some particles");
    assert_parity("plane-strain bilinear + brittle fracture", r);
}

/// Tool contact and friction: the silk cut at coarse resolution with the tool moving fast
/// into the workpiece; state and tool-force history on both back ends.
fn cut_pair(scenario: &str, overrides: &[&str], steps: usize) -> (Parity, f64, f64) {
    let mut sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    sets.push("kinematics.start_gap=0.0".into());
    let loaded = swarf::scenario::load(scenario, &sets).unwrap();
    let (p, m) = build(&loaded.scenario, &loaded.base_dir).unwrap();
    let x0 = p.x.clone();
    let mut cpu = CpuSolver::new(m.clone(), p.clone());
    let mut gpu = GpuSolver::with_default_adapter(m, p)
        .unwrap_or_else(|e| panic!("GPU back end unavailable: {e}"));
    let (mut fc, mut fg) = (Vec::new(), Vec::new());
    for k in 0..steps {
        let _ = k;
        let (a, b) = (cpu.step().unwrap(), gpu.step().unwrap());
        if k == steps - 1 {
            let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(1e-300);
            assert!(
                rel(a.max_von_mises, b.max_von_mises) < 1e-3,
                "peak von Mises {} vs {}",
                a.max_von_mises,
                b.max_von_mises
            );
            assert!(
                a.particles_in_contact.abs_diff(b.particles_in_contact) <= 1,
                "contact counts differ: cpu {} gpu {}, forces {:?} {:?}",
                a.particles_in_contact,
                b.particles_in_contact,
                a.tool_force,
                b.tool_force
            );
        }
        fc.push(a.tool_force);
        fg.push(b.tool_force);
    }
    // Force history: the largest difference of the running mean over the last half, relative
    // to the mean cutting force.
    let half = steps / 2;
    let mean = |f: &[DVec3]| f.iter().fold(DVec3::ZERO, |a, b| a + *b) / f.len() as f64;
    let (mc, mg) = (mean(&fc[half..]), mean(&fg[half..]));
    let force_diff = (mc - mg).length() / mc.length();
    let c = cpu.particles().clone();
    let order = c.index_of_ids();
    let g = gpu.particles().clone();
    let cx: Vec<DVec3> = order.iter().map(|&k| c.x[k as usize]).collect();
    let cv: Vec<DVec3> = order.iter().map(|&k| c.v[k as usize]).collect();
    let dc: Vec<DVec3> = cx.iter().zip(&x0).map(|(a, b)| *a - *b).collect();
    let dg: Vec<DVec3> = g.x.iter().zip(&x0).map(|(a, b)| *a - *b).collect();
    let sc: Vec<f64> = order
        .iter()
        .flat_map(|&k| {
            let s = c.stress(k as usize);
            [s.x_axis.x, s.y_axis.y, s.z_axis.z, s.y_axis.x]
        })
        .collect();
    let sg: Vec<f64> = (0..g.len())
        .flat_map(|k| {
            let s = g.stress(k);
            [s.x_axis.x, s.y_axis.y, s.z_axis.z, s.y_axis.x]
        })
        .collect();
    let epc: Vec<f64> = order.iter().map(|&k| c.eps_p[k as usize]).collect();
    let tc: Vec<f64> = order
        .iter()
        .map(|&k| c.temp[k as usize] - c.temp[k as usize].min(293.15))
        .collect();
    let tg: Vec<f64> = g.temp.iter().map(|t| t - t.min(293.15)).collect();
    let r = Parity {
        displacement: rel_l2(&flat_v(&dg), &flat_v(&dc)),
        velocity: rel_l2(&flat_v(&g.v), &flat_v(&cv)),
        stress: rel_l2(&sg, &sc),
        plastic: rel_l2(&g.eps_p, &epc),
        temperature: if tc.iter().any(|&t| t > 0.0) {
            rel_l2(&tg, &tc)
        } else {
            0.0
        },
        heated: tc.iter().any(|&t| t > 0.0),
        failed: (0, 0),
    };
    (r, force_diff, mc.x)
}

#[test]
/// Speed-dependent friction (mu from 0.42 falling to 0.12 over 20 m/s of sliding) included.
fn parity_with_tool_contact_friction_and_friction_heat() {
    let (r, force_diff, fc) = cut_pair(
        "silk-orthogonal",
        &[
            "workpiece.spacing=0.4e-6",
            "workpiece.size=[8e-6, 6e-6, 0.0]",
            "kinematics.cutting_speed=50",
            "thermal.enabled=true",
            "thermal.friction_heat_fraction=0.5",
            "contact.friction_speed_drop=0.3",
            "contact.friction_decay_speed=20",
        ],
        200,
    );
    println!("cut: force history difference {force_diff:.2e}, mean cutting force {fc:.3e} N");
    assert!(
        fc > 0.0,
        "the tool must be cutting: mean cutting force {fc}"
    );
    assert!(r.heated, "friction must heat the workpiece");
    assert!(
        force_diff < 0.01,
        "tool-force histories differ by {:.2} %",
        100.0 * force_diff
    );
    assert_parity("plane-strain cut with contact and friction", r);
}

#[test]
fn parity_3d_scratch_with_a_grain() {
    let (r, force_diff, fc) = cut_pair(
        "silk-orthogonal",
        &[
            "workpiece.dimension=\"3d\"",
            "workpiece.size=[8e-6, 4e-6, 6e-6]",
            "workpiece.spacing=0.5e-6",
            "workpiece.fixed_faces=[\"bottom\", \"left\"]",
            "tool.kind=\"grain\"",
            "tool.flat_width=2e-6",
            "tool.flat_length=3e-6",
            "tool.rake_angle_deg=-20",
            "tool.height=3e-6",
            "kinematics.depth_of_cut=1e-6",
            "kinematics.cutting_speed=50",
        ],
        200,
    );
    println!(
        "3-D scratch: force history difference {force_diff:.2e}, mean cutting force {fc:.3e} N"
    );
    assert!(
        fc > 0.0,
        "the grain must be cutting: mean cutting force {fc}"
    );
    assert!(
        force_diff < 0.01,
        "tool-force histories differ by {:.2} %",
        100.0 * force_diff
    );
    assert_parity("3-D scratch with a grain", r);
}

#[test]
fn parity_silicon_scratch_with_temperature_dependent_properties_and_pse_conduction() {
    let (r, force_diff, fc) = cut_pair(
        "silicon-scratch",
        &[
            "workpiece.size=[10e-6, 4e-6, 8e-6]",
            "workpiece.spacing=1e-6",
            "tool.flat_length=4e-6",
            "tool.height=2e-6",
            "kinematics.cutting_speed=200",
        ],
        200,
    );
    println!("silicon: force history difference {force_diff:.2e}, mean cutting force {fc:.3e} N");
    assert!(
        fc > 0.0,
        "the grain must be cutting: mean cutting force {fc}"
    );
    assert!(
        r.heated,
        "plastic and friction heat must raise the temperature"
    );
    assert!(
        force_diff < 0.01,
        "tool-force histories differ by {:.2} %",
        100.0 * force_diff
    );
    assert_parity("3-D silicon scratch, JC with E(T), c_p(T), k(T), PSE", r);
}

#[test]
fn parity_plane_strain_cut_with_brookshaw_conduction() {
    let (r, force_diff, _) = cut_pair(
        "silk-orthogonal",
        &[
            "workpiece.spacing=0.4e-6",
            "workpiece.size=[8e-6, 6e-6, 0.0]",
            "kinematics.cutting_speed=50",
            "thermal.enabled=true",
            "thermal.conduction=\"brookshaw\"",
            "thermal.friction_heat_fraction=0.5",
            "material.conductivity={ form = \"constant\", value = 50.0 }",
        ],
        200,
    );
    assert!(r.heated, "friction must heat the workpiece");
    assert!(
        force_diff < 0.01,
        "tool-force histories differ by {:.2} %",
        100.0 * force_diff
    );
    assert_parity("plane-strain cut with Brookshaw conduction", r);
}

#[test]
fn parity_heat_only_and_moving_constraint_reaction() {
    // Heat only: a strip with a sine temperature profile, PSE conduction, ends held.
    let text = r#"
name = "heat-parity"
[workpiece]
dimension = "plane-strain"
size = [40e-6, 8e-6, 0.0]
spacing = 1e-6
fixed_temperature_faces = ["left", "right"]
fixed_layers = 2
initial_temperature = 300.0
[material]
density = 2000.0
youngs_modulus = 1e9
poisson_ratio = 0.3
law = "elastic"
specific_heat = { form = "power", a = 498.243, b = 0.0978, offset = 273.0 }
conductivity = { form = "logarithmic", a = -32.98, b = 251.62, offset = 273.0 }
[kinematics]
end_time = 1.0
[thermal]
enabled = true
conduction = "pse"
[solver]
mechanics = false
"#;
    let r = run_pair(text, &[], &|p: &mut Particles| {
        for i in 0..p.len() {
            p.temp[i] = 300.0 + 200.0 * (std::f64::consts::PI * p.x[i].x / 40e-6).sin();
        }
    });
    assert_parity("heat only, PSE with T-dependent c_p and k", r);
    let tables = text
        .replace(
            "specific_heat = { form = \"power\", a = 498.243, b = 0.0978, offset = 273.0 }",
            "specific_heat = { form = \"table\", points = [[250.0, 600.0], [400.0, 750.0], [600.0, 820.0]] }",
        )
        .replace(
            "conductivity = { form = \"logarithmic\", a = -32.98, b = 251.62, offset = 273.0 }",
            "conductivity = { form = \"table\", points = [[250.0, 60.0], [350.0, 45.0], [450.0, 38.0], [550.0, 30.0]] }",
        );
    assert!(tables.contains("table"), "the table variant of the strip");
    let r = run_pair(
        &tables,
        &["thermal.conduction=\"brookshaw\"".into()],
        &|p: &mut Particles| {
            for i in 0..p.len() {
                p.temp[i] = 300.0 + 200.0 * (std::f64::consts::PI * p.x[i].x / 40e-6).sin();
            }
        },
    );
    assert_parity("heat only, Brookshaw with tabulated c_p and k", r);

    // A platen layer driven down: the reaction on the moving constraint on both back ends.
    let s = scenario_from(&block("3d", BILINEAR), &[]);
    let (mut p, m) = build(&s, std::path::Path::new(".")).unwrap();
    let top = p.x.iter().map(|x| x.y).fold(f64::NEG_INFINITY, f64::max);
    for i in 0..p.len() {
        if p.x[i].y > top - 0.5e-6 {
            p.flags[i] |= swarf::sim::flags::FIX_Y;
            p.v_fixed[i] = DVec3::new(0.0, -20.0, 0.0);
            p.v[i].y = -20.0;
        }
    }
    let mut cpu = CpuSolver::new(m.clone(), p.clone());
    let mut gpu = GpuSolver::with_default_adapter(m, p)
        .unwrap_or_else(|e| panic!("GPU back end unavailable: {e}"));
    let (mut a, mut b) = (Default::default(), Default::default());
    for _ in 0..200 {
        a = cpu.step().unwrap();
        b = gpu.step().unwrap();
    }
    let (a, b): (swarf::sim::StepStats, swarf::sim::StepStats) = (a, b);
    let diff = (a.reaction_moving - b.reaction_moving).length() / a.reaction_moving.length();
    println!(
        "moving reaction: cpu {:?} gpu {:?} ({diff:.2e}); external work {:.4e} / {:.4e} J",
        a.reaction_moving, b.reaction_moving, a.external, b.external
    );
    // The block pushes the platen layer up, so the constraint holding it pushes down.
    assert!(
        a.reaction_moving.y < 0.0,
        "the block must push back on the platen"
    );
    assert!(diff < 0.01, "reactions differ by {:.2} %", 100.0 * diff);
    assert!(
        (a.external - b.external).abs() / a.external.abs() < 0.01,
        "external work differs"
    );
}

/// Two GPU runs of a cut that forms a chip give bit-identical states: each cell's particle
/// list is sorted after the atomic scatter, so every neighbour sum runs in the same order.
#[test]
fn gpu_runs_are_reproducible_bit_for_bit() {
    let loaded = swarf::scenario::load(
        "silk-orthogonal",
        &[
            "workpiece.spacing=0.5e-6".into(),
            "kinematics.cutting_speed=50".into(),
            "kinematics.start_gap=0.0".into(),
        ],
    )
    .unwrap();
    let run = || {
        let (p, m) = build(&loaded.scenario, &loaded.base_dir).unwrap();
        let mut gpu = GpuSolver::with_default_adapter(m, p)
            .unwrap_or_else(|e| panic!("GPU back end unavailable: {e}"));
        for _ in 0..300 {
            gpu.step().unwrap();
        }
        let p = gpu.particles().clone();
        (p.x, p.s, p.eps_p)
    };
    let (a, b) = (run(), run());
    assert!(a.2.iter().any(|&e| e > 0.0), "the cut deforms plastically");
    assert!(a.0 == b.0, "positions differ between two GPU runs");
    assert!(a.1 == b.1, "stresses differ between two GPU runs");
    assert!(a.2 == b.2, "plastic strains differ between two GPU runs");
}

/// Particles thrown out of the domain are frozen at its edge on both back ends, at the same
/// step: failed ones are fragments (counted, the run goes on), more than 1 % thrown out intact
/// stops the run with one of them named.
#[test]
fn parity_of_particles_thrown_out_of_the_domain() {
    use swarf::sim::{flags, SimError};
    let text = r#"
name = "ejection"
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
    // Throw the `count` highest particles upward, clear of the block; the first `failed` of
    // them already failed (fragments). Returns their ids.
    let throw = |p: &mut Particles, count: usize, failed: usize| -> Vec<u32> {
        let mut top: Vec<usize> = (0..p.len()).collect();
        top.sort_by(|&a, &b| p.x[b].y.total_cmp(&p.x[a].y).then(a.cmp(&b)));
        top.iter()
            .take(count)
            .enumerate()
            .map(|(k, &i)| {
                p.x[i].y += 3e-6;
                p.v[i] = DVec3::new(0.0, 1e4, 0.0);
                if k < failed {
                    p.flags[i] |= flags::FAILED;
                }
                p.id[i]
            })
            .collect()
    };
    let s = scenario_from(text, &[]);
    let pair = |count: usize, failed: usize| {
        let (mut p, m) = build(&s, std::path::Path::new(".")).unwrap();
        let ids = throw(&mut p, count, failed);
        let cpu = CpuSolver::new(m.clone(), p.clone());
        let gpu = GpuSolver::with_default_adapter(m, p)
            .unwrap_or_else(|e| panic!("GPU back end unavailable: {e}"));
        (cpu, gpu, ids)
    };

    // One intact particle and two fragments: all three frozen, at the same steps, run goes on.
    let (mut cpu, mut gpu, ids) = pair(3, 2);
    for step in 0..60 {
        cpu.step()
            .unwrap_or_else(|e| panic!("cpu, step {step}: {e}"));
        gpu.step()
            .unwrap_or_else(|e| panic!("gpu, step {step}: {e}"));
        assert_eq!(
            cpu.ejected(),
            gpu.ejected(),
            "step {step}: particles ejected cpu/gpu differ"
        );
    }
    assert_eq!(
        gpu.ejected(),
        3,
        "the thrown particles were not ejected in 60 steps"
    );
    let (lo, hi) = cpu.model().domain;
    let g = gpu.particles().clone();
    for id in &ids {
        let i = (0..g.len()).find(|&i| g.id[i] == *id).unwrap();
        let (x, v) = (g.x[i], g.v[i]);
        // f32 positions relative to the domain's corner: allow their round-off at the edge.
        let tol = DVec3::splat(1e-6 * (hi - lo).max_element());
        assert!(
            x.cmpge(lo - tol).all() && x.cmple(hi + tol).all(),
            "particle {id} at {x} m is not held at the domain's edge"
        );
        assert!(
            (x.y - hi.y).abs() <= tol.y,
            "particle {id} at y = {} m, the domain's top is {} m",
            x.y,
            hi.y
        );
        assert_eq!(v, DVec3::ZERO, "particle {id} still moves");
        assert!(
            g.flags[i] & flags::FAILED != 0,
            "particle {id} is not marked failed"
        );
        assert!(
            g.stress(i) == glam::DMat3::ZERO,
            "particle {id} kept its stress"
        );
    }
    // The block the particles left is the same on both back ends.
    let c = cpu.particles().clone();
    let order = c.index_of_ids();
    let cv: Vec<DVec3> = order.iter().map(|&k| c.v[k as usize]).collect();
    let d = rel_l2(&flat_v(&g.v), &flat_v(&cv));
    assert!(d < 1e-3, "velocities differ after the ejection: {d:.3e}");

    // Two intact particles thrown out (more than 1 % of 64): both back ends stop at one step
    // and name a thrown particle.
    let (mut cpu, mut gpu, ids) = pair(2, 0);
    let stop = |s: &mut dyn Solver| -> (u64, u32) {
        for _ in 0..60 {
            match s.step() {
                Ok(_) => {}
                Err(SimError::LeftDomain { step, id, .. }) => return (step, id),
                Err(e) => panic!("{}: unexpected error {e}", s.backend_name()),
            }
        }
        panic!("{}: the run did not stop in 60 steps", s.backend_name())
    };
    let (sc, ic) = stop(&mut cpu);
    let (sg, ig) = stop(&mut gpu);
    assert_eq!(sc, sg, "the CPU stopped at step {sc}, the GPU at {sg}");
    assert!(
        ids.contains(&ic) && ids.contains(&ig),
        "named {ic} (cpu), {ig} (gpu); thrown {ids:?}"
    );
}
