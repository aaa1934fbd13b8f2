//! Scenario files: loading, `--set` overrides and validation.

mod overrides;
mod schema;
mod validate;

pub use overrides::apply_override;
pub use schema::*;
pub use validate::{
    validate, MAX_BODY_SPEED, MAX_EDGE_RADIUS_WEAR, MAX_ORIGIN, MAX_SMOOTH_PASSES, MAX_SNAPSHOTS,
    MAX_THREADS,
};

use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A problem with a scenario, naming the file, the field and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{file}: cannot read the scenario file: {source}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: --set {assignment}: {message}")]
    Override {
        file: String,
        assignment: String,
        message: String,
    },
    /// `value` and `allowed` hold lengths in metres (the scenario's unit); the message shows
    /// them as a person reads them (`20.0 µm`, `750 nm`).
    #[error(
        "{file}: field `{field}` = {}: {}",
        crate::units::lengths_for_person(.value),
        crate::units::lengths_for_person(.allowed)
    )]
    Invalid {
        file: String,
        field: String,
        value: String,
        allowed: String,
    },
}

/// A scenario together with where it came from (mesh paths are relative to it).
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub scenario: Scenario,
    /// The file it was read from, or `builtin:NAME`.
    pub source: String,
    /// Directory that relative paths in the scenario refer to.
    pub base_dir: PathBuf,
    /// A file was read whose name is also a built-in's (the file wins; say so to the user).
    pub shadows_builtin: bool,
}

impl LoadedScenario {
    /// Which scenario this is, for the user: the file or the built-in, and a file that hides a
    /// built-in of the same name.
    pub fn describe_source(&self) -> String {
        if self.shadows_builtin {
            format!(
                "the file {} (not the built-in of the same name: use builtin:{} for that)",
                self.source, self.source
            )
        } else {
            self.source.clone()
        }
    }
}

/// Built-in scenarios shipped in `assets/scenarios/`, compiled into the binary.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "silk-orthogonal",
        include_str!("../../assets/scenarios/silk-orthogonal.toml"),
    ),
    (
        "silicon-scratch",
        include_str!("../../assets/scenarios/silicon-scratch.toml"),
    ),
    (
        "grain-scratch",
        include_str!("../../assets/scenarios/grain-scratch.toml"),
    ),
];

/// Named variants of the built-ins: a base and the overrides that make it.
pub const BUILTIN_VARIANTS: &[(&str, &str, &[&str])] = &[
    (
        "grain-scratch-as-printed",
        "grain-scratch",
        SEED001_AS_PRINTED_THERMAL,
    ),
    (
        "silicon-scratch-as-printed",
        "silicon-scratch",
        SEED001_AS_PRINTED_THERMAL,
    ),
];

/// Seed 001 Table 2's c_p and lambda with the printed "+273 K" read literally, T in kelvin
/// (for reproducing the paper as printed; docs/physics.md says why the default reads deg C).
pub const SEED001_AS_PRINTED_THERMAL: &[&str] = &[
    "material.specific_heat.offset=273.0",
    "material.conductivity.offset=273.0",
];

/// The scenario the README's main command runs.
pub const DEFAULT_SCENARIO: &str = "silk-orthogonal";

/// Load a scenario from a path, or a built-in by name (`silk-orthogonal`), then apply overrides and validate.
pub fn load(spec: &str, overrides: &[String]) -> Result<LoadedScenario, ScenarioError> {
    let bare = spec.trim_start_matches("builtin:");
    if let Some((name, base, sets)) = BUILTIN_VARIANTS.iter().find(|v| v.0 == bare) {
        if spec.starts_with("builtin:") || !Path::new(spec).is_file() {
            let mut all: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            all.push(format!("name=\"{name}\""));
            all.extend(overrides.iter().cloned());
            let mut l = load(&format!("builtin:{base}"), &all)?;
            l.source = format!("builtin:{name}");
            return Ok(l);
        }
    }
    let builtin = BUILTIN
        .iter()
        .find(|(name, _)| *name == spec || format!("builtin:{name}") == spec);
    // A file of that name in the working directory wins over a bare built-in name.
    let file_wins = builtin.is_some() && !spec.starts_with("builtin:") && Path::new(spec).is_file();
    let (text, source, base_dir) = if let Some((_, text)) = builtin.filter(|_| !file_wins) {
        (
            text.to_string(),
            format!("builtin:{}", spec.trim_start_matches("builtin:")),
            PathBuf::from("."),
        )
    } else {
        let path = Path::new(spec);
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            file: spec.to_string(),
            source,
        })?;
        let base = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        (text, spec.to_string(), base)
    };
    let scenario = parse(&text, &source, overrides)?;
    Ok(LoadedScenario {
        scenario,
        source,
        base_dir,
        shadows_builtin: file_wins,
    })
}

/// Parse scenario text, apply `key=value` overrides, and validate.
///
/// A schema error in the file is reported with the file's own line numbers; one that only an
/// override brings in names that `--set` assignment instead.
pub fn parse(text: &str, file: &str, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Parse {
        file: file.to_string(),
        message: format!("malformed TOML: {}", e.to_string().trim_end()),
    })?;
    let mut value = table.clone();
    for assignment in overrides {
        apply_override(&mut value, assignment).map_err(|message| ScenarioError::Override {
            file: file.to_string(),
            assignment: assignment.clone(),
            message,
        })?;
    }
    let scenario = match Scenario::deserialize_table(value) {
        Ok(s) => s,
        Err(_) if overrides.is_empty() => return Err(schema_error(text, file)),
        Err(message) => {
            // The file's own error first, with its lines; else the assignment that broke it.
            if toml::from_str::<Scenario>(text).is_err() {
                return Err(schema_error(text, file));
            }
            let culprit = overrides.iter().find(|a| {
                let mut one = table.clone();
                apply_override(&mut one, a).is_ok() && Scenario::deserialize_table(one).is_err()
            });
            return Err(ScenarioError::Override {
                file: file.to_string(),
                assignment: culprit
                    .cloned()
                    .unwrap_or_else(|| overrides.join(" --set ")),
                message,
            });
        }
    };
    validate(&scenario, file)?;
    Ok(scenario)
}

/// A schema error read straight from the user's text, so that its line and column are the file's.
fn schema_error(text: &str, file: &str) -> ScenarioError {
    let message = match toml::from_str::<Scenario>(text) {
        Err(e) => format!(
            "{} (see docs/scenario.md for every field, its unit and default)",
            e.to_string().trim_end()
        ),
        Ok(_) => "the scenario does not match the schema (see docs/scenario.md)".to_string(),
    };
    ScenarioError::Parse {
        file: file.to_string(),
        message,
    }
}

impl Scenario {
    /// The schema over a table already parsed: the message names the field, without a line
    /// (the table is no longer the user's text).
    fn deserialize_table(table: toml::Table) -> Result<Scenario, String> {
        Scenario::deserialize(toml::Value::Table(table)).map_err(|e| {
            format!(
                "{} (see docs/scenario.md for every field, its unit and default)",
                e.message().trim_end()
            )
        })
    }

    /// Serialize back to TOML (used to record the exact scenario a run used).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialize: {e}"))
    }

    pub fn is_3d(&self) -> bool {
        self.workpiece.dimension == Dimension::ThreeD
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_parse_and_validate() {
        for (name, _) in BUILTIN {
            load(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    #[test]
    fn unknown_key_is_named() {
        let text = BUILTIN[0]
            .1
            .replace("[material]", "[material]\nyoungs_modulos = 1.0");
        let err = parse(&text, "x.toml", &[]).unwrap_err().to_string();
        assert!(err.contains("youngs_modulos"), "{err}");
        assert!(err.contains("x.toml"), "{err}");
    }

    #[test]
    fn unknown_key_in_workpiece_is_named() {
        let text = BUILTIN[0]
            .1
            .replace("[workpiece]", "[workpiece]\nspacingg = 1.0");
        let err = parse(&text, "x.toml", &[]).unwrap_err().to_string();
        assert!(err.contains("spacingg"), "{err}");
    }

    #[test]
    fn malformed_toml_is_reported() {
        let err = parse("[workpiece\nspacing = 1", "bad.toml", &[])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("bad.toml") && err.contains("malformed TOML"),
            "{err}"
        );
    }

    #[test]
    fn missing_field_is_named() {
        let text = BUILTIN[0]
            .1
            .lines()
            .filter(|l| !l.starts_with("density"))
            .collect::<Vec<_>>()
            .join("\n");
        let err = parse(&text, "x.toml", &[]).unwrap_err().to_string();
        assert!(err.contains("density"), "{err}");
    }

    #[test]
    fn override_changes_value() {
        let s = parse(BUILTIN[0].1, "x", &["material.cs.p=5".into()]).unwrap();
        assert_eq!(s.material.cs.unwrap().p, 5.0);
        let s = parse(
            BUILTIN[0].1,
            "x",
            &["kinematics.depth_of_cut=1.5e-6".into()],
        )
        .unwrap();
        assert_eq!(s.kinematics.depth_of_cut, 1.5e-6);
    }

    #[test]
    fn override_of_unknown_key_fails() {
        let err = parse(BUILTIN[0].1, "x", &["material.cs.q=5".into()])
            .unwrap_err()
            .to_string();
        assert!(err.contains("`q`") || err.contains("q"), "{err}");
    }

    #[test]
    fn non_physical_values_are_refused() {
        for (set, field) in [
            ("material.youngs_modulus=-1", "material.youngs_modulus"),
            ("material.youngs_modulus=0", "material.youngs_modulus"),
            ("material.poisson_ratio=0.5", "material.poisson_ratio"),
            ("kinematics.depth_of_cut=0", "kinematics.depth_of_cut"),
            ("kinematics.depth_of_cut=-1e-6", "kinematics.depth_of_cut"),
            ("workpiece.spacing=1.5e-6", "workpiece.spacing"),
            ("material.density=0", "material.density"),
            ("solver.cfl=2", "solver.cfl"),
        ] {
            let err = parse(BUILTIN[0].1, "f.toml", &[set.into()])
                .unwrap_err()
                .to_string();
            assert!(err.contains(field), "{set}: {err}");
            assert!(err.contains("f.toml"), "{set}: {err}");
        }
        let grain = BUILTIN.iter().find(|b| b.0 == "grain-scratch").unwrap().1;
        assert!(parse(grain, "g.toml", &["tool.grain_tilt_deg=-10".into()]).is_ok());
        let err = parse(grain, "g.toml", &["tool.grain_tilt_deg=45".into()])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("tool.grain_tilt_deg") && err.contains("30"),
            "{err}"
        );
    }

    /// A cut that reaches the held bottom layers is refused (contact does not push held
    /// particles, so the tool would pass through them): a 3 um block at 1 um spacing holds its
    /// two lowest layers, so a 1 um cut (a mesh tool) or a 2 um cut (a wedge) is refused and a
    /// 0.9 um one runs.
    #[test]
    fn a_cut_into_the_held_bottom_layers_is_refused() {
        let grain = BUILTIN.iter().find(|b| b.0 == "grain-scratch").unwrap().1;
        let sets = |doc: &str| -> Vec<String> {
            vec![
                "workpiece.spacing=1e-6".into(),
                "workpiece.size=[28e-6, 3e-6, 20e-6]".into(),
                format!("kinematics.depth_of_cut={doc}"),
            ]
        };
        assert!(parse(grain, "g.toml", &sets("0.9e-6")).is_ok());
        for doc in ["1e-6", "1.5e-6"] {
            let err = parse(grain, "g.toml", &sets(doc)).unwrap_err().to_string();
            assert!(
                err.contains("kinematics.depth_of_cut")
                    && err.contains("fixed_layers")
                    && err.contains("g.toml"),
                "{doc}: {err}"
            );
        }
        let silk = BUILTIN.iter().find(|b| b.0 == "silk-orthogonal").unwrap().1;
        let ok = parse(silk, "s.toml", &[]).unwrap();
        let w = &ok.workpiece;
        let reach = w.size[1] - w.fixed_layers as f64 * w.spacing;
        let err = parse(
            silk,
            "s.toml",
            &[format!("kinematics.depth_of_cut={reach:e}")],
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("fixed_layers"), "{err}");
    }
}
