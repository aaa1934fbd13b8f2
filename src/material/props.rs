//! Temperature-dependent material properties.

use crate::scenario::Property;

pub struct Props;

/// Properties are evaluated at temperatures clamped to this range (K), so that a
/// fitted formula is never extrapolated into nonsense (negative conductivity).
pub const T_MIN: f64 = 1.0;
pub const T_MAX: f64 = 1700.0;

impl Props {
    /// Value of a property at temperature `t` (K).
    /// The same property with every value multiplied by `f` (each form is linear in its
    /// coefficients).
    pub fn scaled(p: &Property, f: f64) -> Property {
        match p {
            Property::Constant { value } => Property::Constant { value: value * f },
            Property::ExpDecay { a, b, c } => Property::ExpDecay {
                a: a * f,
                b: b * f,
                c: *c,
            },
            Property::Power { a, b, offset } => Property::Power {
                a: a * f,
                b: *b,
                offset: *offset,
            },
            Property::Logarithmic { a, b, offset } => Property::Logarithmic {
                a: a * f,
                b: b * f,
                offset: *offset,
            },
            Property::Table { points } => Property::Table {
                points: points.iter().map(|q| [q[0], q[1] * f]).collect(),
            },
        }
    }

    pub fn eval(p: &Property, t: f64) -> f64 {
        let t = t.clamp(T_MIN, T_MAX);
        match p {
            Property::Constant { value } => *value,
            Property::ExpDecay { a, b, c } => a - b * t * (-c / t).exp(),
            Property::Power { a, b, offset } => a * (t + offset).powf(*b),
            Property::Logarithmic { a, b, offset } => a * (t + offset).ln() + b,
            Property::Table { points } => table(points, t),
        }
    }
}

fn table(points: &[[f64; 2]], t: f64) -> f64 {
    match points {
        [] => f64::NAN,
        [only] => only[1],
        _ => {
            if t <= points[0][0] {
                return points[0][1];
            }
            for w in points.windows(2) {
                if t <= w[1][0] {
                    let s = (t - w[0][0]) / (w[1][0] - w[0][0]);
                    return w[0][1] + s * (w[1][1] - w[0][1]);
                }
            }
            points[points.len() - 1][1]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silicon_formulas_match_seed_001_table_2() {
        let e = Property::ExpDecay {
            a: 129.09e9,
            b: 0.01413e9,
            c: 709.0,
        };
        let t: f64 = 300.0;
        let expect = 129.09e9 - 0.01413e9 * t * (-709.0 / t).exp();
        assert!((Props::eval(&e, t) - expect).abs() < 1.0);
        let cp = Property::Power {
            a: 498.243,
            b: 0.0978,
            offset: 273.0,
        };
        assert!((Props::eval(&cp, 300.0) - 498.243 * 573f64.powf(0.0978)).abs() < 1e-9);
        let k = Property::Logarithmic {
            a: -32.98,
            b: 251.62,
            offset: 273.0,
        };
        assert!((Props::eval(&k, 300.0) - (-32.98 * 573f64.ln() + 251.62)).abs() < 1e-9);
    }

    #[test]
    fn table_interpolates_and_clamps() {
        let p = Property::Table {
            points: vec![[300.0, 1.0], [500.0, 3.0]],
        };
        assert_eq!(Props::eval(&p, 400.0), 2.0);
        assert_eq!(Props::eval(&p, 100.0), 1.0);
        assert_eq!(Props::eval(&p, 900.0), 3.0);
    }
}
