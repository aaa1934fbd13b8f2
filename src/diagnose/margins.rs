//! How near the numbers that decided a verdict sit to their thresholds.
//!
//! A verdict is a chain of tests on one realisation of chaotic runs and one noisy recording: a
//! p-value just under its level, a refitted strength just outside its interval, a share of the
//! misfit just over one half. Such a verdict can flip when the same cuts are simulated again
//! with another rounding (docs/diagnosis.md: about a third of the benchmark's verdicts did
//! between 2026-12-22 and 2026-12-24). Each deciding number is kept here with its threshold,
//! and the report says which of them sit near it, so that a user knows which verdicts to
//! confirm (`--replicates 2`, or more cuts) before acting on them.

use serde::{Deserialize, Serialize};

/// A p-value within this factor of its level, either side, is near it (a factor of three is
/// about one unit of a score test's χ²₁ statistic at the levels used here). Chosen before the
/// benchmark was scored with it, not tuned on it; the benchmark reports how the verdicts it
/// flags fare against those it does not.
pub const P_FACTOR: f64 = 3.0;
/// A ratio (a refitted strength over its 95 % half-width, a share of the misfit over its
/// threshold) within this factor of its threshold, either side, is near it: a quarter of a
/// 95 % half-width is half a standard error. Chosen likewise.
pub const RATIO_FACTOR: f64 = 4.0 / 3.0;

/// What kind of number a margin is, which fixes what "near" means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// A p-value against a significance level: the decision is `value < threshold`.
    PValue,
    /// A positive number against a threshold of the same unit: the decision is
    /// `value > threshold` (or `<`, as the decision's text says).
    Ratio,
}

/// One deciding number, its threshold and whether it sits near it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Margin {
    /// What was decided, in words ("the best candidate, edge-radius, is significant").
    pub decision: String,
    pub kind: Kind,
    pub value: f64,
    pub threshold: f64,
    /// Whether the test passed (the decision's statement holds).
    pub passed: bool,
    pub near: bool,
}

impl Margin {
    /// `decision` holds where `p < level`.
    pub fn p_value(decision: impl Into<String>, p: f64, level: f64) -> Self {
        let near = p.is_finite() && p >= level / P_FACTOR && p <= level * P_FACTOR;
        Margin {
            decision: decision.into(),
            kind: Kind::PValue,
            value: p,
            threshold: level,
            passed: p < level,
            near,
        }
    }

    /// `decision` holds where `value > threshold` (both positive).
    pub fn above(decision: impl Into<String>, value: f64, threshold: f64) -> Self {
        let near = value.is_finite()
            && value >= threshold / RATIO_FACTOR
            && value <= threshold * RATIO_FACTOR;
        Margin {
            decision: decision.into(),
            kind: Kind::Ratio,
            value,
            threshold,
            passed: value > threshold,
            near,
        }
    }

    /// The margin as a person reads it: "p = 0.031 against 0.025 (failed)".
    pub fn describe(&self) -> String {
        let verdict = if self.passed {
            "holds"
        } else {
            "does not hold"
        };
        match self.kind {
            Kind::PValue => format!(
                "{}: p = {:.3} against {:.3} ({verdict})",
                self.decision, self.value, self.threshold
            ),
            Kind::Ratio => format!(
                "{}: {:.3} against {:.3} ({verdict})",
                self.decision, self.value, self.threshold
            ),
        }
    }
}

/// Whether any deciding number sits near its threshold.
pub fn any_near(margins: &[Margin]) -> bool {
    margins.iter().any(|m| m.near)
}

/// The report's sentence on the margins.
pub fn sentence(margins: &[Margin]) -> String {
    let near: Vec<String> = margins
        .iter()
        .filter(|m| m.near)
        .map(Margin::describe)
        .collect();
    if margins.is_empty() {
        "no deciding number recorded (a verdict.json written before swarf kept them, 2026-12-24, or a set on which no test could be made).".into()
    } else if near.is_empty() {
        format!(
            "none of the {} numbers that decided this verdict sits near its threshold \
             (p-values within a factor {P_FACTOR} of their level, ratios within a factor \
             {RATIO_FACTOR:.2}).",
            margins.len()
        )
    } else {
        format!(
            "this verdict could flip on another realisation of the runs: {}. Confirm it with \
             `--replicates 2` (twice the runs) or more cuts before acting on it.",
            near.join("; ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_p_value_is_near_its_level_within_the_factor_either_side() {
        let level = 0.025;
        assert!(Margin::p_value("x", 0.01, level).near);
        assert!(Margin::p_value("x", 0.07, level).near);
        assert!(!Margin::p_value("x", 0.005, level).near);
        assert!(!Margin::p_value("x", 0.2, level).near);
        assert!(Margin::p_value("x", 0.01, level).passed);
        assert!(!Margin::p_value("x", 0.03, level).passed);
        assert!(!Margin::p_value("x", f64::NAN, level).near);
    }

    #[test]
    fn a_ratio_is_near_its_threshold_within_the_factor() {
        assert!(Margin::above("x", 1.2, 1.0).near);
        assert!(Margin::above("x", 0.8, 1.0).near);
        assert!(!Margin::above("x", 1.5, 1.0).near);
        assert!(!Margin::above("x", 0.5, 0.9).near);
        assert!(Margin::above("x", 1.2, 1.0).passed);
        assert!(!Margin::above("x", 0.8, 1.0).passed);
    }

    #[test]
    fn the_sentence_names_only_the_near_ones() {
        let m = vec![
            Margin::p_value("the best candidate, a, is significant", 0.02, 0.025),
            Margin::above("its refit bears it out", 3.0, 1.0),
        ];
        let s = sentence(&m);
        assert!(s.contains("could flip"), "{s}");
        assert!(s.contains("the best candidate, a"), "{s}");
        assert!(!s.contains("bears it out"), "{s}");
        let far = vec![Margin::above("its refit bears it out", 3.0, 1.0)];
        assert!(
            sentence(&far).starts_with("none of the 1"),
            "{}",
            sentence(&far)
        );
    }
}
