//! Force recordings: a measured (or earlier simulated) cutting and normal force history, read
//! from CSV for overlay on the simulated forces.
//!
//! Format: comma-separated, `#` comment lines, a header naming a time column (`time_s`,
//! `time_ms`, `time_us`) and force columns (`cutting_force_N` / `normal_force_N`, or `_mN`).
//! swarf's own `steps.csv` is such a file.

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

impl Recording {
    pub fn read(path: &Path) -> Result<Recording, String> {
        let file = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
        Self::parse(&text, &file)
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
            header
                .iter()
                .enumerate()
                .find_map(|(k, h)| column(h, q, u).map(|f| (k, f)))
                .ok_or_else(|| {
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
            if rec.time.last().is_some_and(|&last| time < last) {
                return Err(format!(
                    "{file}: line {line}: time {time} s goes backwards; a recording must be in time order"
                ));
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
}
