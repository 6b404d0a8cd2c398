//! Chi-square quantiles, for the consistency bounds of NIS and NEES.

use crate::{KalmanError, Result};

/// `log Γ(a)` for `a` a positive multiple of ½ (all that chi-square needs), exactly by
/// the recursion `Γ(a) = (a − 1) Γ(a − 1)` from `Γ(1) = 1` or `Γ(½) = √π`.
fn ln_gamma_half(a: f64) -> f64 {
    let mut x = a;
    let mut acc = 0.0;
    while x > 1.0 {
        x -= 1.0;
        acc += x.ln();
    }
    if x == 0.5 { acc + 0.5 * std::f64::consts::PI.ln() } else { acc }
}

/// The regularised lower incomplete gamma function `P(a, x)`: the series
/// `e^{−x} x^a / Γ(a + 1) Σ xᵏ / ((a + 1)⋯(a + k))` below `x = a + 1`, and `1 − Q(a, x)`
/// with `Q` by its continued fraction (modified Lentz) above; to about `10⁻¹⁴`.
fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let front = (-x + a * x.ln() - ln_gamma_half(a)).exp();
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        sum * front
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -f64::from(i) * (f64::from(i) - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        1.0 - front * h
    }
}

/// The `p`-quantile of the chi-square distribution with `dof` degrees of freedom: the
/// bound a consistent filter's NIS (`dof` = measurement size) or NEES (`dof` = state
/// size, or the sum over `N` runs with `N·dof`) stays below with probability `p`. The
/// `x` with
///
/// $$ P\big(\tfrac d2, \tfrac x2\big) = \frac{1}{\Gamma(d/2)} \int_0^{x/2} t^{d/2 - 1} e^{-t}\, dt = p , $$
///
/// found by bisection on the regularised incomplete gamma function `P`, to a relative
/// `10⁻¹²` (a test checks tabulated values).
///
/// ```
/// use vesta_kalman::chi_square_quantile;
/// // a 2-D measurement's NIS stays below 5.991 95 % of the time (−2 log 0.05 exactly)
/// assert!((chi_square_quantile(2, 0.95).unwrap() + 2.0 * 0.05f64.ln()).abs() < 1e-10);
/// ```
///
/// # Errors
/// [`KalmanError::InvalidParameter`] for `dof = 0` or `p` outside `(0, 1)`.
pub fn chi_square_quantile(dof: usize, p: f64) -> Result<f64> {
    if dof == 0 {
        return Err(KalmanError::InvalidParameter { what: "degrees of freedom", value: 0.0 });
    }
    if !(p > 0.0 && p < 1.0) {
        return Err(KalmanError::InvalidParameter { what: "probability p", value: p });
    }
    let a = dof as f64 / 2.0;
    let cdf = |x: f64| gamma_p(a, x / 2.0);
    let (mut lo, mut hi) = (0.0, dof as f64 + 10.0);
    while cdf(hi) < p {
        lo = hi;
        hi *= 2.0;
    }
    // 200 halvings take any bracket below one ulp
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tabulated_chi_square_quantiles() {
        // (d, p, χ²) from the standard tables, to their printed digits
        for (d, p, q) in [
            (1, 0.95, 3.8415),
            (1, 0.975, 5.0239),
            (1, 0.025, 0.000_982_1),
            (2, 0.025, 0.050_636),
            (2, 0.975, 7.3778),
            (3, 0.95, 7.8147),
            (4, 0.025, 0.484_42),
            (4, 0.975, 11.1433),
            (10, 0.99, 23.2093),
            (40, 0.975, 59.3417),
            (200, 0.025, 162.728),
        ] {
            let got = chi_square_quantile(d, p).unwrap();
            assert!((got - q).abs() <= 1e-4 * q, "χ²({d}, {p}) = {got}, tables {q}");
        }
        // for two degrees of freedom the CDF is 1 − e^{−x/2}: the quantile is −2 log(1 − p)
        for p in [0.01f64, 0.3, 0.9, 0.999] {
            let exact = -2.0 * (-p).ln_1p();
            assert!((chi_square_quantile(2, p).unwrap() - exact).abs() <= 1e-11 * exact);
        }
        assert!(chi_square_quantile(0, 0.5).is_err());
        for p in [0.0, 1.0, f64::NAN, -0.1] {
            assert!(chi_square_quantile(3, p).is_err());
        }
    }
}
