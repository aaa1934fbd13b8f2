//! The candidate mechanisms the diagnosis can switch on, and the calibrated base parameters it
//! may recalibrate. Each is a lever on ordinary scenario options (or, for the sensor, on the
//! recording set's measurement chain) with one parameter θ: θ = 0 is the base run exactly, the
//! finite-difference step is a moderate strength of the mechanism, and the bounds are what the
//! physics allows (a sign where the physics demands one: fracture and damage only weaken).
//! The physics of each lever is in the solver (docs/physics.md); this module only names them.

use crate::recording::chain::{Dynamometer, MeasurementChain};
use crate::scenario::{Damage, Law, Scenario, ToolKind};

/// How θ becomes scenario options or a chain.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Lever {
    /// `key = base + θ`.
    Offset { key: String, base: f64 },
    /// `key = base · exp(θ)`.
    LogScale { key: String, base: f64 },
    /// `key = θ` (0 in the base scenario).
    Value { key: String },
    /// A failure strain 1/θ (θ = 0: no damage).
    FailureStrain,
    /// Regularised brittle fracture with tensile strength 1/θ (θ in 1/Pa) and a fixed toughness.
    BrittleStrength { toughness: f64 },
    /// Thermal softening of the bilinear / Cowper–Symonds yield stress with slope θ (1/K),
    /// switching the temperature on where the scenario has it off (θ = 0: the scenario as it is).
    ThermalSoftening { enable_thermal: bool },
    /// The dynamometer's inverse eigenfrequency 1/f_n = base + θ (s); a manifest without a
    /// dynamometer gets one with `damping` when θ > 0.
    SensorPeriod { base: f64, damping: f64 },
}

/// One parameter the diagnosis can move.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Candidate {
    /// Short name, used in file names and verdict.json.
    pub id: String,
    /// What it is, for a person.
    pub name: String,
    /// What θ means, with its unit.
    pub parameter: String,
    pub unit: String,
    pub lever: Lever,
    /// Finite-difference step in θ.
    pub step: f64,
    /// Allowed θ.
    pub bounds: (f64, f64),
    /// Why the bounds are one-sided, if they are.
    pub sign_reason: Option<String>,
}

impl Candidate {
    /// The scenario overrides at θ (none at θ = 0 for the mechanisms' own levers).
    pub fn overrides(&self, theta: f64) -> Vec<String> {
        match &self.lever {
            Lever::Offset { key, base } => vec![format!("{key}={:?}", base + theta)],
            Lever::LogScale { key, base } => vec![format!("{key}={:?}", base * theta.exp())],
            Lever::Value { key } if theta != 0.0 => vec![format!("{key}={theta:?}")],
            Lever::FailureStrain if theta > 0.0 => vec![
                "material.damage.kind=\"failure-strain\"".into(),
                format!("material.damage.failure_strain={:?}", 1.0 / theta),
            ],
            Lever::ThermalSoftening { enable_thermal } if theta > 0.0 => {
                let mut o = vec![format!("material.bilinear.thermal_softening={theta:?}")];
                if *enable_thermal {
                    o.push("thermal.enabled=true".into());
                }
                o
            }
            Lever::BrittleStrength { toughness } if theta > 0.0 => vec![
                "material.damage.kind=\"brittle\"".into(),
                format!("material.damage.tensile_strength={:?}", 1.0 / theta),
                format!("material.damage.fracture_toughness={toughness:?}"),
            ],
            _ => Vec::new(),
        }
    }

    /// Whether θ acts on the measurement chain rather than the simulation.
    pub fn on_chain(&self) -> bool {
        matches!(self.lever, Lever::SensorPeriod { .. })
    }

    /// The chain at θ (the set's own for the simulation's levers). A sensor period so short
    /// that its eigenfrequency reaches a quarter of the sampling rate leaves the chain as stated:
    /// the sampled chain cannot hold a resonance at or above half the rate (the filter is
    /// refused there), and one above a quarter settles within four samples, which no reduction
    /// sees; so a fit or a power calculation near θ = 0 of a set whose manifest states no
    /// dynamometer gets the stated chain, as θ = 0 does.
    pub fn chain(&self, base: &MeasurementChain, theta: f64) -> MeasurementChain {
        let mut c = base.clone();
        if let Lever::SensorPeriod { base: p0, damping } = self.lever {
            let period = p0 + theta;
            let eigenfrequency = 1.0 / period;
            if period > 0.0 && eigenfrequency < 0.25 * c.sampling_rate {
                let damping = c.dynamometer.map_or(damping, |d| d.damping);
                c.dynamometer = Some(Dynamometer {
                    eigenfrequency,
                    damping,
                });
            }
        }
        c
    }
}

/// The levers for a scenario: the calibrated base parameters (what a recalibration may move)
/// and the candidate mechanisms that apply to it, with the reasons others do not.
pub struct Catalogue {
    pub calibrated: Vec<Candidate>,
    pub candidates: Vec<Candidate>,
    /// Candidates left out, and why.
    pub not_applicable: Vec<(String, String)>,
}

/// What the set tells the catalogue about the cuts: the largest cut length before a cut (m),
/// the smallest depth of cut (m), the base run's largest normal force (N) and the time scale of
/// the recorded engagement (s), when known.
#[derive(Debug, Clone, Copy, Default)]
pub struct SetScales {
    pub max_cut_length_before: f64,
    pub min_depth: f64,
    pub base_normal_force: Option<f64>,
    pub engagement_time: Option<f64>,
}

/// The brittle lever's step in 1/σ_t (1/Pa) where the spacing allows it: σ_t = 2 GPa.
pub const BRITTLE_STEP: f64 = 1.0 / 2e9;

/// The brittle lever's upper bound in 1/σ_t (1/Pa): σ_t = 0.2 GPa.
pub const BRITTLE_WEAKEST: f64 = 1.0 / 2e8;

/// The brittle lever's finite-difference step for this scenario: `BRITTLE_STEP`, or where the
/// crack band at this spacing (the smoothing length) would snap back at that strength (a
/// band needs w < 2 M G_f / σ_t², docs/physics.md), the strength at which the band is 0.8 of
/// its limit width: σ_t = √(0.8 · 2 M G_f / w). A strong material's fracture cannot be
/// represented at a coarse spacing, so the step there is a weaker one (and the scenario check
/// would refuse the default step's every run).
pub fn brittle_step(s: &Scenario) -> f64 {
    let m = &s.material;
    let band = crate::material::BrittleFracture {
        tensile_strength: 1.0 / BRITTLE_STEP,
        toughness: SILICON_TOUGHNESS,
        residual_friction: 0.5,
        band_width: s.solver.h_over_dx * s.workpiece.spacing,
    };
    let limit = band.max_band_width(m.youngs_modulus, m.poisson_ratio);
    if !(limit.is_finite() && band.band_width > 0.0) {
        return BRITTLE_STEP;
    }
    // The limit scales as 1/σ_t²: the strongest strength whose band is 0.8 of the limit.
    let strongest = band.tensile_strength * (0.8 * limit / band.band_width).sqrt();
    BRITTLE_STEP.max(1.0 / strongest)
}

/// Silicon's mode I toughness for the brittle lever (Pa m^0.5): 0.8 MPa m^0.5, within the
/// 0.7-0.95 range of single-crystal silicon (Chen & Leipold 1980, Am. Ceram. Soc. Bull. 59, 469).
pub const SILICON_TOUGHNESS: f64 = 0.8e6;

#[allow(clippy::too_many_arguments)]
fn cand(
    id: &str,
    name: &str,
    parameter: &str,
    unit: &str,
    lever: Lever,
    step: f64,
    bounds: (f64, f64),
    sign: Option<&str>,
) -> Candidate {
    Candidate {
        id: id.into(),
        name: name.into(),
        parameter: parameter.into(),
        unit: unit.into(),
        lever,
        step,
        bounds,
        sign_reason: sign.map(str::to_string),
    }
}

/// The calibrated parameters a recalibration may move, by default: the flow law's yield
/// stress level (every force scales with it). `keys` names others (scenario keys, moved as
/// offsets from the scenario's value with a 10 % step).
pub fn calibrated(s: &Scenario, keys: &[String]) -> Result<Vec<Candidate>, String> {
    let m = &s.material;
    let mut out = Vec::new();
    if keys.is_empty() {
        let (key, base) = match m.law {
            Law::Bilinear | Law::CowperSymonds => (
                "material.bilinear.yield_stress",
                m.bilinear.as_ref().map_or(0.0, |b| b.yield_stress),
            ),
            Law::JohnsonCook => ("material.jc.a", m.jc.as_ref().map_or(0.0, |j| j.a)),
            Law::Elastic => return Ok(out),
        };
        out.push(cand(
            "yield-stress",
            "the flow law's yield stress level (recalibrated)",
            &format!("ln of {key} over its scenario value {base:e} Pa"),
            "-",
            Lever::LogScale {
                key: key.into(),
                base,
            },
            0.1,
            (-1.5, 1.5),
            None,
        ));
        return Ok(out);
    }
    let table = toml::Table::try_from(s).map_err(|e| e.to_string())?;
    for key in keys {
        let mut node = toml::Value::Table(table.clone());
        for part in key.split('.') {
            node = node
                .get(part)
                .cloned()
                .ok_or_else(|| format!("--calibrated {key}: the scenario has no such key"))?;
        }
        let base = node
            .as_float()
            .or_else(|| node.as_integer().map(|i| i as f64))
            .ok_or_else(|| format!("--calibrated {key}: not a number in the scenario"))?;
        let step = if base != 0.0 { 0.1 * base.abs() } else { 0.1 };
        out.push(cand(
            &key.replace('.', "-"),
            &format!("{key} (recalibrated)"),
            &format!("offset of {key} from {base:e}"),
            "as the key",
            Lever::Offset {
                key: key.clone(),
                base,
            },
            step,
            (f64::NEG_INFINITY, f64::INFINITY),
            None,
        ));
    }
    Ok(out)
}

/// The candidate mechanisms for a scenario, given the set's scales.
pub fn candidates(s: &Scenario, scales: &SetScales, chain: &MeasurementChain) -> Catalogue {
    let mut c = Vec::new();
    let mut na: Vec<(String, String)> = Vec::new();
    let m = &s.material;
    let dx = s.workpiece.spacing;
    // Friction, constant and speed-dependent.
    let mu = s.contact.friction;
    c.push(cand(
        "friction",
        "Coulomb friction coefficient different from the scenario's",
        &format!("offset of contact.friction from {mu}"),
        "-",
        Lever::Offset {
            key: "contact.friction".into(),
            base: mu,
        },
        0.1,
        (-mu, 1.0),
        None,
    ));
    if s.contact.friction_speed_drop == 0.0 {
        c.push(cand(
            "friction-speed",
            "speed-dependent friction μ(v) = μ + Δμ exp(−v / v_c)",
            &format!(
                "Δμ, contact.friction_speed_drop (v_c = {} m/s)",
                s.contact.friction_decay_speed
            ),
            "-",
            Lever::Value {
                key: "contact.friction_speed_drop".into(),
            },
            0.2,
            (0.0, 1.0),
            Some("extra friction at low sliding speed is not negative"),
        ));
    } else {
        na.push((
            "friction-speed".into(),
            "the scenario already has speed-dependent friction".into(),
        ));
    }
    // The tool's edge and its wear.
    let tool = s.tool.as_ref();
    match tool {
        Some(t) if matches!(t.kind, ToolKind::Wedge | ToolKind::Grain) => {
            let r0 = t.edge_radius;
            c.push(cand(
                "edge-radius",
                "cutting-edge radius different from the stated one (ploughing)",
                &format!("offset of tool.edge_radius from {r0:e} m"),
                "m",
                Lever::Offset {
                    key: "tool.edge_radius".into(),
                    base: r0,
                },
                0.5 * dx.max(r0),
                (-r0, 10.0 * dx.max(r0)),
                None,
            ));
            if t.kind == ToolKind::Wedge && scales.max_cut_length_before > 0.0 {
                // Half a spacing of radius over the longest cut before, up to five, within the
                // rate a scenario allows (a larger step beyond it was a batch of invalid runs).
                let hi = (5.0 * dx.max(r0) / scales.max_cut_length_before)
                    .min(crate::scenario::MAX_EDGE_RADIUS_WEAR);
                c.push(cand(
                    "tool-wear",
                    "tool wear: the edge radius growing with the cut length before each cut",
                    "tool.edge_radius_wear",
                    "m/m",
                    Lever::Value {
                        key: "tool.edge_radius_wear".into(),
                    },
                    (0.5 * dx.max(r0) / scales.max_cut_length_before).min(0.5 * hi),
                    (0.0, hi),
                    Some("an edge does not sharpen by cutting"),
                ));
            } else {
                na.push((
                    "tool-wear".into(),
                    if t.kind != ToolKind::Wedge {
                        "wear grows a wedge's edge radius; this tool is not a wedge".into()
                    } else {
                        "the set gives no cut length before its cuts (condition \
                         cut_length_before), so wear has no signature"
                            .into()
                    },
                ));
            }
        }
        _ => na.push((
            "edge-radius".into(),
            "the tool is a mesh: its edge comes from its file".into(),
        )),
    }
    // The material law: strain hardening, rate hardening.
    match m.law {
        Law::Bilinear | Law::CowperSymonds => {
            let b = m.bilinear.as_ref();
            let et = b.map_or(0.0, |b| b.tangent_modulus);
            let sy = b.map_or(0.0, |b| b.yield_stress);
            c.push(cand(
                "strain-hardening",
                "stronger or weaker strain hardening (bilinear tangent modulus)",
                &format!("offset of material.bilinear.tangent_modulus from {et:e} Pa"),
                "Pa",
                Lever::Offset {
                    key: "material.bilinear.tangent_modulus".into(),
                    base: et,
                },
                2.0 * sy.max(et),
                (-et, 0.5 * m.youngs_modulus - et),
                None,
            ));
            if let (Law::CowperSymonds, Some(cs)) = (m.law, m.cs.as_ref()) {
                c.push(cand(
                    "rate-hardening",
                    "stronger or weaker strain-rate hardening (Cowper-Symonds D)",
                    &format!(
                        "ln of material.cs.d over its value {} 1/s (negative: harder)",
                        cs.d
                    ),
                    "-",
                    Lever::LogScale {
                        key: "material.cs.d".into(),
                        base: cs.d,
                    },
                    -1.0,
                    (-5.0, 5.0),
                    None,
                ));
            } else {
                na.push((
                    "rate-hardening".into(),
                    "the law is rate independent (bilinear); use cowper-symonds".into(),
                ));
            }
        }
        Law::JohnsonCook => {
            if let Some(j) = m.jc.as_ref() {
                c.push(cand(
                    "strain-hardening",
                    "stronger or weaker strain hardening (Johnson-Cook B)",
                    &format!("offset of material.jc.b from {:e} Pa", j.b),
                    "Pa",
                    Lever::Offset {
                        key: "material.jc.b".into(),
                        base: j.b,
                    },
                    0.3 * j.b.max(0.1 * j.a),
                    (-j.b, 10.0 * j.a.max(j.b)),
                    None,
                ));
                c.push(cand(
                    "rate-hardening",
                    "stronger or weaker strain-rate hardening (Johnson-Cook C)",
                    &format!("offset of material.jc.c from {}", j.c),
                    "-",
                    Lever::Offset {
                        key: "material.jc.c".into(),
                        base: j.c,
                    },
                    0.02_f64.max(0.3 * j.c),
                    (-j.c, 1.0),
                    None,
                ));
            }
        }
        Law::Elastic => {}
    }
    // Damage and fracture.
    if m.damage == Damage::None {
        if m.law == Law::JohnsonCook && s.is_3d() || m.name.to_lowercase().contains("silicon") {
            let step = brittle_step(s);
            c.push(cand(
                "brittle-fracture",
                "brittle fracture (regularised crack band)",
                &format!(
                    "inverse tensile strength 1/σ_t (K_IC = {} MPa m^0.5)",
                    SILICON_TOUGHNESS / 1e6
                ),
                "1/Pa",
                Lever::BrittleStrength {
                    toughness: SILICON_TOUGHNESS,
                },
                step,
                (0.0, BRITTLE_WEAKEST.max(2.0 * step)),
                Some("fracture only weakens: 1/σ_t is not negative"),
            ));
        } else {
            c.push(cand(
                "ductile-damage",
                "ductile failure at a plastic strain (chip separation, failure strain)",
                "inverse failure strain 1/ε_f",
                "-",
                Lever::FailureStrain,
                0.5,
                (0.0, 20.0),
                Some("damage only weakens: 1/ε_f is not negative"),
            ));
        }
    } else {
        na.push((
            "damage".into(),
            "the scenario already has a damage model".into(),
        ));
    }
    // Compliance of the mount.
    if tool.is_some() && s.tool.as_ref().is_some_and(|t| t.compliance == 0.0) {
        match scales.base_normal_force.filter(|f| *f > 0.0) {
            Some(f) => {
                let step = 0.2 * scales.min_depth / f;
                c.push(cand(
                    "compliance",
                    "compliance of the tool mount: the real depth falls under the normal force",
                    "tool.compliance",
                    "m/N",
                    Lever::Value {
                        key: "tool.compliance".into(),
                    },
                    step,
                    (0.0, (10.0 * step).min(1.0)),
                    Some("a mount does not pull the tool into the cut: compliance ≥ 0"),
                ));
            }
            None => na.push((
                "compliance".into(),
                "the base runs give no normal force to size its step by".into(),
            )),
        }
    }
    // The sensor's bandwidth.
    let p0 = chain.dynamometer.map_or(0.0, |d| 1.0 / d.eigenfrequency);
    let step = scales
        .engagement_time
        .map_or(10.0 / chain.sampling_rate, |t| 0.2 * t);
    c.push(cand(
        "sensor-bandwidth",
        "a slower force sensor than the manifest states (lower eigenfrequency)",
        &format!("offset of the dynamometer's 1/f_n from {p0:e} s"),
        "s",
        Lever::SensorPeriod {
            base: p0,
            damping: 0.7,
        },
        step,
        (0.0, 20.0 * step),
        Some("the stated chain is the fastest it can be: a slower one only"),
    ));
    // Thermal softening.
    match (m.law, m.bilinear.as_ref()) {
        (Law::Bilinear | Law::CowperSymonds, Some(b)) if b.thermal_softening == 0.0 => {
            // The temperature rise of unit plastic strain at the static yield stress, all of
            // the work turned to heat at the Taylor-Quinney fraction, without conduction: the
            // scale the step is sized by (the step softens the yield stress 5 % at that rise).
            let cp =
                crate::material::Props::eval(&m.specific_heat, s.workpiece.initial_temperature);
            let rise = s.thermal.taylor_quinney.max(0.1) * b.yield_stress / (m.density * cp);
            let step = 0.05 / rise;
            c.push(cand(
                "thermal-softening",
                "thermal softening of the yield stress (Johnson-Cook's temperature term, m = 1)",
                &format!(
                    "material.bilinear.thermal_softening β (1/K) above {} K{}",
                    b.softening_reference_temperature,
                    if s.thermal.enabled {
                        ""
                    } else {
                        "; the temperature switched on"
                    }
                ),
                "1/K",
                Lever::ThermalSoftening {
                    enable_thermal: !s.thermal.enabled,
                },
                step,
                (0.0, (1.0 / rise).min(0.1)),
                Some("heat does not harden: the softening slope is not negative"),
            ));
        }
        (Law::JohnsonCook, _) => na.push((
            "thermal-softening".into(),
            "the Johnson-Cook law already has its temperature term (m)".into(),
        )),
        (Law::Elastic, _) => na.push((
            "thermal-softening".into(),
            "the law is elastic: no yield stress to soften".into(),
        )),
        _ => na.push((
            "thermal-softening".into(),
            "the scenario already has thermal softening".into(),
        )),
    }
    Catalogue {
        calibrated: Vec::new(),
        candidates: c,
        not_applicable: na,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sensor lever on a chain that states no dynamometer: a period whose eigenfrequency
    /// would reach a quarter of the sampling rate or more (θ near 0, as a fit may try) is the
    /// stated chain, and it goes through the chain without an error; a longer one adds the
    /// dynamometer at 1/θ.
    /// A chain with no dynamometer or amplifier: 250 kHz, the steady mean after 0.1 ms.
    fn bare_chain() -> MeasurementChain {
        MeasurementChain {
            dynamometer: None,
            amplifier: None,
            sampling_rate: 250e3,
            reduction: crate::recording::chain::Reduction::SteadyMean { after: 1e-4 },
        }
    }

    #[test]
    fn the_sensor_lever_near_zero_is_the_stated_chain() {
        let base = bare_chain();
        let lever = cand(
            "sensor-bandwidth",
            "",
            "",
            "s",
            Lever::SensorPeriod {
                base: 0.0,
                damping: 0.7,
            },
            4e-5,
            (0.0, 8e-4),
            None,
        );
        for theta in [0.0, 5.04e-7, 1.5e-5] {
            let c = lever.chain(&base, theta);
            assert!(
                c.dynamometer.is_none(),
                "θ = {theta} s: {:?}",
                c.dynamometer
            );
        }
        let t: Vec<f64> = (0..400).map(|k| k as f64 * 1e-5).collect();
        let f = vec![1.0; t.len()];
        let c = lever.chain(&base, 5.04e-7);
        c.record(&t, &f).expect("the stated chain records");
        let slow = lever.chain(&base, 4e-5);
        let d = slow.dynamometer.expect("a dynamometer at 1/θ");
        assert!(
            (d.eigenfrequency - 25e3).abs() < 1e-6,
            "{}",
            d.eigenfrequency
        );
        slow.record(&t, &f)
            .expect("a 25 kHz sensor records at 250 kHz");
    }

    /// The brittle lever's step is one the scenario check admits at every spacing: 2 GPa
    /// where the band allows it, a weaker strength where the spacing is coarse.
    #[test]
    fn the_brittle_step_is_a_strength_the_spacing_can_represent() {
        for (spacing, default_step) in [(0.1e-6, true), (0.3333e-6, false), (1e-6, false)] {
            let set = [format!("workpiece.spacing={spacing:?}")];
            let s = crate::scenario::load("silicon-scratch", &set)
                .unwrap()
                .scenario;
            let step = brittle_step(&s);
            assert_eq!(step == BRITTLE_STEP, default_step, "{spacing} m: {step}");
            assert!((BRITTLE_STEP..BRITTLE_WEAKEST).contains(&step), "{step}");
            let lever = cand(
                "b",
                "",
                "",
                "1/Pa",
                Lever::BrittleStrength {
                    toughness: SILICON_TOUGHNESS,
                },
                step,
                (0.0, 1.0),
                None,
            );
            let mut on = set.to_vec();
            on.extend(lever.overrides(step));
            crate::scenario::load("silicon-scratch", &on)
                .unwrap_or_else(|e| panic!("{spacing} m, 1/σ_t = {step:e}: {e}"));
            // Just past the default step, the band check refuses it where the step moved.
            if !default_step {
                let mut too_strong = set.to_vec();
                too_strong.extend(lever.overrides(0.9 * BRITTLE_STEP));
                assert!(crate::scenario::load("silicon-scratch", &too_strong).is_err());
            }
        }
    }

    /// The wear lever's whole range, its larger steps included, is a rate a scenario accepts:
    /// with 2 mm cut before the longest cut, five spacings of radius over it were 2e-3 m/m,
    /// and the benchmark's tripled step (1.2e-3) a batch of invalid runs.
    #[test]
    fn the_wear_levers_range_is_what_a_scenario_allows() {
        let s = crate::scenario::load("silk-orthogonal", &["workpiece.spacing=0.8e-6".into()])
            .unwrap()
            .scenario;
        for length in [2e-3, 0.1] {
            let scales = SetScales {
                max_cut_length_before: length,
                min_depth: 2e-6,
                base_normal_force: None,
                engagement_time: None,
            };
            let chain = bare_chain();
            let cat = candidates(&s, &scales, &chain);
            let wear = cat
                .candidates
                .iter()
                .find(|c| c.id == "tool-wear")
                .expect("a wear lever with cut lengths before");
            assert!(
                wear.bounds.1 <= crate::scenario::MAX_EDGE_RADIUS_WEAR,
                "{wear:?}"
            );
            assert!(wear.step > 0.0 && wear.step < wear.bounds.1, "{wear:?}");
            for theta in [wear.step, wear.bounds.1] {
                let mut on = vec!["workpiece.spacing=0.8e-6".to_string()];
                on.extend(wear.overrides(theta));
                crate::scenario::load("silk-orthogonal", &on)
                    .unwrap_or_else(|e| panic!("{length} m before, rate {theta:e}: {e}"));
            }
        }
    }
}
