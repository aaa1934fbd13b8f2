//! How often the benchmark's verdicts hold (`swarf diagnose bench --realisations N`): the
//! same cases diagnosed again on other realisations of their truths (another sample of the
//! same physics: the tool's start moved, `synth::Plan::realisation`) and other draws of their
//! chains' noise, each case's verdict compared across the realisations, and the scores pooled
//! over all of them with exact (Clopper–Pearson) 95 % intervals.

use super::{summary, Kind, Scored, Summary};
use statrs::distribution::{Beta, ContinuousCDF};
use std::path::Path;

/// One case across the realisations.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CaseStability {
    pub case: String,
    pub kind: Kind,
    /// Per realisation: the verdict (its kind and the names it gives).
    pub verdicts: Vec<String>,
    pub right: Vec<bool>,
    /// Per realisation: whether a deciding number sat near its threshold (`margins`).
    pub near: Vec<bool>,
    /// The same verdict in every realisation.
    pub same: bool,
}

/// The verdicts across the realisations, and the scores per realisation and pooled.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Stability {
    pub realisations: usize,
    pub cases: Vec<CaseStability>,
    /// Cases with the same verdict in every realisation.
    pub same: usize,
    /// Cases whose first verdict had no deciding number near its threshold ("firm"), and how
    /// many of them kept it in every realisation; the same for those near one. What the
    /// report's "How firm" line is worth.
    pub firm_first: usize,
    pub firm_first_same: usize,
    pub near_first: usize,
    pub near_first_same: usize,
    pub per_realisation: Vec<Summary>,
    pub pooled: Summary,
}

/// Compare every case across the realisations (`by[r]` the scores of realisation r, the cases
/// in one order in each).
pub fn stability(by: &[Vec<Scored>]) -> Result<Stability, String> {
    let first = by.first().ok_or("no realisation to compare")?;
    let names = |s: &[Scored]| s.iter().map(|c| c.case.clone()).collect::<Vec<_>>();
    let first_names = names(first);
    for (r, s) in by.iter().enumerate() {
        if names(s) != first_names {
            return Err(format!(
                "realisation {r} holds other cases than the first: {:?} against {first_names:?}",
                names(s)
            ));
        }
    }
    let cases: Vec<CaseStability> = (0..first.len())
        .map(|i| {
            let verdicts: Vec<String> = by.iter().map(|s| s[i].verdict_label()).collect();
            CaseStability {
                case: first[i].case.clone(),
                kind: first[i].kind,
                same: verdicts.iter().all(|v| v == &verdicts[0]),
                verdicts,
                right: by.iter().map(|s| s[i].right).collect(),
                near: by.iter().map(|s| s[i].near_threshold).collect(),
            }
        })
        .collect();
    // A failed first diagnosis has no verdict to be firm or near.
    let judged: Vec<&CaseStability> = cases.iter().filter(|c| c.verdicts[0] != "failed").collect();
    let (near, firm): (Vec<&CaseStability>, Vec<&CaseStability>) =
        judged.iter().partition(|c| c.near[0]);
    Ok(Stability {
        realisations: by.len(),
        same: cases.iter().filter(|c| c.same).count(),
        firm_first: firm.len(),
        firm_first_same: firm.iter().filter(|c| c.same).count(),
        near_first: near.len(),
        near_first_same: near.iter().filter(|c| c.same).count(),
        per_realisation: by.iter().map(|s| summary(s)).collect(),
        pooled: summary(&by.concat()),
        cases,
    })
}

/// The exact (Clopper–Pearson) 95 % interval of a proportion of `k` in `n`.
pub fn clopper_pearson(k: usize, n: usize) -> Option<(f64, f64)> {
    if n == 0 || k > n {
        return None;
    }
    let (k, n) = (k as f64, n as f64);
    let lower = if k == 0.0 {
        0.0
    } else {
        Beta::new(k, n - k + 1.0).ok()?.inverse_cdf(0.025)
    };
    let upper = if k == n {
        1.0
    } else {
        Beta::new(k + 1.0, n - k).ok()?.inverse_cdf(0.975)
    };
    Some((lower, upper))
}

/// "k/n (p %, 95 %: a–b %)", or "-" with nothing to count.
fn rate(k: usize, n: usize) -> String {
    match clopper_pearson(k, n) {
        None => "-".into(),
        Some((lo, hi)) => format!(
            "{k}/{n} ({:.0} %; 95 %: {:.0}–{:.0} %)",
            100.0 * k as f64 / n as f64,
            100.0 * lo,
            100.0 * hi
        ),
    }
}

/// `OUT/stability.json` and `OUT/stability.md`.
pub fn write(out: &Path, by: &[Vec<Scored>]) -> Result<(), String> {
    let st = stability(by)?;
    let json = serde_json::to_string_pretty(&st).map_err(|e| e.to_string())?;
    crate::io::RunDir::write_atomic(&out.join("stability.json"), json.as_bytes())
        .map_err(|e| format!("{}: {e}", out.display()))?;
    let p = &st.pooled;
    let mut md = format!(
        "# swarf diagnose bench: how often the verdicts hold\n\n{} realisations of each case \
         (the first is the benchmark as scored, `bench.md`; the others in `realisation-R/`): \
         each another sample of the same truth (the tool's start moved by {:e} of the gap per \
         realisation) and another draw of the chain's noise.\n\n\
         | | value |\n|---|---|\n\
         | cases with the same verdict in every realisation | {} |\n\
         | of those firm in the first realisation (no deciding number near its threshold) | {} |\n\
         | of those near a threshold in the first realisation | {} |\n\n\
         Pooled over the realisations ({} diagnoses; the intervals are exact binomial ones, but \
         the realisations of one case are not independent cases):\n\n\
         | score | pooled | goal |\n|---|---|---|\n\
         | detection (planted cases) | {} | - |\n\
         | false alarms (nulls) | {} | ≤ 5 % |\n\
         | top-1 (single planted mechanism) | {} | ≥ 90 % |\n\
         | right as the issue counts it | {} | - |\n\
         | median held-out error after / before (planted) | {} | ≤ 0.5 |\n\n",
        st.realisations,
        crate::diagnose::synth::REALISATION_SHIFT,
        rate(st.same, st.cases.len()),
        rate(st.firm_first_same, st.firm_first),
        rate(st.near_first_same, st.near_first),
        p.cases,
        rate(p.detected, p.planted),
        rate(p.false_alarms, p.nulls),
        rate(p.top1, p.single),
        rate(p.right, p.cases),
        p.median_held_out_ratio
            .map_or("-".into(), |r| format!("{r:.2}")),
    );
    md += "| realisation | detection | false alarms | top-1 | right | median held-out after / before |\n|---|---|---|---|---|---|\n";
    for (r, s) in st.per_realisation.iter().enumerate() {
        md += &format!(
            "| {r} | {}/{} | {}/{} | {}/{} | {}/{} | {} |\n",
            s.detected,
            s.planted,
            s.false_alarms,
            s.nulls,
            s.top1,
            s.single,
            s.right,
            s.cases,
            s.median_held_out_ratio
                .map_or("-".into(), |r| format!("{r:.2}"))
        );
    }
    md += "\n| case | kind | verdict per realisation | right | near a threshold | the same |\n|---|---|---|---|---|---|\n";
    let yes = |b: &bool| if *b { "yes" } else { "no" };
    for c in &st.cases {
        md += &format!(
            "| {} | {:?} | {} | {} | {} | {} |\n",
            c.case,
            c.kind,
            c.verdicts.join(" / "),
            c.right.iter().map(yes).collect::<Vec<_>>().join(" / "),
            c.near
                .iter()
                .map(|n| if *n { "near" } else { "-" })
                .collect::<Vec<_>>()
                .join(" / "),
            yes(&c.same)
        );
    }
    crate::io::RunDir::write_atomic(&out.join("stability.md"), md.as_bytes())
        .map_err(|e| format!("{}: {e}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scored(case: &str, kind: Kind, verdict: &[&str], right: bool, near: bool) -> Scored {
        Scored {
            case: case.into(),
            kind,
            planted: Vec::new(),
            strength: String::new(),
            confounder: String::new(),
            verdict: verdict.iter().map(|s| s.to_string()).collect(),
            verdict_kind: if verdict == ["nothing-missing"] {
                "nothing-missing".into()
            } else {
                "explained".into()
            },
            detected: verdict != ["nothing-missing"],
            right,
            top1: right && kind == Kind::Planted,
            recovery: None,
            planted_over_detectable: None,
            held_out_before: None,
            held_out_after: None,
            near_threshold: near,
            runs: 1,
            seconds: 1.0,
            error: None,
        }
    }

    /// A verdict that changes its name (not only its kind) counts as not the same; firm and
    /// near are taken from the first realisation; the pooled scores add the realisations up.
    #[test]
    fn a_verdict_holds_only_where_every_realisation_gives_it() {
        let first = vec![
            scored("null", Kind::Null, &["nothing-missing"], true, false),
            scored("a", Kind::Planted, &["edge-radius"], true, true),
            scored("b", Kind::Planted, &["friction"], false, false),
        ];
        let second = vec![
            scored("null", Kind::Null, &["nothing-missing"], true, true),
            scored("a", Kind::Planted, &["strain-hardening"], false, false),
            scored("b", Kind::Planted, &["friction"], false, false),
        ];
        let st = stability(&[first.clone(), second]).unwrap();
        assert_eq!(st.same, 2);
        assert_eq!(
            (
                st.firm_first,
                st.firm_first_same,
                st.near_first,
                st.near_first_same
            ),
            (2, 2, 1, 0)
        );
        assert_eq!(
            st.cases[1].verdicts,
            ["explained (edge-radius)", "explained (strain-hardening)"]
        );
        assert_eq!(
            (
                st.pooled.cases,
                st.pooled.nulls,
                st.pooled.top1,
                st.pooled.single
            ),
            (6, 2, 1, 4)
        );
        assert_eq!(st.per_realisation.len(), 2);
        // Other cases in one realisation are refused, not compared.
        assert!(stability(&[first.clone(), first[..2].to_vec()]).is_err());
    }

    /// The exact interval against tabulated values (0 of 12: 0–26.5 %; 5 of 10: 18.7–81.3 %).
    #[test]
    fn the_exact_interval_matches_its_tables() {
        let (lo, hi) = clopper_pearson(0, 12).unwrap();
        assert_eq!(lo, 0.0);
        assert!((hi - 0.2646).abs() < 5e-4, "{hi}");
        let (lo, hi) = clopper_pearson(5, 10).unwrap();
        assert!(
            (lo - 0.1871).abs() < 5e-4 && (hi - 0.8129).abs() < 5e-4,
            "{lo} {hi}"
        );
        assert_eq!(clopper_pearson(3, 0), None);
    }
}
