//! One comparison of a recording set, from its inputs to its answer and report: the pairs
//! (against a set of simulated values, or against runs of a scenario at every cut's
//! conditions), the time series, the located mismatch with the series' windows and bands in the
//! same false-discovery family, and the report folder. `swarf compare` prints it; the
//! workbench's compare window runs it on a thread and shows it. Headless.

use super::compare::{self, Located, Pair};
use super::series::{self, SeriesComparison};
use crate::batch::{Backend, VaryDesign};
use crate::recording::set::RecordingSet;
use std::path::{Path, PathBuf};

/// The runs of a scenario the set is compared with.
pub struct ScenarioRuns {
    /// Built-in name or scenario file.
    pub scenario: String,
    /// Overrides for every run (KEY=VALUE).
    pub sets: Vec<String>,
    /// A design of conditions the set does not know (then `along` is needed).
    pub vary: VaryDesign,
    pub backend: Backend,
    /// The swarf executable the runs are processes of.
    pub exe: PathBuf,
    /// The batch's folder (resumable: runs already done are reused).
    pub runs_dir: PathBuf,
    /// No per-run progress lines on standard output.
    pub quiet: bool,
}

/// What the set is compared with.
pub enum Against {
    /// A set of simulated values in the manifest format.
    Simulated(PathBuf),
    Scenario(Box<ScenarioRuns>),
}

/// The comparison's answer.
pub struct Comparison {
    /// The compared pairs, their condition in SI (`scale` gives the axis's unit).
    pub pairs: Vec<Pair>,
    /// Measured cuts outside the simulated range along the axis (left out).
    pub outside: usize,
    pub series: Vec<SeriesComparison>,
    /// Per window and band of `series`, in `series::p_values` order: significant.
    pub series_flags: Vec<bool>,
    pub located: Located,
    pub notes: Vec<String>,
    /// The axis: a condition (depth_of_cut) or a measured observable, its unit ("µm", "N",
    /// "") and the factor from SI to it.
    pub axis: String,
    pub unit: &'static str,
    pub scale: f64,
    /// One line on where the simulated values came from.
    pub source: String,
}

/// Compare `m` with `against` along `along` (default: cut by cut, along the depth of cut when
/// every cut knows it), with false discovery rate `fdr`.
pub fn run(
    m: &RecordingSet,
    against: &Against,
    along: Option<&str>,
    fdr: f64,
) -> Result<Comparison, String> {
    if !(fdr > 0.0 && fdr < 1.0) {
        return Err(format!(
            "false discovery rate (--fdr) {fdr}: allowed (0, 1)"
        ));
    }
    let mut notes = Vec::new();
    let (pairs, outside, series_found, source) = match against {
        Against::Simulated(simulated) => {
            let s = RecordingSet::read(simulated)?;
            let (found, series_notes) = series::between_sets(m, &s);
            notes.extend(series_notes);
            // A set of time series alone has no reduced observables to pair.
            let series_only = !found.is_empty() && m.cuts.iter().all(|c| c.observables.is_empty());
            let (pairs, outside) = if series_only {
                (Vec::new(), 0)
            } else {
                compare::pairs_between(m, &s, along)?
            };
            let source = format!(
                "Recording set `{}` against the simulated set `{}`.",
                m.path.display(),
                simulated.display()
            );
            (pairs, outside, found, source)
        }
        Against::Scenario(r) => {
            super::simulate::check_runs(m, &r.scenario, &r.sets, &r.vary)?;
            let sim = super::simulate::run(
                m,
                &r.scenario,
                &r.sets,
                &r.vary,
                along,
                &r.runs_dir,
                &r.backend,
                &r.exe,
                r.quiet,
            )?;
            notes = sim.notes;
            let source = format!(
                "Recording set `{}` against runs of `{}` at each cut's conditions (`{}`, \
                 results.csv there).",
                m.path.display(),
                r.scenario,
                r.runs_dir.display()
            );
            (sim.pairs, sim.outside, sim.series, source)
        }
    };
    if pairs.is_empty() && series_found.is_empty() {
        let mut why = notes.clone();
        if let (true, Some(axis)) = (outside > 0, along) {
            why.insert(
                0,
                format!(
                    "{outside} measured value(s) lie outside the simulated range along {axis} \
                     (none inside it): widen the design (--vary) or the simulated set so that \
                     the runs span the measured {axis}"
                ),
            );
        }
        return Err(format!(
            "no observable could be compared{}",
            if why.is_empty() {
                String::new()
            } else {
                format!(": {}", why.join("; "))
            }
        ));
    }
    let by_depth = matches!(against, Against::Scenario(_))
        && m.cuts
            .iter()
            .all(|c| c.conditions.contains_key("depth_of_cut"));
    let axis = along
        .unwrap_or(if by_depth {
            "depth_of_cut"
        } else {
            "condition"
        })
        .to_string();
    // The axis's unit: depths in µm, forces (comparing along a measured force) in N.
    let (unit, scale) = super::compare::axis_unit(&axis);
    // Located along the axis in its unit (the sentence's ranges read in it).
    let extra = series::p_values(&series_found);
    let (located, series_flags) = compare::locate_along_with(&pairs, &extra, fdr, &axis);
    Ok(Comparison {
        pairs,
        outside,
        series: series_found,
        series_flags,
        located,
        notes,
        axis,
        unit,
        scale,
        source,
    })
}

impl Comparison {
    /// Write report.md, report.html, compare.json and the plots into `dir`.
    pub fn write_report(&self, dir: &Path, title: &str) -> Result<Vec<PathBuf>, String> {
        let axis = super::report::Axis {
            name: &self.axis,
            scale: self.scale,
            unit: self.unit,
        };
        super::report::write_report(
            dir,
            title,
            &self.source,
            &self.pairs,
            &self.located,
            &super::report::SeriesFound {
                comparisons: &self.series,
                flags: &self.series_flags,
            },
            &self.notes,
            &axis,
        )
    }

    /// The window and band flags of series `k`.
    pub fn flags_of(&self, k: usize) -> &[bool] {
        series::flags_of(&self.series, &self.series_flags, k)
    }

    /// Per pair, its standardised residual (simulated − measured) / noise of its observable
    /// (NaN where the noise is unknown), in the order of `pairs`.
    pub fn residuals(&self) -> Vec<f64> {
        self.pairs
            .iter()
            .map(|p| {
                self.located
                    .observables
                    .iter()
                    .find(|o| o.observable == p.observable)
                    .filter(|o| o.noise.is_finite() && o.noise > 0.0)
                    .map_or(f64::NAN, |o| (p.simulated - p.measured) / o.noise)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table1() -> RecordingSet {
        RecordingSet::read(Path::new("assets/recordings/seed001-table1/recording.toml")).unwrap()
    }

    #[test]
    fn a_false_discovery_rate_outside_zero_one_is_refused() {
        let against =
            Against::Simulated("assets/recordings/seed001-fast-runs/recording.toml".into());
        for fdr in [0.0, 1.0, 1.5, f64::NAN] {
            let e = run(&table1(), &against, Some("peak_cutting_force"), fdr)
                .err()
                .unwrap();
            assert!(e.contains("allowed (0, 1)"), "{e}");
        }
    }

    #[test]
    fn seed_001_against_its_fast_runs_locates_the_normal_force() {
        let against =
            Against::Simulated("assets/recordings/seed001-fast-runs/recording.toml".into());
        let c = run(&table1(), &against, Some("peak_cutting_force"), 0.05).unwrap();
        assert_eq!(c.axis, "peak_cutting_force");
        assert_eq!((c.unit, c.scale), ("N", 1.0));
        let z = c.residuals();
        assert_eq!(z.len(), c.pairs.len());
        // The normal force is simulated too high at nearly every scratch (up to 11 times),
        // more than two noise levels off (19 of 19 in range with the 2026-12-21 runs; 18 of 20
        // with the 2026-12-20 runs, whose 1000 and 1500 nm scratches cut into the held layers).
        let fnormal: Vec<(f64, f64)> = c
            .pairs
            .iter()
            .zip(&z)
            .filter(|(p, _)| p.observable == "peak_normal_force")
            .map(|(p, z)| (p.simulated / p.measured, *z))
            .collect();
        assert!(fnormal.len() >= 10, "{} normal-force pairs", fnormal.len());
        let high = fnormal.iter().filter(|(r, z)| *r > 1.1 && *z > 2.0).count();
        assert!(4 * high >= 3 * fnormal.len(), "{high} high: {fnormal:?}");
        assert!(fnormal.iter().any(|(r, _)| *r > 5.0), "{fnormal:?}");
        let o = c
            .located
            .observables
            .iter()
            .find(|o| o.observable == "peak_normal_force")
            .unwrap();
        assert!(o.offset_significant && o.mean_relative > 1.0, "{o:?}");
        assert!(
            c.located.sentence.contains("peak_normal_force"),
            "{}",
            c.located.sentence
        );
    }
}
