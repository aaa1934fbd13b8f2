//! Force recordings: a measured (or earlier simulated) cutting and normal force history, read
//! from CSV for overlay on the simulated forces.
//!
//! Format: comma-separated, `#` comment lines, a header naming a time column (`time_s`,
//! `time_ms`, `time_us`) and force columns (`cutting_force_N` / `normal_force_N`, or `_mN`).
//! swarf's own `steps.csv` is such a file.

pub mod chain;
pub mod reduce;
pub mod set;
pub mod signal;

use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub name: String,
    /// Time (s).
    pub time: Vec<f64>,
    /// Cutting force (N).
    pub cutting: Vec<f64>,
    /// Normal force (N).
    pub normal: Vec<f64>,
}

/// A column's SI factor from the unit suffix of its name, when it names `quantity`.
fn column(name: &str, quantity: &[&str], units: &[(&str, f64)]) -> Option<f64> {
    let n = name.trim().to_ascii_lowercase();
    for q in quantity {
        for (u, f) in units {
            if n == format!("{q}_{}", u.to_ascii_lowercase()) {
                return Some(*f);
            }
        }
    }
    None
}

/// Largest recording file read (B): a day of 4 channels at 10 kHz in text is about 100 MB.
pub const MAX_RECORDING_BYTES: u64 = 256 * 1024 * 1024;

impl Recording {
    pub fn read(path: &Path) -> Result<Recording, String> {
        let file = path.display().to_string();
        let size = std::fs::metadata(path)
            .map_err(|e| format!("{file}: cannot read: {e}"))?
            .len();
        if size > MAX_RECORDING_BYTES {
            return Err(format!(
                "{file}: {:.1} MB is larger than the {} MB a recording may be; cut it to the cuts you compare (or decimate it) first",
                size as f64 / 1e6,
                MAX_RECORDING_BYTES / (1024 * 1024)
            ));
        }
        let text = crate::io::read_text(path)?;
        Self::parse(&text, &file)
    }

    /// At most about `max_points` points per channel for a plot: each bucket of samples gives
    /// its minimum and maximum in time order, so peaks stay visible. Returns (time, cutting,
    /// normal).
    pub fn decimated(&self, max_points: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.time.len();
        let buckets = (max_points / 2).max(1);
        if n <= max_points.max(2) {
            return (self.time.clone(), self.cutting.clone(), self.normal.clone());
        }
        let per = n.div_ceil(buckets);
        let mut out = (Vec::new(), Vec::new(), Vec::new());
        for start in (0..n).step_by(per) {
            let end = (start + per).min(n);
            // The extremes of the larger channel set the two samples kept from the bucket.
            let range = start..end;
            let lo = range
                .clone()
                .min_by(|&a, &b| self.cutting[a].total_cmp(&self.cutting[b]))
                .unwrap();
            let hi = range
                .max_by(|&a, &b| self.cutting[a].total_cmp(&self.cutting[b]))
                .unwrap();
            let (a, b) = (lo.min(hi), lo.max(hi));
            for k in if a == b { vec![a] } else { vec![a, b] } {
                out.0.push(self.time[k]);
                out.1.push(self.cutting[k]);
                out.2.push(self.normal[k]);
            }
        }
        out
    }

    /// The recording thinned to about `max_points` points for the screen (see [`decimated`]).
    ///
    /// [`decimated`]: Recording::decimated
    pub fn for_display(&self, max_points: usize) -> Recording {
        let (time, cutting, normal) = self.decimated(max_points);
        Recording {
            name: self.name.clone(),
            time,
            cutting,
            normal,
        }
    }

    pub fn parse(text: &str, file: &str) -> Result<Recording, String> {
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = rdr
            .headers()
            .map_err(|e| format!("{file}: cannot read the header: {e}"))?
            .clone();
        let time_units = [("s", 1.0), ("ms", 1e-3), ("us", 1e-6)];
        let force_units = [("N", 1.0), ("mN", 1e-3)];
        let find = |q: &[&str], u: &[(&str, f64)], what: &str| {
            let found: Vec<(usize, f64)> = header
                .iter()
                .enumerate()
                .filter_map(|(k, h)| column(h, q, u).map(|f| (k, f)))
                .collect();
            if found.len() > 1 {
                return Err(format!(
                    "{file}: {} columns hold the {what} ({}); keep one, or rename the others",
                    found.len(),
                    found
                        .iter()
                        .map(|(k, _)| format!("`{}`", &header[*k]))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            found.first().copied().ok_or_else(|| {
                format!(
                    "{file}: no {what} column; expected one of {} in the header (found: {})",
                    q.iter()
                        .flat_map(|q| u.iter().map(move |(u, _)| format!("{q}_{u}")))
                        .collect::<Vec<_>>()
                        .join(", "),
                    header.iter().collect::<Vec<_>>().join(", ")
                )
            })
        };
        let t = find(&["time"], &time_units, "time")?;
        let fc = find(&["cutting_force"], &force_units, "cutting force")?;
        let fnn = find(&["normal_force"], &force_units, "normal force")?;
        let mut rec = Recording {
            name: Path::new(file)
                .file_name()
                .map_or(file.to_string(), |n| n.to_string_lossy().into_owned()),
            time: Vec::new(),
            cutting: Vec::new(),
            normal: Vec::new(),
        };
        for (row, r) in rdr.records().enumerate() {
            let r = r.map_err(|e| format!("{file}: {e}"))?;
            let line = r.position().map_or(row as u64 + 2, |p| p.line());
            let get = |(k, f): (usize, f64), name: &str| -> Result<f64, String> {
                let s = r.get(k).unwrap_or("");
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .map(|v| v * f)
                    .ok_or_else(|| {
                        format!("{file}: line {line}: `{name}` = `{s}` is not a finite number")
                    })
            };
            let time = get(t, &header[t.0])?;
            if time < 0.0 {
                return Err(format!(
                    "{file}: line {line}: time {time} s is negative; shift the recording so that it starts at 0 s (the tool's first contact in swarf's time)"
                ));
            }
            if let Some(&last) = rec.time.last() {
                if time < last {
                    return Err(format!(
                        "{file}: line {line}: time {time} s goes backwards; a recording must be in time order"
                    ));
                }
                if time == last {
                    return Err(format!(
                        "{file}: line {line}: time {time} s repeats the line before; each sample needs its own time (a duplicated row, or too few digits in the time column)"
                    ));
                }
            }
            rec.time.push(time);
            rec.cutting.push(get(fc, &header[fc.0])?);
            rec.normal.push(get(fnn, &header[fnn.0])?);
        }
        if rec.time.is_empty() {
            return Err(format!("{file}: no data rows"));
        }
        Ok(rec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_units_and_refuses_bad_rows() {
        let r = Recording::parse(
            "# a test\ntime_ms,cutting_force_mN,normal_force_N\n0,1,0.5\n1.5,2,0.25\n",
            "rec.csv",
        )
        .unwrap();
        assert_eq!(r.time, vec![0.0, 1.5e-3]);
        assert_eq!(r.cutting, vec![1e-3, 2e-3]);
        assert_eq!(r.normal, vec![0.5, 0.25]);
        let e = Recording::parse("time_s,cutting_force_N\n0,1\n", "a.csv").unwrap_err();
        assert!(e.contains("a.csv") && e.contains("normal_force_N"), "{e}");
        let e = Recording::parse(
            "time_s,cutting_force_N,normal_force_N\n0,1,1\n1,x,1\n",
            "b.csv",
        )
        .unwrap_err();
        assert!(e.contains("line 3") && e.contains("cutting_force_N"), "{e}");
        let e = Recording::parse(
            "time_s,cutting_force_N,normal_force_N\n1,1,1\n0,1,1\n",
            "c.csv",
        )
        .unwrap_err();
        assert!(e.contains("backwards"), "{e}");
    }

    #[test]
    fn repeated_or_negative_times_and_duplicate_columns_are_refused() {
        let head = "time_s,cutting_force_N,normal_force_N\n";
        let e = Recording::parse(&format!("{head}0,1,1\n0,2,2\n"), "d.csv").unwrap_err();
        assert!(e.contains("line 3") && e.contains("repeats"), "{e}");
        let e = Recording::parse(&format!("{head}-1,1,1\n0,2,2\n"), "n.csv").unwrap_err();
        assert!(e.contains("line 2") && e.contains("negative"), "{e}");
        let e = Recording::parse(
            "time_s,cutting_force_N,cutting_force_mN,normal_force_N\n0,1,1,1\n",
            "two.csv",
        )
        .unwrap_err();
        assert!(
            e.contains("two.csv")
                && e.contains("`cutting_force_N`")
                && e.contains("`cutting_force_mN`"),
            "{e}"
        );
    }

    #[test]
    fn a_long_recording_is_decimated_for_display_keeping_its_peaks() {
        let n = 1_000_000;
        let r = Recording {
            name: "long".into(),
            time: (0..n).map(|k| k as f64 * 1e-6).collect(),
            cutting: (0..n)
                .map(|k| {
                    if k == 123_457 {
                        9.0
                    } else {
                        (k as f64 * 1e-3).sin()
                    }
                })
                .collect(),
            normal: vec![0.0; n],
        };
        let (t, c, f) = r.decimated(2000);
        assert!(t.len() <= 2002 && t.len() > 1000, "{}", t.len());
        assert_eq!((c.len(), f.len()), (t.len(), t.len()));
        assert!(t.windows(2).all(|w| w[1] > w[0]));
        assert!(c.contains(&9.0), "the spike survives");
        let short = Recording {
            name: "s".into(),
            time: vec![0.0, 1.0],
            cutting: vec![1.0, 2.0],
            normal: vec![0.0; 2],
        };
        assert_eq!(short.decimated(2000).0, vec![0.0, 1.0]);
    }
}
