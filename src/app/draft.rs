//! The panel's draft of the scenario: what the user edits before applying, with per-field text,
//! parse errors and the range check of `scenario::validate`, so invalid input is refused at
//! the field that holds it.

use crate::scenario::{
    validate, Bilinear, CowperSymonds, Damage, JohnsonCook, Law, Scenario, ScenarioError,
};
use bevy::prelude::Resource;
use std::collections::HashMap;

/// One editable number: its scenario field, label, display unit and SI factor.
pub struct NumberSpec {
    pub key: &'static str,
    pub label: &'static str,
    pub unit: &'static str,
    /// SI value = display value x factor.
    pub factor: f64,
    pub get: fn(&Scenario) -> f64,
    pub set: fn(&mut Scenario, f64),
}

#[derive(Resource)]
pub struct Draft {
    pub scenario: Scenario,
    /// The text in each field as typed.
    pub texts: HashMap<&'static str, String>,
    /// Fields whose text is not a number.
    pub parse_errors: HashMap<&'static str, String>,
    /// The first range-check failure of the draft: (field, message).
    pub invalid: Option<(String, String)>,
    /// The draft differs from the running scenario.
    pub dirty: bool,
    /// The running scenario, to mark the fields edited since.
    running: Scenario,
}

impl Draft {
    pub fn new(scenario: Scenario) -> Self {
        let mut d = Draft {
            running: scenario.clone(),
            scenario,
            texts: HashMap::new(),
            parse_errors: HashMap::new(),
            invalid: None,
            dirty: false,
        };
        d.revalidate();
        d
    }

    pub fn revalidate(&mut self) {
        self.invalid = match validate(&self.scenario, "panel") {
            Ok(()) => None,
            Err(ScenarioError::Invalid {
                field,
                value,
                allowed,
                ..
            }) => Some((field.clone(), for_person(&field, &value, &allowed))),
            Err(e) => Some((String::new(), e.to_string())),
        };
    }

    /// The draft can be applied: every field parses and the scenario passes its range checks.
    pub fn valid(&self) -> bool {
        self.parse_errors.is_empty() && self.invalid.is_none()
    }

    /// The message to show under field `key`, if any.
    pub fn error_for(&self, key: &str) -> Option<&str> {
        if let Some(e) = self.parse_errors.get(key) {
            return Some(e);
        }
        match &self.invalid {
            Some((f, m)) if f == key => Some(m),
            _ => None,
        }
    }

    /// Take typed text for a field: a number updates the draft, anything else is refused.
    pub fn enter(&mut self, spec: &NumberSpec, text: &str) {
        self.texts.insert(spec.key, text.to_string());
        match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => {
                self.parse_errors.remove(spec.key);
                (spec.set)(&mut self.scenario, v * spec.factor);
                self.dirty = true;
            }
            _ => {
                self.parse_errors.insert(
                    spec.key,
                    format!("`{}` is not a number (unit: {})", text.trim(), spec.unit),
                );
            }
        }
        self.revalidate();
    }

    /// The text shown in a field: as typed, or the draft's value in display units.
    pub fn text(&self, spec: &NumberSpec) -> String {
        if let Some(t) = self.texts.get(spec.key) {
            return t.clone();
        }
        let v = (spec.get)(&self.scenario) / spec.factor;
        if v.is_finite() {
            format!("{}", (v * 1e9).round() / 1e9)
        } else {
            String::new()
        }
    }

    /// The field's value differs from the running cut's (or its text does not parse).
    pub fn edited(&self, spec: &NumberSpec) -> bool {
        let (a, b) = ((spec.get)(&self.scenario), (spec.get)(&self.running));
        self.parse_errors.contains_key(spec.key) || !(a == b || (a.is_nan() && b.is_nan()))
    }

    /// Switch the thermal model (temperatures, friction and plastic heat).
    pub fn set_thermal(&mut self, on: bool) {
        self.scenario.thermal.enabled = on;
        self.dirty = true;
        self.revalidate();
    }

    pub fn set_law(&mut self, law: Law) {
        let m = &mut self.scenario.material;
        m.law = law;
        let e = m.youngs_modulus;
        if matches!(law, Law::Bilinear | Law::CowperSymonds) && m.bilinear.is_none() {
            m.bilinear = Some(Bilinear::new(e / 500.0, e / 50.0, 0.0));
        }
        if law == Law::CowperSymonds && m.cs.is_none() {
            m.cs = Some(DEFAULT_CS);
        }
        if law == Law::JohnsonCook && m.jc.is_none() {
            let a = m.bilinear.as_ref().map_or(e / 500.0, |b| b.yield_stress);
            m.jc = Some(default_jc(a));
        }
        self.dirty = true;
        self.revalidate();
    }

    pub fn set_damage(&mut self, kind: usize) {
        self.scenario.material.damage = match kind {
            1 => Damage::FailureStrain {
                failure_strain: 1.0,
            },
            2 => Damage::JohnsonCook {
                d1: 0.05,
                d2: 3.44,
                d3: -2.12,
                d4: 0.002,
                d5: 0.61,
            },
            3 => Damage::Tensile {
                tensile_strength: self.scenario.material.youngs_modulus / 1000.0,
            },
            // Silicon's toughness (0.7-0.9 MPa m^0.5) and a strength of E / 65.
            4 => Damage::Brittle {
                tensile_strength: self.scenario.material.youngs_modulus / 65.0,
                fracture_toughness: 0.8e6,
                residual_friction: 0.5,
                band_width: None,
            },
            _ => Damage::None,
        };
        for k in DAMAGE_KEYS {
            self.texts.remove(k);
            self.parse_errors.remove(k);
        }
        self.dirty = true;
        self.revalidate();
    }
}

pub fn damage_kind(d: &Damage) -> usize {
    match d {
        Damage::None => 0,
        Damage::FailureStrain { .. } => 1,
        Damage::JohnsonCook { .. } => 2,
        Damage::Tensile { .. } => 3,
        Damage::Brittle { .. } => 4,
    }
}

pub const DAMAGE_NAMES: [&str; 5] = [
    "none",
    "failure strain",
    "Johnson-Cook",
    "tensile (instant)",
    "brittle fracture (K_IC)",
];

const DAMAGE_KEYS: [&str; 9] = [
    "material.damage.failure_strain",
    "material.damage.d1",
    "material.damage.d2",
    "material.damage.d3",
    "material.damage.d4",
    "material.damage.d5",
    "material.damage.tensile_strength",
    "material.damage.fracture_toughness",
    "material.damage.residual_friction",
];

macro_rules! spec {
    ($key:literal, $label:literal, $unit:literal, $factor:expr, |$s:ident| $get:expr, |$t:ident, $v:ident| $set:expr) => {
        NumberSpec {
            key: $key,
            label: $label,
            unit: $unit,
            factor: $factor,
            get: |$s: &Scenario| $get,
            set: |$t: &mut Scenario, $v: f64| $set,
        }
    };
}

fn bil(s: &mut Scenario) -> &mut Bilinear {
    s.material
        .bilinear
        .get_or_insert(Bilinear::new(100e6, 0.0, 0.0))
}
/// Cowper-Symonds constants a new rate law starts from.
const DEFAULT_CS: CowperSymonds = CowperSymonds { p: 5.0, d: 40.0 };

/// Johnson-Cook constants a new law starts from, with initial yield stress `a` (Pa).
fn default_jc(a: f64) -> JohnsonCook {
    JohnsonCook {
        a,
        b: 2.0 * a,
        n: 0.3,
        c: 0.01,
        m: 1.0,
        reference_strain_rate: 1.0,
        reference_temperature: 293.15,
        melting_temperature: 1700.0,
    }
}

fn cs(s: &mut Scenario) -> &mut CowperSymonds {
    s.material.cs.get_or_insert(DEFAULT_CS)
}
fn jc(s: &mut Scenario) -> &mut JohnsonCook {
    s.material.jc.get_or_insert_with(|| default_jc(100e6))
}
const NAN: f64 = f64::NAN;

pub const ELASTIC: &[NumberSpec] = &[
    spec!(
        "material.density",
        "density",
        "kg/m^3",
        1.0,
        |s| s.material.density,
        |s, v| s.material.density = v
    ),
    spec!(
        "material.youngs_modulus",
        "Young's modulus",
        "GPa",
        1e9,
        |s| s.material.youngs_modulus,
        |s, v| s.material.youngs_modulus = v
    ),
    spec!(
        "material.poisson_ratio",
        "Poisson ratio",
        "-",
        1.0,
        |s| s.material.poisson_ratio,
        |s, v| s.material.poisson_ratio = v
    ),
];

pub const BILINEAR: &[NumberSpec] = &[
    spec!(
        "material.bilinear.yield_stress",
        "yield stress",
        "MPa",
        1e6,
        |s| s.material.bilinear.as_ref().map_or(NAN, |b| b.yield_stress),
        |s, v| bil(s).yield_stress = v
    ),
    spec!(
        "material.bilinear.tangent_modulus",
        "tangent modulus",
        "MPa",
        1e6,
        |s| s
            .material
            .bilinear
            .as_ref()
            .map_or(NAN, |b| b.tangent_modulus),
        |s, v| bil(s).tangent_modulus = v
    ),
    spec!(
        "material.bilinear.beta",
        "hardening beta (0 kin., 1 iso.)",
        "-",
        1.0,
        |s| s.material.bilinear.as_ref().map_or(NAN, |b| b.beta),
        |s, v| bil(s).beta = v
    ),
];

pub const COWPER_SYMONDS: &[NumberSpec] = &[
    spec!(
        "material.cs.p",
        "Cowper-Symonds p",
        "-",
        1.0,
        |s| s.material.cs.as_ref().map_or(NAN, |c| c.p),
        |s, v| cs(s).p = v
    ),
    spec!(
        "material.cs.d",
        "Cowper-Symonds D",
        "1/s",
        1.0,
        |s| s.material.cs.as_ref().map_or(NAN, |c| c.d),
        |s, v| cs(s).d = v
    ),
];

pub const JOHNSON_COOK: &[NumberSpec] = &[
    spec!(
        "material.jc.a",
        "A",
        "MPa",
        1e6,
        |s| s.material.jc.as_ref().map_or(NAN, |j| j.a),
        |s, v| jc(s).a = v
    ),
    spec!(
        "material.jc.b",
        "B",
        "MPa",
        1e6,
        |s| s.material.jc.as_ref().map_or(NAN, |j| j.b),
        |s, v| jc(s).b = v
    ),
    spec!(
        "material.jc.n",
        "n",
        "-",
        1.0,
        |s| s.material.jc.as_ref().map_or(NAN, |j| j.n),
        |s, v| jc(s).n = v
    ),
    spec!(
        "material.jc.c",
        "C",
        "-",
        1.0,
        |s| s.material.jc.as_ref().map_or(NAN, |j| j.c),
        |s, v| jc(s).c = v
    ),
    spec!(
        "material.jc.m",
        "m",
        "-",
        1.0,
        |s| s.material.jc.as_ref().map_or(NAN, |j| j.m),
        |s, v| jc(s).m = v
    ),
    spec!(
        "material.jc.reference_strain_rate",
        "reference strain rate",
        "1/s",
        1.0,
        |s| s
            .material
            .jc
            .as_ref()
            .map_or(NAN, |j| j.reference_strain_rate),
        |s, v| jc(s).reference_strain_rate = v
    ),
    spec!(
        "material.jc.reference_temperature",
        "reference temperature",
        "K",
        1.0,
        |s| s
            .material
            .jc
            .as_ref()
            .map_or(NAN, |j| j.reference_temperature),
        |s, v| jc(s).reference_temperature = v
    ),
    spec!(
        "material.jc.melting_temperature",
        "melting temperature",
        "K",
        1.0,
        |s| s
            .material
            .jc
            .as_ref()
            .map_or(NAN, |j| j.melting_temperature),
        |s, v| jc(s).melting_temperature = v
    ),
];

fn damage_get(s: &Scenario, k: usize) -> f64 {
    match (&s.material.damage, k) {
        (Damage::FailureStrain { failure_strain }, 0) => *failure_strain,
        (Damage::JohnsonCook { d1, .. }, 1) => *d1,
        (Damage::JohnsonCook { d2, .. }, 2) => *d2,
        (Damage::JohnsonCook { d3, .. }, 3) => *d3,
        (Damage::JohnsonCook { d4, .. }, 4) => *d4,
        (Damage::JohnsonCook { d5, .. }, 5) => *d5,
        (Damage::Tensile { tensile_strength }, 6) => *tensile_strength,
        (
            Damage::Brittle {
                tensile_strength, ..
            },
            6,
        ) => *tensile_strength,
        (
            Damage::Brittle {
                fracture_toughness, ..
            },
            7,
        ) => *fracture_toughness,
        (
            Damage::Brittle {
                residual_friction, ..
            },
            8,
        ) => *residual_friction,
        _ => NAN,
    }
}
fn damage_set(s: &mut Scenario, k: usize, v: f64) {
    match (&mut s.material.damage, k) {
        (Damage::FailureStrain { failure_strain }, 0) => *failure_strain = v,
        (Damage::JohnsonCook { d1, .. }, 1) => *d1 = v,
        (Damage::JohnsonCook { d2, .. }, 2) => *d2 = v,
        (Damage::JohnsonCook { d3, .. }, 3) => *d3 = v,
        (Damage::JohnsonCook { d4, .. }, 4) => *d4 = v,
        (Damage::JohnsonCook { d5, .. }, 5) => *d5 = v,
        (Damage::Tensile { tensile_strength }, 6) => *tensile_strength = v,
        (
            Damage::Brittle {
                tensile_strength, ..
            },
            6,
        ) => *tensile_strength = v,
        (
            Damage::Brittle {
                fracture_toughness, ..
            },
            7,
        ) => *fracture_toughness = v,
        (
            Damage::Brittle {
                residual_friction, ..
            },
            8,
        ) => *residual_friction = v,
        _ => {}
    }
}

pub const DAMAGE: &[NumberSpec] = &[
    spec!(
        "material.damage.failure_strain",
        "failure strain",
        "-",
        1.0,
        |s| damage_get(s, 0),
        |s, v| damage_set(s, 0, v)
    ),
    spec!(
        "material.damage.d1",
        "d1",
        "-",
        1.0,
        |s| damage_get(s, 1),
        |s, v| damage_set(s, 1, v)
    ),
    spec!(
        "material.damage.d2",
        "d2",
        "-",
        1.0,
        |s| damage_get(s, 2),
        |s, v| damage_set(s, 2, v)
    ),
    spec!(
        "material.damage.d3",
        "d3",
        "-",
        1.0,
        |s| damage_get(s, 3),
        |s, v| damage_set(s, 3, v)
    ),
    spec!(
        "material.damage.d4",
        "d4",
        "-",
        1.0,
        |s| damage_get(s, 4),
        |s, v| damage_set(s, 4, v)
    ),
    spec!(
        "material.damage.d5",
        "d5",
        "-",
        1.0,
        |s| damage_get(s, 5),
        |s, v| damage_set(s, 5, v)
    ),
    spec!(
        "material.damage.tensile_strength",
        "tensile strength",
        "MPa",
        1e6,
        |s| damage_get(s, 6),
        |s, v| damage_set(s, 6, v)
    ),
    spec!(
        "material.damage.fracture_toughness",
        "fracture toughness K_IC",
        "MPa m^0.5",
        1e6,
        |s| damage_get(s, 7),
        |s, v| damage_set(s, 7, v)
    ),
    spec!(
        "material.damage.residual_friction",
        "friction of cracked material",
        "-",
        1.0,
        |s| damage_get(s, 8),
        |s, v| damage_set(s, 8, v)
    ),
];

pub const CUT: &[NumberSpec] = &[
    spec!(
        "kinematics.depth_of_cut",
        "depth of cut",
        "um",
        1e-6,
        |s| s.kinematics.depth_of_cut,
        |s, v| s.kinematics.depth_of_cut = v
    ),
    spec!(
        "kinematics.cutting_speed",
        "cutting speed",
        "m/s",
        1.0,
        |s| s.kinematics.cutting_speed,
        |s, v| s.kinematics.cutting_speed = v
    ),
    spec!(
        "kinematics.travel",
        "tool travel",
        "um",
        1e-6,
        |s| s.kinematics.travel.unwrap_or(NAN),
        |s, v| s.kinematics.travel = Some(v)
    ),
    spec!(
        "contact.friction",
        "friction coefficient",
        "-",
        1.0,
        |s| s.contact.friction,
        |s, v| s.contact.friction = v
    ),
    spec!(
        "tool.rake_angle_deg",
        "rake angle",
        "deg",
        1.0,
        |s| s.tool.as_ref().map_or(NAN, |t| t.rake_angle_deg),
        |s, v| if let Some(t) = s.tool.as_mut() {
            t.rake_angle_deg = v
        }
    ),
    spec!(
        "tool.clearance_angle_deg",
        "clearance angle",
        "deg",
        1.0,
        |s| s.tool.as_ref().map_or(NAN, |t| t.clearance_angle_deg),
        |s, v| if let Some(t) = s.tool.as_mut() {
            t.clearance_angle_deg = v
        }
    ),
    spec!(
        "tool.edge_radius",
        "edge radius",
        "nm",
        1e-9,
        |s| s.tool.as_ref().map_or(NAN, |t| t.edge_radius),
        |s, v| if let Some(t) = s.tool.as_mut() {
            t.edge_radius = v
        }
    ),
    spec!(
        "workpiece.spacing",
        "particle spacing",
        "um",
        1e-6,
        |s| s.workpiece.spacing,
        |s, v| s.workpiece.spacing = v
    ),
];

/// The damage fields that apply to a damage kind.
pub fn damage_specs(kind: usize) -> &'static [NumberSpec] {
    match kind {
        1 => &DAMAGE[0..1],
        2 => &DAMAGE[1..6],
        3 => &DAMAGE[6..7],
        _ => &[],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn silk() -> Scenario {
        crate::scenario::load("silk-orthogonal", &[])
            .unwrap()
            .scenario
    }

    #[test]
    fn a_number_updates_the_draft_in_si_units() {
        let mut d = Draft::new(silk());
        d.enter(&CUT[0], "1.5");
        assert!((d.scenario.kinematics.depth_of_cut - 1.5e-6).abs() < 1e-15);
        assert!(d.valid() && d.dirty);
        assert_eq!(d.text(&CUT[0]), "1.5");
        // The edited field is marked, the others not.
        assert!(d.edited(&CUT[0]));
        assert!(!d.edited(&CUT[1]));
        // The thermal switch reaches the draft.
        let on = d.scenario.thermal.enabled;
        d.set_thermal(!on);
        assert_eq!(d.scenario.thermal.enabled, !on);
    }

    #[test]
    fn text_and_out_of_range_values_are_refused_at_their_field() {
        let mut d = Draft::new(silk());
        let before = d.scenario.kinematics.cutting_speed;
        d.enter(&CUT[1], "fast");
        assert_eq!(
            d.scenario.kinematics.cutting_speed, before,
            "text leaves the value"
        );
        assert!(d
            .error_for("kinematics.cutting_speed")
            .unwrap()
            .contains("not a number"));
        assert!(!d.valid());
        d.enter(&CUT[1], "-3");
        let msg = d
            .error_for("kinematics.cutting_speed")
            .expect("a range message");
        assert!(msg.contains("allowed"), "{msg}");
        assert!(!d.valid());
        d.enter(&CUT[1], "10");
        assert!(d.valid(), "{:?}", d.invalid);
        d.enter(&ELASTIC[2], "0.7");
        assert!(d.error_for("material.poisson_ratio").is_some());
    }

    #[test]
    fn switching_laws_fills_their_parameters() {
        let mut d = Draft::new(silk());
        d.set_law(Law::JohnsonCook);
        assert!(
            d.scenario.material.jc.is_some() && d.valid(),
            "{:?}",
            d.invalid
        );
        d.set_damage(2);
        assert_eq!(damage_kind(&d.scenario.material.damage), 2);
        assert!(d.valid(), "{:?}", d.invalid);
        d.enter(&DAMAGE[1], "0.1");
        assert_eq!(damage_get(&d.scenario, 1), 0.1);
    }
}

/// A range message of the scenario checker as the panel shows it: the field's own label and unit
/// for the value, labels for the keys the message names, and lengths in nm / µm / mm without
/// float noise ("depth of cut 20.0 µm: must be less than the workpiece height (9.60 µm)").
pub fn for_person(field: &str, value: &str, allowed: &str) -> String {
    let specs = || {
        [ELASTIC, BILINEAR, COWPER_SYMONDS, JOHNSON_COOK, DAMAGE, CUT]
            .into_iter()
            .flatten()
    };
    let spec = specs().find(|s| s.key == field);
    let shown_value = match (
        spec,
        value.strip_suffix(" m").unwrap_or(value).parse::<f64>(),
    ) {
        (Some(s), Ok(v)) => {
            let v = crate::units::sig3(v / s.factor);
            format!("{} {v} {}", s.label, s.unit)
        }
        (Some(s), Err(_)) => format!("{} {value}", s.label),
        (None, _) => format!("{field} = {value}"),
    };
    // Keys the message names, by their labels (longest first, so that a key that is a prefix
    // of another is not replaced inside it).
    let mut allowed = allowed.to_string();
    let mut named: Vec<_> = specs().collect();
    named.sort_by_key(|s| std::cmp::Reverse(s.key.len()));
    for s in named {
        allowed = allowed.replace(s.key, s.label);
    }
    for (key, label) in [
        ("workpiece.size[1]", ""),
        ("workpiece.size[0]", ""),
        ("workpiece.spacing", "the particle spacing"),
    ] {
        allowed = allowed.replace(&format!(" {key}"), format!(" {label}").trim_end());
        allowed = allowed.replace(key, label);
    }
    format!(
        "{shown_value}: {}",
        crate::units::lengths_for_person(&allowed).replace("  ", " ")
    )
}

#[cfg(test)]
mod message_tests {
    use super::*;

    #[test]
    fn range_messages_speak_labels_and_lengths() {
        let m = for_person(
            "kinematics.depth_of_cut",
            "0.000019999999999999998 m",
            "must be less than the workpiece height workpiece.size[1] (0.0000096 m)",
        );
        assert_eq!(
            m,
            "depth of cut 20.0 um: must be less than the workpiece height (9.60 µm)"
        );
        let m = for_person(
            "workpiece.spacing",
            "1e-6 m",
            "too coarse for the depth of cut 1.5e-6 m: spacing must be <= 7.5e-7 m (2 spacings across the uncut chip)",
        );
        assert!(m.contains("1.50 µm") && m.contains("750 nm"), "{m}");
        assert!(!m.contains("e-"), "{m}");
    }
}
