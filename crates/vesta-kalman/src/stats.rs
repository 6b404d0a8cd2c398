//! Chi-square quantiles, for the consistency bounds of NIS and NEES.

use crate::{KalmanError, Result};

/// The most degrees of freedom [`chi_square_quantile`] takes, `10⁶` (a NEES summed over
/// many runs stays far below).
pub const MAX_CHI_SQUARE_DOF: usize = 1_000_000;

/// `log Γ(a)` for `a` a positive multiple of ½ (all that chi-square needs): up to
/// `a = 32` exactly by the recursion `Γ(a) = (a − 1) Γ(a − 1)` from `Γ(1) = 1` or
/// `Γ(½) = √π`; above, by Stirling's series to the `a⁻⁷` term, whose error is below
/// `1/(1188 a⁹) < 10⁻¹⁶`, so that the cost does not grow with `a`.
fn ln_gamma_half(a: f64) -> f64 {
    if a > 32.0 {
        let (inv, inv2) = (1.0 / a, 1.0 / (a * a));
        let series = inv * (1.0 / 12.0 - inv2 * (1.0 / 360.0 - inv2 * (1.0 / 1260.0 - inv2 / 1680.0)));
        return (a - 0.5) * a.ln() - a + 0.5 * (2.0 * std::f64::consts::PI).ln() + series;
    }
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
/// The bracket is found by doubling (or, for a quantile near 0, by steps of `1/16`) and
/// then halved in the logarithm, so that quantiles of tiny `p` (`10⁻⁴⁰` with one degree
/// of freedom is about `1.6·10⁻⁸⁰`) keep their relative accuracy.
///
/// # Errors
/// [`KalmanError::InvalidParameter`] for `dof = 0` or above [`MAX_CHI_SQUARE_DOF`] (the
/// series behind `P` need `O(√dof)` terms), or `p` outside `(0, 1)`.
pub fn chi_square_quantile(dof: usize, p: f64) -> Result<f64> {
    if dof == 0 || dof > MAX_CHI_SQUARE_DOF {
        return Err(KalmanError::InvalidParameter { what: "degrees of freedom", value: dof as f64 });
    }
    if !(p > 0.0 && p < 1.0) {
        return Err(KalmanError::InvalidParameter { what: "probability p", value: p });
    }
    let a = dof as f64 / 2.0;
    let cdf = |x: f64| gamma_p(a, x / 2.0);
    let (mut lo, mut hi) = (dof as f64 + 10.0, dof as f64 + 10.0);
    if cdf(hi) < p {
        // P(a, ·) reaches 1.0 in f64 well before x overflows, and p < 1
        while cdf(hi) < p {
            lo = hi;
            hi *= 2.0;
        }
    } else {
        // down in steps of 1/16 until below the quantile, or to 0 (a quantile that
        // underflows: ~70 steps reach 1e-80, 270 the smallest subnormal)
        while lo > 0.0 && cdf(lo) >= p {
            hi = lo;
            lo /= 16.0;
        }
    }
    // halving: the geometric mean while the bracket is away from 0, so that each step
    // halves its logarithm; 200 steps take any bracket below the tolerance
    for _ in 0..200 {
        let mid = if lo > 0.0 { lo.sqrt() * hi.sqrt() } else { 0.5 * (lo + hi) };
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
        assert!(chi_square_quantile(MAX_CHI_SQUARE_DOF + 1, 0.5).is_err());
        assert!(chi_square_quantile(usize::MAX, 0.5).is_err());
        for p in [0.0, 1.0, f64::NAN, -0.1] {
            assert!(chi_square_quantile(3, p).is_err());
        }
    }

    /// For `dof = 2k` the upper tail has a closed form, `Q = e^{−x/2} Σ_{i<k} (x/2)ⁱ / i!`,
    /// summed here in logarithms: an independent check of the quantile where Stirling's
    /// series and long continued fractions take over (found in review: large `dof` hung).
    #[test]
    fn large_even_dof_against_the_closed_form() {
        for (dof, p) in [(64usize, 0.95), (200, 0.025), (2_000, 0.5), (20_000, 0.975), (200_000, 0.05)] {
            let q = chi_square_quantile(dof, p).unwrap();
            let (k, h) = (dof / 2, q / 2.0);
            let logs: Vec<f64> = (0..k)
                .scan(0.0f64, |lf, i| {
                    if i > 0 {
                        *lf += (i as f64).ln();
                    }
                    Some(i as f64 * h.ln() - *lf)
                })
                .collect();
            let top = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let upper = (top - h + logs.iter().map(|l| (l - top).exp()).sum::<f64>().ln()).exp();
            let cdf = 1.0 - upper;
            // the CDF's slope at the quantile turns a tolerance on x into one on P
            assert!((cdf - p).abs() < 1e-8, "dof {dof}, p {p}: P(quantile {q}) = {cdf}");
        }
    }

    /// Near 0 with one degree of freedom `P = erf(√(x/2)) ≈ √(2x/π)`, so the quantile of
    /// `p` is `π p² / 2` to a relative `p²`.
    #[test]
    fn tiny_quantiles_keep_their_relative_accuracy() {
        for p in [1e-10, 1e-40, 1e-100] {
            let want = std::f64::consts::PI * p * p / 2.0;
            let got = chi_square_quantile(1, p).unwrap();
            assert!((got - want).abs() <= 1e-9 * want, "p {p}: {got} vs {want}");
        }
    }
}
