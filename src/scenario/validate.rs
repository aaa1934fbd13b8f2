//! Physical and numerical range checks on a parsed scenario.

use super::schema::*;
use super::ScenarioError;

struct Checker<'a> {
    file: &'a str,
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

/// Check every field that has a physical or numerical range.
pub fn validate(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let c = Checker { file };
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

    c.non_negative("contact.friction", s.contact.friction, "")?;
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

    let o = &s.output;
    if o.csv_every == 0 {
        return Err(c.fail("output.csv_every", 0, "must be at least 1"));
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
    match b.shape {
        Shape::Box => {
            let axes = if three_d { 3 } else { 2 };
            for (i, axis) in ["x", "y", "z"].iter().enumerate().take(axes) {
                let f = format!("{name}.size[{i}] ({axis})");
                c.positive(&f, b.size[i], "m")?;
                if count(b.size[i]) < 3.0 {
                    return Err(c.fail(
                        &format!("{name}.spacing"),
                        format!("{spacing} m"),
                        &format!(
                            "at least 3 particles are needed along {axis}: spacing must be <= {} m",
                            b.size[i] / 3.0
                        ),
                    ));
                }
            }
            if count(b.size[0]) * count(b.size[1]) * if three_d { count(b.size[2]) } else { 1.0 }
                > 5.0e7
            {
                return Err(c.fail(
                    "workpiece.spacing",
                    format!("{spacing} m"),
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
                    format!("{spacing} m"),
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
    for t in [200.0, 300.0, 600.0, 1000.0, 1700.0] {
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
                    format!("{doc} m"),
                    "must be > 0 m when a cutting tool is given",
                ));
            }
            // A chip needs at least two particle layers; a scratch (grain) needs half a spacing.
            let min_layers = if t.kind == ToolKind::Wedge { 2.0 } else { 0.5 };
            if doc < min_layers * spacing {
                return Err(c.fail(
                    "workpiece.spacing",
                    format!("{spacing} m"),
                    &format!(
                        "too coarse for the depth of cut {doc} m: spacing must be <= {} m ({min_layers} spacings across the uncut chip)",
                        doc / min_layers
                    ),
                ));
            }
            if doc >= s.workpiece.size[1] {
                return Err(c.fail(
                    "kinematics.depth_of_cut",
                    format!("{doc} m"),
                    "must be less than the workpiece height workpiece.size[1]",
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
    Ok(())
}
