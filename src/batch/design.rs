//! What a sweep varies and the points it runs: a full grid of listed values, listed values
//! taken together (the n-th of each key in the n-th run), a list of points from a CSV file, or
//! a Latin hypercube over ranges (McKay, Beckman & Conover 1979).

use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use std::path::Path;

/// One `--vary KEY=...`: listed values (`5,7,10`; an array value in brackets, `[1, 2],[3, 4]`)
/// or a range for a Latin hypercube (`5:10`).
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    pub key: String,
    pub values: VaryValues,
}

#[derive(Debug, Clone, PartialEq)]
pub enum VaryValues {
    List(Vec<String>),
    Range { lo: f64, hi: f64 },
}

/// How the points are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignKind {
    /// Every combination of the listed values, the first `--vary` slowest.
    Grid,
    /// The listed values taken together: the n-th run takes the n-th value of every key
    /// (e.g. a depth of cut with the block deep enough for it).
    Zip,
    /// One point per row of a CSV file whose header names the keys.
    List(std::path::PathBuf),
    /// `n` points, each range cut into n equal strata and each stratum used once per key.
    Lhs { n: usize, seed: u64 },
}

impl DesignKind {
    /// From `--design grid | list FILE | lhs N` (`words` as given) and `--seed`.
    pub fn parse(words: &[String], seed: u64) -> Result<Self, String> {
        match words
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
            .as_slice()
        {
            [] | ["grid"] => Ok(DesignKind::Grid),
            ["zip"] => Ok(DesignKind::Zip),
            ["list", file] => Ok(DesignKind::List(file.into())),
            ["lhs", n] => {
                let n: usize = n.parse().map_err(|_| {
                    format!("--design lhs {n}: N must be a whole number from 2 to 10000")
                })?;
                if !(2..=10_000).contains(&n) {
                    return Err(format!("--design lhs {n}: N must be from 2 to 10000"));
                }
                Ok(DesignKind::Lhs { n, seed })
            }
            other => Err(format!(
                "--design {}: allowed are `grid`, `zip`, `list FILE` and `lhs N`",
                other.join(" ")
            )),
        }
    }

    /// In words, for `sweep.toml` and reports.
    pub fn describe(&self) -> String {
        match self {
            DesignKind::Grid => "grid".into(),
            DesignKind::Zip => "zip (the listed values taken together)".into(),
            DesignKind::List(f) => format!("list {}", f.display()),
            DesignKind::Lhs { n, seed } => format!("lhs {n} (seed {seed})"),
        }
    }
}

/// One run of a sweep: the values of the varied keys, as TOML value text.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub values: Vec<(String, String)>,
}

impl Point {
    /// The `--set KEY=VALUE` overrides of this point.
    pub fn overrides(&self) -> Vec<String> {
        self.values
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect()
    }
}

impl Vary {
    /// `KEY=V1,V2,...` or `KEY=LO:HI`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (key, rest) = text
            .split_once('=')
            .ok_or_else(|| format!("--vary {text}: expected KEY=V1,V2,... or KEY=LO:HI"))?;
        let key = key.trim().to_string();
        if key.is_empty() || !key.split('.').all(|p| !p.is_empty()) {
            return Err(format!(
                "--vary {text}: the key must be a scenario field such as material.cs.p"
            ));
        }
        let rest = rest.trim();
        if rest.is_empty() {
            return Err(format!("--vary {text}: no values"));
        }
        // A range is two numbers around one colon (a quoted string value is never a range).
        if let Some((lo, hi)) = rest.split_once(':') {
            if let (Ok(lo), Ok(hi)) = (lo.trim().parse::<f64>(), hi.trim().parse::<f64>()) {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(format!("--vary {text}: a range LO:HI needs finite LO < HI"));
                }
                return Ok(Vary {
                    key,
                    values: VaryValues::Range { lo, hi },
                });
            }
        }
        let values =
            split_outside(rest, |c| c == ',').map_err(|e| format!("--vary {text}: {e}"))?;
        if values.iter().any(String::is_empty) {
            return Err(format!("--vary {text}: an empty value in the list"));
        }
        Ok(Vary {
            key,
            values: VaryValues::List(values),
        })
    }
}

/// `text` split at the separators outside brackets and quotes, each part trimmed: with commas an
/// array such as `[28e-6, 3e-6, 20e-6]` is one value of a list; with whitespace (the
/// workbench's vary field) one `KEY=V1,V2` of several.
fn split_outside(text: &str, is_sep: impl Fn(char) -> bool) -> Result<Vec<String>, String> {
    let (mut out, mut cur) = (Vec::new(), String::new());
    let (mut depth, mut quote) = (0usize, None::<char>);
    for ch in text.chars() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(ch),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => {
                depth = depth
                    .checked_sub(1)
                    .ok_or_else(|| format!("a `{ch}` without its opening bracket"))?
            }
            (None, c) if depth == 0 && is_sep(c) => {
                out.push(cur.trim().to_string());
                cur.clear();
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    if depth > 0 || quote.is_some() {
        return Err("a bracket or quote is not closed".into());
    }
    out.push(cur.trim().to_string());
    Ok(out)
}

/// The conditions a comparison or a diagnosis runs over that its recording set does not know
/// (`--vary`, `--together`): every combination of the listed values, or the values taken
/// together.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VaryDesign {
    pub varies: Vec<Vary>,
    /// The n-th value of every key in the n-th run (`DesignKind::Zip`) instead of a grid.
    pub together: bool,
}

impl VaryDesign {
    /// From one line of `KEY=V1,V2` separated by spaces (the workbench's vary field; an array
    /// value in brackets may hold spaces) and the together switch.
    pub fn from_field(field: &str, together: bool) -> Result<Self, String> {
        let texts: Vec<String> = split_outside(field, char::is_whitespace)?
            .into_iter()
            .filter(|t| !t.is_empty())
            .collect();
        Self::parse(&texts, together)
    }

    /// From the `--vary` texts and `--together`.
    pub fn parse(texts: &[String], together: bool) -> Result<Self, String> {
        let varies = texts
            .iter()
            .map(|t| Vary::parse(t))
            .collect::<Result<Vec<_>, _>>()?;
        if together && varies.is_empty() {
            return Err("--together takes the --vary values together: give --vary".into());
        }
        Ok(VaryDesign { varies, together })
    }

    pub fn is_empty(&self) -> bool {
        self.varies.is_empty()
    }

    pub fn kind(&self) -> DesignKind {
        if self.together {
            DesignKind::Zip
        } else {
            DesignKind::Grid
        }
    }

    pub fn points(&self) -> Result<Vec<Point>, String> {
        points(&self.kind(), &self.varies)
    }

    /// In words, as a cache key and in reports: `KEY=values` each, and how they combine.
    pub fn describe(&self) -> String {
        let list: Vec<String> = self
            .varies
            .iter()
            .map(|v| format!("{}={:?}", v.key, v.values))
            .collect();
        if self.together {
            format!("{list:?} together")
        } else {
            format!("{list:?}")
        }
    }
}

/// The keys a design varies, in column order.
pub fn keys(kind: &DesignKind, varies: &[Vary]) -> Result<Vec<String>, String> {
    match kind {
        DesignKind::List(file) => Ok(read_list(file)?.0),
        _ => Ok(varies.iter().map(|v| v.key.clone()).collect()),
    }
}

/// The points of a design.
pub fn points(kind: &DesignKind, varies: &[Vary]) -> Result<Vec<Point>, String> {
    let mut seen = std::collections::HashSet::new();
    for v in varies {
        if !seen.insert(v.key.as_str()) {
            return Err(format!("--vary {}: the key is varied twice", v.key));
        }
    }
    match kind {
        DesignKind::Grid => grid(varies),
        DesignKind::Zip => zip(varies),
        DesignKind::List(file) => {
            if !varies.is_empty() {
                return Err(format!(
                    "--design list {}: the file names the keys and values; drop --vary",
                    file.display()
                ));
            }
            Ok(read_list(file)?.1)
        }
        DesignKind::Lhs { n, seed } => lhs(varies, *n, *seed),
    }
}

fn grid(varies: &[Vary]) -> Result<Vec<Point>, String> {
    if varies.is_empty() {
        return Err("a grid sweep needs at least one --vary KEY=V1,V2,...".into());
    }
    let mut points = vec![Point { values: Vec::new() }];
    for v in varies {
        let VaryValues::List(values) = &v.values else {
            return Err(format!(
                "--vary {}: a range LO:HI is for --design lhs N; a grid needs listed values",
                v.key
            ));
        };
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |x| {
                    let mut q = p.clone();
                    q.values.push((v.key.clone(), x.clone()));
                    q
                })
            })
            .collect();
    }
    if points.len() > 100_000 {
        return Err(format!(
            "the grid has {} points; at most 100000 (use --design lhs N)",
            points.len()
        ));
    }
    Ok(points)
}

fn zip(varies: &[Vary]) -> Result<Vec<Point>, String> {
    let mut columns: Vec<(String, Vec<String>)> = Vec::new();
    for v in varies {
        let VaryValues::List(values) = &v.values else {
            return Err(format!(
                "--vary {}: a range LO:HI is for --design lhs N; values taken together are listed",
                v.key
            ));
        };
        columns.push((v.key.clone(), values.clone()));
    }
    let Some((first, values)) = columns.first() else {
        return Err("values taken together need at least one --vary KEY=V1,V2,...".into());
    };
    let n = values.len();
    if let Some((k, other)) = columns.iter().find(|(_, l)| l.len() != n) {
        return Err(format!(
            "--vary {k}: {} value(s), but {first} has {n}; values taken together need as many for every key",
            other.len()
        ));
    }
    Ok(rows(&columns, n))
}

/// Point i takes the i-th value of every column.
fn rows(columns: &[(String, Vec<String>)], n: usize) -> Vec<Point> {
    (0..n)
        .map(|i| Point {
            values: columns
                .iter()
                .map(|(k, c)| (k.clone(), c[i].clone()))
                .collect(),
        })
        .collect()
}

fn lhs(varies: &[Vary], n: usize, seed: u64) -> Result<Vec<Point>, String> {
    if varies.is_empty() {
        return Err("a Latin hypercube needs at least one --vary KEY=LO:HI".into());
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let mut columns = Vec::new();
    for v in varies {
        let VaryValues::Range { lo, hi } = v.values else {
            return Err(format!(
                "--vary {}: --design lhs needs a range KEY=LO:HI, not a list",
                v.key
            ));
        };
        let mut strata: Vec<usize> = (0..n).collect();
        strata.shuffle(&mut rng);
        let col: Vec<String> = strata
            .iter()
            .map(|&k| {
                let u: f64 = rng.gen();
                format!("{:?}", lo + (k as f64 + u) / n as f64 * (hi - lo))
            })
            .collect();
        columns.push((v.key.clone(), col));
    }
    Ok(rows(&columns, n))
}

/// A CSV design: header = keys, one row per point, values as TOML text.
fn read_list(file: &Path) -> Result<(Vec<String>, Vec<Point>), String> {
    let name = file.display();
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(file)
        .map_err(|e| format!("--design list {name}: {e}"))?;
    let keys: Vec<String> = r
        .headers()
        .map_err(|e| format!("{name}: line 1: {e}"))?
        .iter()
        .map(str::to_string)
        .collect();
    if keys.is_empty() || keys.iter().any(String::is_empty) {
        return Err(format!(
            "{name}: line 1: the header must name every column's scenario key"
        ));
    }
    let mut points = Vec::new();
    for (k, row) in r.records().enumerate() {
        let row = row.map_err(|e| format!("{name}: line {}: {e}", k + 2))?;
        if row.iter().any(str::is_empty) {
            return Err(format!("{name}: line {}: an empty value", k + 2));
        }
        points.push(Point {
            values: keys
                .iter()
                .cloned()
                .zip(row.iter().map(str::to_string))
                .collect(),
        });
    }
    if points.is_empty() {
        return Err(format!(
            "{name}: no points (one row per run under the header)"
        ));
    }
    Ok((keys, points))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vary(t: &str) -> Vary {
        Vary::parse(t).unwrap()
    }

    #[test]
    fn a_grid_is_the_product_first_key_slowest() {
        let v = [vary("material.cs.p=5,7,10"), vary("material.cs.d=1,500")];
        let p = points(&DesignKind::Grid, &v).unwrap();
        assert_eq!(p.len(), 6);
        assert_eq!(p[0].overrides(), ["material.cs.p=5", "material.cs.d=1"]);
        assert_eq!(p[1].overrides(), ["material.cs.p=5", "material.cs.d=500"]);
        assert_eq!(p[5].overrides(), ["material.cs.p=10", "material.cs.d=500"]);
    }

    #[test]
    fn values_taken_together_pair_the_nth_of_each_key_arrays_kept_whole() {
        let v = [
            vary("kinematics.depth_of_cut=2e-7,1e-6"),
            vary("workpiece.size=[28e-6, 3e-6, 20e-6], [28e-6, 4e-6, 39e-6]"),
        ];
        let p = points(&DesignKind::Zip, &v).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(
            p[1].overrides(),
            [
                "kinematics.depth_of_cut=1e-6",
                "workpiece.size=[28e-6, 4e-6, 39e-6]"
            ]
        );
        // The same lists as a grid: every depth with every block.
        assert_eq!(points(&DesignKind::Grid, &v).unwrap().len(), 4);
        let e = points(&DesignKind::Zip, &[v[0].clone(), vary("a.b=1,2,3")]).unwrap_err();
        assert!(e.contains("3 value(s)") && e.contains("has 2"), "{e}");
        assert_eq!(
            vary("tool.name=\"a,b\",c").values,
            VaryValues::List(vec!["\"a,b\"".into(), "c".into()])
        );
        assert_eq!(
            DesignKind::parse(&["zip".into()], 0).unwrap(),
            DesignKind::Zip
        );
        let field =
            "kinematics.depth_of_cut=2e-7,1e-6  workpiece.size=[28e-6, 3e-6, 20e-6],[1, 2, 3]";
        let d = VaryDesign::from_field(field, true).unwrap();
        assert_eq!(d.varies.len(), 2, "{d:?}");
        assert_eq!(
            d.varies[1].values,
            VaryValues::List(vec!["[28e-6, 3e-6, 20e-6]".into(), "[1, 2, 3]".into()])
        );
        assert_eq!(d.points().unwrap().len(), 2);
    }

    #[test]
    fn a_latin_hypercube_uses_every_stratum_once_and_is_reproducible() {
        let v = [vary("a.b=0:1"), vary("c.d=10:20")];
        let kind = DesignKind::Lhs { n: 8, seed: 3 };
        let p = points(&kind, &v).unwrap();
        assert_eq!(p, points(&kind, &v).unwrap(), "same seed, same design");
        for (col, (lo, hi)) in [(0, (0.0, 1.0)), (1, (10.0, 20.0))] {
            let mut strata: Vec<usize> = p
                .iter()
                .map(|q| {
                    let x: f64 = q.values[col].1.parse().unwrap();
                    assert!((lo..hi).contains(&x), "{x}");
                    ((x - lo) / (hi - lo) * 8.0) as usize
                })
                .collect();
            strata.sort();
            assert_eq!(strata, (0..8).collect::<Vec<_>>());
        }
        assert_ne!(p, points(&DesignKind::Lhs { n: 8, seed: 4 }, &v).unwrap());
    }

    #[test]
    fn bad_designs_are_refused_with_the_flag_named() {
        for bad in [
            "material.cs.p",
            "=1,2",
            "a.b=",
            "a.b=1,,2",
            "a..b=1",
            "a.b=5:1",
            "a.b=[1, 2",
            "a.b=1],2",
        ] {
            assert!(Vary::parse(bad).is_err(), "{bad}");
        }
        let e = points(&DesignKind::Grid, &[vary("a.b=0:1")]).unwrap_err();
        assert!(e.contains("lhs"), "{e}");
        let e = points(&DesignKind::Lhs { n: 4, seed: 0 }, &[vary("a.b=1,2")]).unwrap_err();
        assert!(e.contains("LO:HI"), "{e}");
        let e = points(&DesignKind::Grid, &[vary("a.b=1"), vary("a.b=2")]).unwrap_err();
        assert!(e.contains("twice"), "{e}");
        for words in [&["lhs", "x"][..], &["lhs", "1"], &["cube"], &["list"]] {
            let w: Vec<String> = words.iter().map(|s| s.to_string()).collect();
            assert!(DesignKind::parse(&w, 0).is_err(), "{words:?}");
        }
    }

    #[test]
    fn a_list_file_gives_one_point_per_row_and_names_bad_lines() {
        let dir = crate::io::scratch_dir::ScratchDir::new("design");
        let f = dir.join("points.csv");
        std::fs::write(
            &f,
            "material.cs.p, kinematics.depth_of_cut\n5, 2e-6\n7, 1.5e-6\n",
        )
        .unwrap();
        let kind = DesignKind::List(f.clone());
        let p = points(&kind, &[]).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(
            p[1].overrides(),
            ["material.cs.p=7", "kinematics.depth_of_cut=1.5e-6"]
        );
        assert_eq!(
            keys(&kind, &[]).unwrap(),
            ["material.cs.p", "kinematics.depth_of_cut"]
        );
        std::fs::write(&f, "a.b,c.d\n1,2\n3\n").unwrap();
        let e = points(&kind, &[]).unwrap_err();
        assert!(e.contains("line 3"), "{e}");
    }
}
