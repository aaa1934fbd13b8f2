//! Physical and numerical range checks on a parsed scenario.

use super::schema::*;
use super::ScenarioError;
use glam::DVec3;

struct Checker<'a> {
    file: &'a str,
}

/// A length (m) as a message shows it: to twelve significant digits, so that a value made by
/// a unit's factor reads as it was typed (200 µm as `0.0002 m`, not `0.00019999999999999998 m`).
fn metres(v: f64) -> String {
    format!("{} m", crate::units::as_typed(v))
}

impl Checker<'_> {
    fn fail(&self, field: &str, value: impl std::fmt::Display, allowed: &str) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_string(),
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    /// `lo < v < hi` (open) or with inclusive ends where `incl` says so.
    fn range(
        &self,
        field: &str,
        v: f64,
        lo: f64,
        hi: f64,
        unit: &str,
        incl: (bool, bool),
    ) -> Result<(), ScenarioError> {
        let ok_lo = if incl.0 { v >= lo } else { v > lo };
        let ok_hi = if incl.1 { v <= hi } else { v < hi };
        if v.is_finite() && ok_lo && ok_hi {
            return Ok(());
        }
        let lo_s = if incl.0 { "[" } else { "(" };
        let hi_s = if incl.1 { "]" } else { ")" };
        let hi_v = if hi.is_infinite() {
            "inf".to_string()
        } else {
            format!("{hi}")
        };
        Err(self.fail(
            field,
            format!("{v} {unit}").trim_end(),
            &format!("allowed range is {lo_s}{lo}, {hi_v}{hi_s} {unit}"),
        ))
    }

    fn positive(&self, field: &str, v: f64, unit: &str) -> Result<(), ScenarioError> {
        self.range(field, v, 0.0, f64::INFINITY, unit, (false, false))
    }

    fn non_negative(&self, field: &str, v: f64, unit: &str) -> Result<(), ScenarioError> {
        self.range(field, v, 0.0, f64::INFINITY, unit, (true, false))
    }
}

/// The first non-finite number anywhere in a scenario, by its dotted field path.
fn first_non_finite(v: &toml::Value, path: &str) -> Option<(String, f64)> {
    match v {
        toml::Value::Float(f) if !f.is_finite() => Some((path.to_string(), *f)),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| {
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            first_non_finite(v, &p)
        }),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, v)| first_non_finite(v, &format!("{path}[{i}]"))),
        _ => None,
    }
}

/// Largest distance of a body's origin from the coordinate origin (m): swarf's workpieces are
/// micrometres to millimetres; a metre is far beyond any of them.
pub const MAX_ORIGIN: f64 = 1.0;
/// Largest body speed (m/s): beyond any cutting or impact test.
pub const MAX_BODY_SPEED: f64 = 1.0e4;
/// Temperatures (K) at which a temperature-dependent property is checked: the range a run can
/// see (the properties are clamped to [1, 1700] K).
const PROPERTY_CHECK_TEMPERATURES: [f64; 5] = [200.0, 300.0, 600.0, 1000.0, 1700.0];
/// Most worker threads a run may ask for.
pub const MAX_THREADS: usize = 256;
/// Most field snapshots over a run.
pub const MAX_SNAPSHOTS: u64 = 10_000;
/// Largest wear rate of a wedge's edge radius (m of radius per m of cut): a millimetre of
/// radius per metre of cut, far beyond a diamond's wear (nanometres per kilometre).
pub const MAX_EDGE_RADIUS_WEAR: f64 = 1e-3;
/// Most smoothing passes over a grain's height map.
pub const MAX_SMOOTH_PASSES: usize = 100;

/// Check every field that has a physical or numerical range.
pub fn validate(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let c = Checker { file };
    if let Ok(value) = toml::Value::try_from(s) {
        if let Some((field, v)) = first_non_finite(&value, "") {
            return Err(c.fail(&field, v, "must be a finite number"));
        }
    }
    let w = &s.workpiece;
    let three_d = w.dimension == Dimension::ThreeD;
    c.positive("workpiece.spacing", w.spacing, "m")?;
    check_body(&c, "workpiece", &w.body(), three_d, w.spacing)?;
    for (i, b) in s.extra_bodies.iter().enumerate() {
        check_body(&c, &format!("extra_bodies[{i}]"), b, three_d, w.spacing)?;
    }
    if let Some(width) = w.width {
        c.positive("workpiece.width", width, "m")?;
    }
    c.positive("workpiece.initial_temperature", w.initial_temperature, "K")?;

    let m = &s.material;
    c.positive("material.density", m.density, "kg/m^3")?;
    c.positive("material.youngs_modulus", m.youngs_modulus, "Pa")?;
    c.range(
        "material.poisson_ratio",
        m.poisson_ratio,
        -1.0,
        0.5,
        "",
        (false, false),
    )?;
    match m.law {
        Law::Elastic => {}
        Law::Bilinear | Law::CowperSymonds => {
            let b = m.bilinear.as_ref().ok_or_else(|| {
                c.fail(
                    "material.bilinear",
                    "missing",
                    "a [material.bilinear] table with yield_stress is required for this law",
                )
            })?;
            c.positive("material.bilinear.yield_stress", b.yield_stress, "Pa")?;
            c.range(
                "material.bilinear.tangent_modulus",
                b.tangent_modulus,
                0.0,
                m.youngs_modulus,
                "Pa",
                (true, false),
            )?;
            c.range("material.bilinear.beta", b.beta, 0.0, 1.0, "", (true, true))?;
            // At the bound the yield stress is gone 10 K above the reference temperature.
            c.range(
                "material.bilinear.thermal_softening",
                b.thermal_softening,
                0.0,
                0.1,
                "1/K",
                (true, true),
            )?;
            c.range(
                "material.bilinear.softening_exponent",
                b.softening_exponent,
                0.0,
                10.0,
                "",
                (false, true),
            )?;
            c.range(
                "material.bilinear.softening_reference_temperature",
                b.softening_reference_temperature,
                0.0,
                1e4,
                "K",
                (false, true),
            )?;
            if m.law == Law::CowperSymonds {
                let cs = m.cs.as_ref().ok_or_else(|| {
                    c.fail(
                        "material.cs",
                        "missing",
                        "a [material.cs] table with p and d is required for law = \"cowper-symonds\"",
                    )
                })?;
                c.positive("material.cs.p", cs.p, "")?;
                c.positive("material.cs.d", cs.d, "1/s")?;
            }
        }
        Law::JohnsonCook => {
            let jc = m.jc.as_ref().ok_or_else(|| {
                c.fail(
                    "material.jc",
                    "missing",
                    "a [material.jc] table is required for law = \"johnson-cook\"",
                )
            })?;
            c.positive("material.jc.a", jc.a, "Pa")?;
            c.non_negative("material.jc.b", jc.b, "Pa")?;
            c.range("material.jc.n", jc.n, 0.0, 1.0, "", (false, true))?;
            c.non_negative("material.jc.c", jc.c, "")?;
            c.positive("material.jc.m", jc.m, "")?;
            c.positive(
                "material.jc.reference_strain_rate",
                jc.reference_strain_rate,
                "1/s",
            )?;
            c.positive(
                "material.jc.reference_temperature",
                jc.reference_temperature,
                "K",
            )?;
            c.range(
                "material.jc.melting_temperature",
                jc.melting_temperature,
                jc.reference_temperature,
                f64::INFINITY,
                "K",
                (false, false),
            )?;
        }
    }
    if let Eos::MieGruneisen {
        c0,
        s: slope,
        gamma0,
    } = m.eos
    {
        c.positive("material.eos.c0", c0, "m/s")?;
        c.range("material.eos.s", slope, 0.0, 10.0, "", (true, false))?;
        c.range("material.eos.gamma0", gamma0, 0.0, 10.0, "", (true, false))?;
    }
    match &m.damage {
        Damage::None => {}
        Damage::FailureStrain { failure_strain } => {
            c.positive("material.damage.failure_strain", *failure_strain, "")?
        }
        Damage::JohnsonCook { d1, d2, .. } => {
            if d1 + d2 <= 0.0 {
                return Err(c.fail(
                    "material.damage.d1",
                    d1,
                    "d1 + d2 must be > 0 (fracture strain at zero triaxiality)",
                ));
            }
        }
        Damage::Tensile { tensile_strength } => {
            c.positive("material.damage.tensile_strength", *tensile_strength, "Pa")?
        }
        Damage::Brittle {
            tensile_strength,
            fracture_toughness,
            residual_friction,
            band_width,
        } => {
            c.positive("material.damage.tensile_strength", *tensile_strength, "Pa")?;
            c.positive(
                "material.damage.fracture_toughness",
                *fracture_toughness,
                "Pa m^0.5",
            )?;
            c.range(
                "material.damage.residual_friction",
                *residual_friction,
                0.0,
                2.0,
                "-",
                (true, true),
            )?;
            if let Some(w) = band_width {
                c.positive("material.damage.band_width", *w, "m")?;
            }
            // Softening without snap-back needs the band narrower than 2 E G_f / sigma_t^2.
            let b = crate::material::BrittleFracture {
                tensile_strength: *tensile_strength,
                toughness: *fracture_toughness,
                residual_friction: *residual_friction,
                band_width: band_width.unwrap_or(s.solver.h_over_dx * s.workpiece.spacing),
            };
            let limit = b.max_band_width(m.youngs_modulus, m.poisson_ratio);
            if b.band_width >= limit {
                let why = format!(
                    "the crack band ({:.3e} m) must be narrower than 2 E G_f / sigma_t^2 = \
                     {limit:.3e} m or it snaps back: refine the spacing, lower the tensile \
                     strength or raise the toughness",
                    b.band_width
                );
                return Err(match band_width {
                    Some(w) => c.fail("material.damage.band_width", w, &why),
                    None => c.fail(
                        "workpiece.spacing",
                        s.workpiece.spacing,
                        &format!(
                            "below {:.3e} m ({why}; the band is the smoothing length h)",
                            limit / s.solver.h_over_dx
                        ),
                    ),
                });
            }
        }
    }
    for (field, prop, unit) in [
        ("material.specific_heat", Some(&m.specific_heat), "J/(kg K)"),
        ("material.conductivity", Some(&m.conductivity), "W/(m K)"),
        (
            "material.elastic_temperature",
            m.elastic_temperature.as_ref(),
            "Pa",
        ),
    ] {
        if let Some(p) = prop {
            check_property(&c, field, p, unit)?;
        }
    }

    if let Some(a) = &m.thermal_expansion {
        for t in PROPERTY_CHECK_TEMPERATURES {
            let v = crate::material::Props::eval(a, t);
            if !(v.is_finite() && (0.0..1e-3).contains(&v)) {
                return Err(c.fail(
                    "material.thermal_expansion",
                    format!("{v} 1/K at T = {t} K"),
                    "the coefficient must lie in [0, 1e-3) 1/K between 200 K and 1700 K",
                ));
            }
        }
    }
    if let Some(ml) = &m.melting {
        c.positive("material.melting.temperature", ml.temperature, "K")?;
        c.non_negative("material.melting.latent_heat", ml.latent_heat, "J/kg")?;
        c.range(
            "material.melting.range",
            ml.range,
            0.0,
            0.5 * ml.temperature,
            "K",
            (false, true),
        )?;
    }

    if let Some(t) = &s.tool {
        check_tool(&c, t, s)?;
    }
    let k = &s.kinematics;
    c.non_negative("kinematics.cutting_speed", k.cutting_speed, "m/s")?;
    if let Some(t) = k.travel {
        c.positive("kinematics.travel", t, "m")?;
    }
    if let Some(t) = k.end_time {
        c.positive("kinematics.end_time", t, "s")?;
    }
    if k.end_time.is_none() && (k.travel.is_none() || k.cutting_speed == 0.0) {
        return Err(c.fail(
            "kinematics.end_time",
            "missing",
            "set kinematics.end_time (s), or kinematics.travel (m) with a cutting_speed > 0",
        ));
    }
    if let Some(g) = k.start_gap {
        c.non_negative("kinematics.start_gap", g, "m")?;
    }

    if let Some(t) = &s.tool {
        check_tool_meets_workpiece(&c, t, s)?;
    }

    c.non_negative("contact.friction", s.contact.friction, "")?;
    c.range(
        "contact.friction_speed_drop",
        s.contact.friction_speed_drop,
        -s.contact.friction,
        10.0,
        "",
        (true, true),
    )?;
    c.positive(
        "contact.friction_decay_speed",
        s.contact.friction_decay_speed,
        "m/s",
    )?;
    c.range(
        "contact.penalty",
        s.contact.penalty,
        0.0,
        1.0,
        "",
        (false, true),
    )?;
    c.range(
        "contact.offset",
        s.contact.offset,
        0.0,
        2.0,
        "",
        (true, true),
    )?;

    let th = &s.thermal;
    c.range(
        "thermal.taylor_quinney",
        th.taylor_quinney,
        0.0,
        1.0,
        "",
        (true, true),
    )?;
    c.range(
        "thermal.friction_heat_fraction",
        th.friction_heat_fraction,
        0.0,
        1.0,
        "",
        (true, true),
    )?;

    let sv = &s.solver;
    c.range("solver.h_over_dx", sv.h_over_dx, 0.8, 3.0, "", (true, true))?;
    c.range("solver.cfl", sv.cfl, 0.0, 1.0, "", (false, true))?;
    c.non_negative("solver.av_alpha", sv.av_alpha, "")?;
    c.non_negative("solver.av_beta", sv.av_beta, "")?;
    c.range(
        "solver.artificial_stress",
        sv.artificial_stress,
        0.0,
        1.0,
        "",
        (true, true),
    )?;
    c.range(
        "solver.artificial_stress_exponent",
        sv.artificial_stress_exponent,
        1.0,
        16.0,
        "",
        (true, true),
    )?;
    c.range("solver.xsph", sv.xsph, 0.0, 1.0, "", (true, true))?;
    c.range(
        "solver.mass_scaling",
        sv.mass_scaling,
        1.0,
        1e6,
        "",
        (true, true),
    )?;
    c.range(
        "solver.time_scaling",
        sv.time_scaling,
        1.0,
        1e3,
        "",
        (true, true),
    )?;
    if sv.max_steps == 0 {
        return Err(c.fail("solver.max_steps", 0, "must be at least 1"));
    }
    if sv.resort_every == 0 {
        return Err(c.fail("solver.resort_every", 0, "must be at least 1"));
    }
    if sv.threads > MAX_THREADS {
        return Err(c.fail(
            "solver.threads",
            sv.threads,
            &format!("allowed range is [0, {MAX_THREADS}] (0: all cores)"),
        ));
    }

    let o = &s.output;
    if o.csv_every == 0 {
        return Err(c.fail("output.csv_every", 0, "must be at least 1"));
    }
    if o.snapshots > MAX_SNAPSHOTS {
        return Err(c.fail(
            "output.snapshots",
            o.snapshots,
            &format!("allowed range is [0, {MAX_SNAPSHOTS}]"),
        ));
    }
    c.range(
        "output.steady_fraction",
        o.steady_fraction,
        0.0,
        1.0,
        "",
        (false, true),
    )?;
    Ok(())
}

fn check_body(
    c: &Checker,
    name: &str,
    b: &Body,
    three_d: bool,
    spacing: f64,
) -> Result<(), ScenarioError> {
    let count = |extent: f64| extent / spacing;
    for i in 0..3 {
        c.range(
            &format!("{name}.origin[{i}]"),
            b.origin[i],
            -MAX_ORIGIN,
            MAX_ORIGIN,
            "m",
            (true, true),
        )?;
    }
    let speed = DVec3::from_array(b.velocity).length();
    if speed > MAX_BODY_SPEED {
        return Err(c.fail(
            &format!("{name}.velocity"),
            format!("{:?} m/s", b.velocity),
            &format!("the speed must be at most {MAX_BODY_SPEED:e} m/s"),
        ));
    }
    match b.shape {
        Shape::Box => {
            let axes = if three_d { 3 } else { 2 };
            for (i, axis) in ["x", "y", "z"].iter().enumerate().take(axes) {
                let f = format!("{name}.size[{i}] ({axis})");
                c.positive(&f, b.size[i], "m")?;
                if count(b.size[i]) < 3.0 {
                    return Err(c.fail(
                        &format!("{name}.spacing"),
                        metres(spacing),
                        &format!(
                            "at least 3 particles are needed along {axis}: spacing must be <= {}",
                            metres(b.size[i] / 3.0)
                        ),
                    ));
                }
            }
            if count(b.size[0]) * count(b.size[1]) * if three_d { count(b.size[2]) } else { 1.0 }
                > 5.0e7
            {
                return Err(c.fail(
                    "workpiece.spacing",
                    metres(spacing),
                    "more than 50 million particles; use a coarser spacing",
                ));
            }
        }
        Shape::Annulus | Shape::Cylinder => {
            c.positive(&format!("{name}.outer_radius"), b.outer_radius, "m")?;
            c.range(
                &format!("{name}.inner_radius"),
                b.inner_radius,
                0.0,
                b.outer_radius,
                "m",
                (true, false),
            )?;
            if b.shape == Shape::Annulus && three_d {
                return Err(c.fail(
                    &format!("{name}.shape"),
                    "annulus",
                    "annulus is plane strain only; use cylinder in 3d",
                ));
            }
            if b.shape == Shape::Cylinder {
                c.positive(&format!("{name}.size[1] (length)"), b.size[1], "m")?;
            }
            if count(b.outer_radius - b.inner_radius) < 2.0 {
                return Err(c.fail(
                    "workpiece.spacing",
                    metres(spacing),
                    "fewer than 2 particles across the wall; use a finer spacing",
                ));
            }
        }
    }
    if b.fixed_layers == 0 && !b.fixed_faces.is_empty() {
        return Err(c.fail(&format!("{name}.fixed_layers"), 0, "must be at least 1"));
    }
    Ok(())
}

fn check_property(c: &Checker, field: &str, p: &Property, unit: &str) -> Result<(), ScenarioError> {
    // A property must be positive and finite over the temperatures a run can see.
    for t in PROPERTY_CHECK_TEMPERATURES {
        let v = crate::material::Props::eval(p, t);
        if !(v.is_finite() && v > 0.0) {
            return Err(c.fail(
                field,
                format!("{v} {unit} at T = {t} K"),
                "the property must be finite and > 0 between 200 K and 1700 K",
            ));
        }
    }
    if let Property::Table { points } = p {
        if points.is_empty() || points.windows(2).any(|w| w[1][0] <= w[0][0]) {
            return Err(c.fail(
                &format!("{field}.points"),
                format!("{points:?}"),
                "at least one [T, value] point, temperatures strictly increasing",
            ));
        }
    }
    Ok(())
}

fn check_tool(c: &Checker, t: &Tool, s: &Scenario) -> Result<(), ScenarioError> {
    let spacing = s.workpiece.spacing;
    if t.kind != ToolKind::Wedge && t.edge_radius_wear != 0.0 {
        return Err(c.fail(
            "tool.edge_radius_wear",
            t.edge_radius_wear,
            "wear grows the wedge's edge radius (tool.kind = \"wedge\"); a grain's or a mesh's shape comes from its dimensions or its file",
        ));
    }
    c.range(
        "tool.compliance",
        t.compliance,
        0.0,
        1.0,
        "m/N",
        (true, true),
    )?;
    c.non_negative("tool.mount_time_constant", t.mount_time_constant, "s")?;
    match t.kind {
        ToolKind::Wedge | ToolKind::Grain => {
            c.range(
                "tool.rake_angle_deg",
                t.rake_angle_deg,
                -60.0,
                60.0,
                "deg",
                (true, true),
            )?;
            c.range(
                "tool.clearance_angle_deg",
                t.clearance_angle_deg,
                0.0,
                45.0,
                "deg",
                (false, true),
            )?;
            c.non_negative("tool.edge_radius", t.edge_radius, "m")?;
            c.range(
                "tool.edge_radius_wear",
                t.edge_radius_wear,
                0.0,
                MAX_EDGE_RADIUS_WEAR,
                "m/m",
                (true, true),
            )?;
            c.non_negative(
                "kinematics.cut_length_before",
                s.kinematics.cut_length_before,
                "m",
            )?;
            let worn = t.worn_edge_radius(s.kinematics.cut_length_before);
            if worn > 10.0 * s.kinematics.depth_of_cut.max(t.edge_radius)
                && t.edge_radius_wear > 0.0
            {
                return Err(c.fail(
                    "tool.edge_radius_wear",
                    t.edge_radius_wear,
                    &format!(
                        "the worn edge radius {worn:e} m after kinematics.cut_length_before = {} m is more than ten times the depth of cut and the new edge: the wear rate or the cut length is not physical",
                        s.kinematics.cut_length_before
                    ),
                ));
            }
            if t.rake_angle_deg + t.clearance_angle_deg >= 85.0 {
                return Err(c.fail(
                    "tool.rake_angle_deg",
                    t.rake_angle_deg,
                    "rake + clearance angle must be < 85 deg (the wedge must have a body)",
                ));
            }
            let doc = s.kinematics.depth_of_cut;
            if !(doc.is_finite() && doc > 0.0) {
                return Err(c.fail(
                    "kinematics.depth_of_cut",
                    metres(doc),
                    "must be > 0 m when a cutting tool is given",
                ));
            }
            // A chip needs at least two particle layers; a scratch (grain) needs half a spacing.
            let min_layers = if t.kind == ToolKind::Wedge { 2.0 } else { 0.5 };
            if doc < min_layers * spacing {
                return Err(c.fail(
                    "workpiece.spacing",
                    metres(spacing),
                    &format!(
                        "too coarse for the depth of cut {}: spacing must be <= {} ({min_layers} spacings across the uncut chip)",
                        metres(doc),
                        metres(doc / min_layers)
                    ),
                ));
            }
            if doc >= s.workpiece.size[1] {
                return Err(c.fail(
                    "kinematics.depth_of_cut",
                    metres(doc),
                    &format!(
                        "must be less than the workpiece height workpiece.size[1] ({})",
                        metres(s.workpiece.size[1])
                    ),
                ));
            }
            if let Some(w) = t.width {
                c.positive("tool.width", w, "m")?;
            }
            if t.kind == ToolKind::Grain {
                c.positive("tool.flat_width", t.flat_width, "m")?;
                c.positive("tool.flat_length", t.flat_length, "m")?;
                c.range(
                    "tool.flank_angle_deg",
                    t.flank_angle_deg,
                    0.0,
                    85.0,
                    "deg",
                    (true, true),
                )?;
            }
        }
        ToolKind::Box => {
            for i in 0..3 {
                if t.box_max[i].partial_cmp(&t.box_min[i]) != Some(std::cmp::Ordering::Greater) {
                    return Err(c.fail(
                        &format!("tool.box_max[{i}]"),
                        t.box_max[i],
                        "box_max must exceed box_min on every axis",
                    ));
                }
            }
        }
        ToolKind::Mesh => {
            if t.mesh.as_deref().unwrap_or("").is_empty() {
                return Err(c.fail(
                    "tool.mesh",
                    "missing",
                    "a mesh file path (.stl) or a grain measurement (.al3d, .xyz, .txt, .csv, .ply) is required for kind = \"mesh\"",
                ));
            }
            let doc = s.kinematics.depth_of_cut;
            if !(doc > 0.0 && doc < s.workpiece.size[1]) {
                return Err(c.fail(
                    "kinematics.depth_of_cut",
                    metres(doc),
                    &format!(
                        "allowed range is (0, {}) for a mesh tool: above zero and less than the workpiece height workpiece.size[1]",
                        metres(s.workpiece.size[1])
                    ),
                ));
            }
            if t.grain_smooth > MAX_SMOOTH_PASSES {
                return Err(c.fail(
                    "tool.grain_smooth",
                    t.grain_smooth,
                    &format!("allowed range is [0, {MAX_SMOOTH_PASSES}] passes"),
                ));
            }
            c.positive("tool.mesh_scale", t.mesh_scale, "m per mesh unit")?;
            c.positive("tool.grain_crop_depth", t.grain_crop_depth, "m")?;
            c.range(
                "tool.grain_triangles",
                t.grain_triangles as f64,
                64.0,
                2e6,
                "",
                (true, true),
            )?;
            let max_tilt = crate::tool::grain::MAX_TILT_DEG;
            c.range(
                "tool.grain_tilt_deg",
                t.grain_tilt_deg,
                -max_tilt,
                max_tilt,
                "deg",
                (true, true),
            )?;
            if crate::tool::grain::CutDirection::parse(&t.grain_cut_direction).is_err() {
                return Err(c.fail(
                    "tool.grain_cut_direction",
                    &t.grain_cut_direction,
                    "allowed: x, -x, y, -y (the measurement axis the tool moves along)",
                ));
            }
        }
    }
    if t.kind != ToolKind::Box {
        held_layers_below_the_cut(s, c)?;
    }
    Ok(())
}

/// A cutting tool must stay above the layers a fixed bottom face holds: contact does not push
/// held particles, so a tool reaching them would pass through the material there unresisted.
/// The held layers' contact reach ends `fixed_layers` spacings above the bottom of a box.
fn held_layers_below_the_cut(s: &Scenario, c: &Checker) -> Result<(), ScenarioError> {
    let w = &s.workpiece;
    if w.shape != Shape::Box || !w.fixed_faces.contains(&Face::Bottom) {
        return Ok(());
    }
    let free = w.size[1] - w.fixed_layers as f64 * w.spacing;
    let doc = s.kinematics.depth_of_cut;
    if doc >= free * (1.0 - 1e-9) {
        return Err(c.fail(
            "kinematics.depth_of_cut",
            metres(doc),
            &format!(
                "must be less than {}: the workpiece height workpiece.size[1] ({}) less the {} layers its fixed bottom face holds (workpiece.fixed_layers × workpiece.spacing), which the tool must not reach",
                metres(free),
                metres(w.size[1]),
                w.fixed_layers
            ),
        ));
    }
    Ok(())
}

/// The box that holds a body's particles (m); plane strain leaves z at zero.
fn body_bounds(b: &Body, three_d: bool) -> (DVec3, DVec3) {
    let o = DVec3::from_array(b.origin);
    let (lo, hi) = match b.shape {
        Shape::Box => (o, o + DVec3::from_array(b.size)),
        Shape::Annulus => (
            o - DVec3::new(b.outer_radius, b.outer_radius, 0.0),
            o + DVec3::new(b.outer_radius, b.outer_radius, 0.0),
        ),
        Shape::Cylinder => (
            o - DVec3::new(b.outer_radius, 0.0, b.outer_radius),
            o + DVec3::new(b.outer_radius, b.size[1], b.outer_radius),
        ),
    };
    if three_d {
        (lo, hi)
    } else {
        (lo.with_z(0.0), hi.with_z(0.0))
    }
}

/// A tool that never touches the workpiece gives a run of zero forces that looks complete:
/// refuse it. A parametric or mesh tool starts `start_gap` ahead of the workpiece and travels
/// the cut's length; a box tool sits where its corners say and travels the same way. Bodies
/// that move (impact tests) may reach a resting tool themselves.
fn check_tool_meets_workpiece(c: &Checker, t: &Tool, s: &Scenario) -> Result<(), ScenarioError> {
    let k = &s.kinematics;
    let speed = k.cutting_speed * s.solver.time_scaling;
    let end_time = match (k.end_time, k.travel) {
        (Some(t), _) => t,
        (None, Some(travel)) if speed > 0.0 => travel / speed,
        _ => return Ok(()),
    };
    let travel = speed * end_time;
    let three_d = s.is_3d();
    let mut bodies = vec![s.workpiece.body()];
    bodies.extend(s.extra_bodies.iter().cloned());
    let bodies_move = bodies.iter().any(|b| b.velocity.iter().any(|v| *v != 0.0));
    let dx = s.workpiece.spacing;
    if t.kind != ToolKind::Box {
        // The gap is between the workpiece's surface (half a spacing past its last
        // particles) and the tool's leading point.
        let gap = s.start_gap();
        if !bodies_move && travel <= gap {
            return Err(c.fail(
                "kinematics.start_gap",
                format!("{gap:e} m"),
                &format!(
                    "the tool starts this far ahead of the workpiece and travels only {travel:e} m (cutting_speed x end time): it never meets the workpiece; lower the start gap or lengthen kinematics.travel"
                ),
            ));
        }
        return Ok(());
    }
    // Box tool: its swept box against every body's swept box, with the contact reach.
    let reach = 4.0 * dx;
    let (mut tlo, mut thi) = (DVec3::from_array(t.box_min), DVec3::from_array(t.box_max));
    tlo.x -= travel;
    if !three_d {
        (tlo.z, thi.z) = (0.0, 0.0);
    }
    let meets = bodies.iter().any(|b| {
        let (mut lo, mut hi) = body_bounds(b, three_d);
        let sweep = DVec3::from_array(b.velocity) * end_time;
        let sweep = if three_d { sweep } else { sweep.with_z(0.0) };
        lo = lo.min(lo + sweep) - DVec3::splat(reach);
        hi = hi.max(hi + sweep) + DVec3::splat(reach);
        (0..3).all(|i| tlo[i] <= hi[i] && thi[i] >= lo[i])
    });
    if meets {
        return Ok(());
    }
    Err(c.fail(
        "tool.box_min",
        format!("{:?} m", t.box_min),
        &format!(
            "the box tool ({:?} to {:?} m, moving {travel:e} m toward -x) never comes within the contact reach ({reach:e} m) of the workpiece: place it where it meets the bodies",
            t.box_min, t.box_max
        ),
    ))
}
