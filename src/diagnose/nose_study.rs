//! What the comparison itself contributes when a plane-strain cut is compared with a round-nose
//! turning experiment's specific cutting force (issue 17, seed 000): the section (the strip
//! model of `tool::nose_section` on the scenario's own force against depth) and the speed (the
//! scenario at another cutting speed, e.g. the paper's simulated one). Headless; its runs are one
//! batch (a sweep, resumable and cached like the diagnosis's).
//!
//! Everything here is **predicted**: the plane-strain runs are the scenario as given, nothing is
//! tuned to the measured values; the measurement's own depth trend, read through the same strip
//! model, is shown beside it as what the measured values imply for a plane-strain cut.

use crate::batch::sweep::{PointState, Sweep};
use crate::batch::{self, design::Point, Backend};
use crate::tool::nose_section::{LinearForce, RoundNose};
use std::path::{Path, PathBuf};

/// The study: a plane-strain scenario at the laboratory's speed over a range of depths (the
/// force against depth the strip model integrates), and at `other_speed` at the measured depths.
#[derive(Debug, Clone)]
pub struct NoseStudy {
    pub scenario: String,
    pub sets: Vec<String>,
    /// The experiment's nose radius (m).
    pub radius: f64,
    /// The experiment's cutting speed (m/s).
    pub lab_speed: f64,
    /// Another speed to compare with (m/s), e.g. the paper's simulated one.
    pub other_speed: f64,
    /// Depths of the force-against-depth runs (m).
    pub strip_depths: Vec<f64>,
    /// Measured (depth m, specific cutting force Pa) at the laboratory's speed.
    pub measured: Vec<(f64, f64)>,
}

/// One measured depth.
#[derive(Debug, Clone, serde::Serialize)]
pub struct NoseRow {
    pub depth: f64,
    pub measured: f64,
    /// The plane-strain run's F_s at the laboratory's speed (Pa).
    pub plane: f64,
    /// What the round-nose section adds to it (Pa), from the fitted force line, and the 95 %
    /// half-width from the line's offset.
    pub section_gain: f64,
    pub section_gain_95: f64,
    /// The plane-strain run's F_s at the other speed (Pa).
    pub other_speed: Option<f64>,
    /// The measured value's plane-strain equivalent by the measurement's own depth trend (Pa):
    /// None with fewer than two measured depths.
    pub measured_plane: Option<f64>,
}

/// The study's result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct NoseReport {
    pub radius: f64,
    pub lab_speed: f64,
    pub other_speed: f64,
    /// f(t) = offset + slope t fitted to the runs at the laboratory's speed (N/m, Pa).
    pub offset: f64,
    pub offset_se: f64,
    /// The offset's 95 % half-width (Student's t, runs − 2 degrees of freedom).
    pub offset_95: f64,
    pub slope: f64,
    /// Runs in the fit (at the laboratory's speed).
    pub line_runs: usize,
    /// The measured values' offset by the strip model (N/m), with two or more depths.
    pub measured_offset: Option<f64>,
    pub rows: Vec<NoseRow>,
    pub runs: usize,
    pub notes: Vec<String>,
}

const SPEED: &str = "kinematics.cutting_speed";
const DEPTH: &str = "kinematics.depth_of_cut";

impl NoseStudy {
    fn points(&self) -> Vec<Point> {
        let point = |v: f64, d: f64| Point {
            values: vec![
                (SPEED.to_string(), format!("{v:e}")),
                (DEPTH.to_string(), format!("{d:e}")),
            ],
        };
        let mut depths = self.strip_depths.clone();
        depths.extend(self.measured.iter().map(|m| m.0));
        depths.sort_by(f64::total_cmp);
        depths.dedup();
        let mut pts: Vec<Point> = depths.iter().map(|&d| point(self.lab_speed, d)).collect();
        pts.extend(self.measured.iter().map(|m| point(self.other_speed, m.0)));
        pts
    }

    fn check(&self) -> Result<(), String> {
        let speeds_ok = [self.lab_speed, self.other_speed]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0);
        if !speeds_ok {
            return Err(format!(
                "cutting speeds {} and {} m/s: must be positive",
                self.lab_speed, self.other_speed
            ));
        }
        if self.measured.is_empty() {
            return Err("no measured specific cutting force to compare with".into());
        }
        let nose = RoundNose {
            radius: self.radius,
        };
        for &(d, _) in self.measured.iter() {
            nose.check(d)?;
        }
        Ok(())
    }

    /// Run the batch in `dir` and read it.
    pub fn run(
        &self,
        dir: &Path,
        backend: &Backend,
        exe: &Path,
        quiet: bool,
    ) -> Result<NoseReport, String> {
        self.check()?;
        let points = self.points();
        let keys = [SPEED.to_string(), DEPTH.to_string()];
        let design = "a round-nose section and the speed against a plane-strain cut";
        let sweep = Sweep::open(dir, &self.scenario, &self.sets, design, &keys, points, &[])
            .map_err(|e| e.to_string())?;
        batch::run(&sweep, backend, exe, false, quiet).map_err(|e| e.to_string())?;
        let mut notes = Vec::new();
        // (speed, depth, F_s) of every run that finished.
        let mut done: Vec<(f64, f64, f64)> = Vec::new();
        for i in 0..sweep.len() {
            let p = &sweep.points[i];
            let value = |k: &str| {
                p.values
                    .iter()
                    .find(|(key, _)| key == k)
                    .and_then(|(_, v)| v.parse::<f64>().ok())
            };
            let (Some(v), Some(d)) = (value(SPEED), value(DEPTH)) else {
                continue;
            };
            match sweep.state(i) {
                PointState::Done(_) => {}
                s => {
                    notes.push(format!(
                        "the run at {v} m/s, {:.3} µm is {}: left out",
                        d * 1e6,
                        s.word()
                    ));
                    continue;
                }
            }
            match sweep
                .summary(i)?
                .get("specific_cutting_force")
                .and_then(|x| x.as_float())
            {
                Some(fs) if fs.is_finite() => done.push((v, d, fs)),
                _ => notes.push(format!(
                    "{}: no specific_cutting_force (left out)",
                    sweep.run_dir(i).display()
                )),
            }
        }
        let at = |v: f64, d: f64| {
            done.iter()
                .find(|r| r.0 == v && (r.1 - d).abs() <= 1e-12)
                .map(|r| r.2)
        };
        // Force per width f = F_s d at the laboratory's speed.
        let line_points: Vec<(f64, f64)> = done
            .iter()
            .filter(|r| r.0 == self.lab_speed)
            .map(|r| (r.1, r.2 * r.1))
            .collect();
        let line = LinearForce::fit(&line_points)?;
        let nose = RoundNose {
            radius: self.radius,
        };
        // What the section adds to a plane-strain F_s at d: a (2c/A − 1/d).
        let lever = |d: f64| nose.offset_weight(d) - 1.0 / d;
        let t95 = {
            use statrs::distribution::{ContinuousCDF, StudentsT};
            StudentsT::new(0.0, 1.0, line.dof as f64)
                .map_err(|e| e.to_string())?
                .inverse_cdf(0.975)
        };
        // The measured trend read the same way: F_s = b + a 2c/A through the measured depths
        // (None with fewer than two depths): its slope is the measured offset a.
        let pts: Vec<(f64, f64)> = self
            .measured
            .iter()
            .map(|&(d, fs)| (nose.offset_weight(d), fs))
            .collect();
        let measured_offset = LinearForce::line(&pts).ok().map(|(_, a)| a);
        let mut rows = Vec::new();
        for &(d, measured) in &self.measured {
            let Some(plane) = at(self.lab_speed, d) else {
                notes.push(format!(
                    "no plane-strain run at {:.3} µm: that depth is left out",
                    d * 1e6
                ));
                continue;
            };
            rows.push(NoseRow {
                depth: d,
                measured,
                plane,
                section_gain: line.offset * lever(d),
                section_gain_95: t95 * line.offset_se * lever(d).abs(),
                other_speed: at(self.other_speed, d),
                measured_plane: measured_offset.map(|a| measured - a * lever(d)),
            });
        }
        Ok(NoseReport {
            radius: self.radius,
            lab_speed: self.lab_speed,
            other_speed: self.other_speed,
            offset: line.offset,
            offset_se: line.offset_se,
            offset_95: t95 * line.offset_se,
            slope: line.slope,
            line_runs: line_points.len(),
            measured_offset,
            rows,
            runs: done.len(),
            notes,
        })
    }
}

impl NoseReport {
    /// One sentence per measured depth and the offsets, for a report.
    pub fn sentence(&self) -> String {
        let mut out = format!(
            "plane-strain force per width against depth at {} m/s: {:.1} N/m (95 %: ± {:.1}) + \
             {:.1} MPa × depth (the ploughing offset and the shearing part, {} runs)",
            self.lab_speed,
            self.offset,
            self.offset_95,
            self.slope / 1e6,
            self.line_runs
        );
        if let Some(a) = self.measured_offset {
            out += &format!(
                "; the measured depth trend, read through the same strip model, has an offset of {a:.1} N/m"
            );
        }
        for r in &self.rows {
            out += &format!(
                ". At {:.2} µm: plane strain {:.1} MPa, with the round-nose section (R {:.2} mm) \
                 {:.1} ± {:.1} MPa ({:+.1} %)",
                r.depth * 1e6,
                r.plane / 1e6,
                self.radius * 1e3,
                (r.plane + r.section_gain) / 1e6,
                r.section_gain_95 / 1e6,
                100.0 * r.section_gain / r.plane
            );
            if let Some(o) = r.other_speed {
                out += &format!(
                    ", at {} m/s {:.1} MPa ({:+.1} %)",
                    self.other_speed,
                    o / 1e6,
                    100.0 * (o / r.plane - 1.0)
                );
            }
            out += &format!(", measured {:.1} MPa", r.measured / 1e6);
            if let Some(mp) = r.measured_plane {
                out += &format!(
                    " (its plane-strain equivalent by the measured trend {:.1} MPa)",
                    mp / 1e6
                );
            }
        }
        out
    }

    /// Written as JSON beside the runs.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, String> {
        let path = dir.join("nose-study.json");
        let text = serde_json::to_string_pretty(self).map_err(|e| e.to_string())?;
        crate::io::RunDir::write_atomic(&path, text.as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(path)
    }
}
