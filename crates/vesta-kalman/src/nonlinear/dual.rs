//! Forward-mode automatic differentiation with dual numbers, and Jacobians by central
//! differences for models that cannot be written on a generic scalar.

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};
use vesta_linalg::small::{SMat, SVec};

/// A scalar a model can be written on: `f64` for the values, [`Dual`] for exact
/// derivatives. A model written once on `S: Real` gets its Jacobian by automatic
/// differentiation ([`jacobian`]), to rounding, with no step to choose.
///
/// The arithmetic operators work between two `S` and with an `f64` on the right
/// (`x[0] * dt`); write a constant on the left as `S::from_f64(c)`. The functions are
/// those of `f64` with the same names and meanings; comparisons go through
/// [`Real::value`] (a branch on a value is not differentiated through, as usual).
pub trait Real:
    Copy
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// A constant (its derivatives are 0).
    fn from_f64(v: f64) -> Self;
    /// The value, without derivatives.
    fn value(self) -> f64;
    /// `sin`.
    fn sin(self) -> Self;
    /// `cos`.
    fn cos(self) -> Self;
    /// `tan`.
    fn tan(self) -> Self;
    /// `asin`.
    fn asin(self) -> Self;
    /// `acos`.
    fn acos(self) -> Self;
    /// `atan`.
    fn atan(self) -> Self;
    /// `self.atan2(x)`: the angle of the point `(x, self)`, in `[−π, π]` (`−π` for a
    /// `−0.0` ordinate on the negative axis, as `f64::atan2`).
    fn atan2(self, x: Self) -> Self;
    /// `√self`.
    fn sqrt(self) -> Self;
    /// `√(self² + other²)`, without overflow for large arguments.
    fn hypot(self, other: Self) -> Self;
    /// `e^self`.
    fn exp(self) -> Self;
    /// `ln self`.
    fn ln(self) -> Self;
    /// `self^n`.
    fn powi(self, n: i32) -> Self;
    /// `self^p` for a constant `p`.
    fn powf(self, p: f64) -> Self;
    /// `|self|` (derivative `sign(self)`, 0 at 0).
    fn abs(self) -> Self;
}

impl Real for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
    fn value(self) -> f64 {
        self
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn tan(self) -> Self {
        f64::tan(self)
    }
    fn asin(self) -> Self {
        f64::asin(self)
    }
    fn acos(self) -> Self {
        f64::acos(self)
    }
    fn atan(self) -> Self {
        f64::atan(self)
    }
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn hypot(self, other: Self) -> Self {
        f64::hypot(self, other)
    }
    fn exp(self) -> Self {
        f64::exp(self)
    }
    fn ln(self) -> Self {
        f64::ln(self)
    }
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    fn powf(self, p: f64) -> Self {
        f64::powf(self, p)
    }
    fn abs(self) -> Self {
        f64::abs(self)
    }
}

/// A dual number `a + Σ_j b_j ε_j` with `ε_i ε_j = 0`: the value `a` and its `D` partial
/// derivatives `b`. Every operation applies the chain rule,
///
/// $$ g(a + b\,\varepsilon) = g(a) + g'(a)\, b\, \varepsilon, $$
///
/// so a function evaluated on `x_j + ε_j` carries `∂f/∂x_j` exactly (to rounding), the
/// whole Jacobian in one evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const D: usize> {
    /// The value.
    pub re: f64,
    /// The partial derivatives.
    pub du: [f64; D],
}

impl<const D: usize> Dual<D> {
    /// The `j`-th of `D` variables at `v`: derivative 1 along `j`, 0 along the others
    /// (for `j ≥ D`, a constant: every derivative 0).
    pub fn variable(v: f64, j: usize) -> Self {
        let mut du = [0.0; D];
        if let Some(d) = du.get_mut(j) {
            *d = 1.0;
        }
        Self { re: v, du }
    }

    /// `g(self)` from `g(a)` and `g'(a)`.
    #[inline(always)]
    fn chain(self, value: f64, slope: f64) -> Self {
        let mut du = self.du;
        for d in &mut du {
            // a direction the argument does not depend on stays 0, even where the slope
            // is infinite (√x at 0 of a constant): 0 · ∞ would be NaN (found in review)
            *d = times(*d, slope);
        }
        Self { re: value, du }
    }
}

/// `d · slope`, 0 when `d` is 0 whatever the slope.
#[inline(always)]
fn times(d: f64, slope: f64) -> f64 {
    if d == 0.0 { 0.0 } else { d * slope }
}

impl<const D: usize> Add for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: Self) -> Self {
        self.re += o.re;
        for (a, b) in self.du.iter_mut().zip(o.du) {
            *a += b;
        }
        self
    }
}

impl<const D: usize> Sub for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: Self) -> Self {
        self.re -= o.re;
        for (a, b) in self.du.iter_mut().zip(o.du) {
            *a -= b;
        }
        self
    }
}

impl<const D: usize> Mul for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut du = [0.0; D];
        for ((d, a), b) in du.iter_mut().zip(self.du).zip(o.du) {
            *d = a * o.re + self.re * b;
        }
        Self { re: self.re * o.re, du }
    }
}

impl<const D: usize> Div for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        // (a/b)' = (a' b − a b') / b² = (a' − (a/b) b') / b
        let q = self.re / o.re;
        let mut du = [0.0; D];
        for ((d, a), b) in du.iter_mut().zip(self.du).zip(o.du) {
            *d = (a - q * b) / o.re;
        }
        Self { re: q, du }
    }
}

impl<const D: usize> Neg for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.chain(-self.re, -1.0)
    }
}

impl<const D: usize> Add<f64> for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: f64) -> Self {
        self.re += o;
        self
    }
}

impl<const D: usize> Sub<f64> for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: f64) -> Self {
        self.re -= o;
        self
    }
}

impl<const D: usize> Mul<f64> for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.chain(self.re * o, o)
    }
}

impl<const D: usize> Div<f64> for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        let mut du = self.du;
        for d in &mut du {
            *d /= o;
        }
        Self { re: self.re / o, du }
    }
}

macro_rules! assign_ops {
    ($($tr:ident $f:ident $op:tt),*) => {$(
        impl<const D: usize> $tr for Dual<D> {
            #[inline(always)]
            fn $f(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    )*};
}
assign_ops!(AddAssign add_assign +, SubAssign sub_assign -, MulAssign mul_assign *, DivAssign div_assign /);

impl<const D: usize> Real for Dual<D> {
    fn from_f64(v: f64) -> Self {
        Self { re: v, du: [0.0; D] }
    }
    fn value(self) -> f64 {
        self.re
    }
    fn sin(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c)
    }
    fn cos(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s)
    }
    fn tan(self) -> Self {
        let t = self.re.tan();
        self.chain(t, 1.0 + t * t)
    }
    fn asin(self) -> Self {
        self.chain(self.re.asin(), 1.0 / (1.0 - self.re * self.re).sqrt())
    }
    fn acos(self) -> Self {
        self.chain(self.re.acos(), -1.0 / (1.0 - self.re * self.re).sqrt())
    }
    fn atan(self) -> Self {
        self.chain(self.re.atan(), 1.0 / (1.0 + self.re * self.re))
    }
    fn atan2(self, x: Self) -> Self {
        // ∂/∂y = x / (x² + y²), ∂/∂x = −y / (x² + y²); through hypot only when the sum
        // of squares overflows or underflows
        let r2 = self.re * self.re + x.re * x.re;
        let (sy, sx) = if r2.is_finite() && r2 >= f64::MIN_POSITIVE {
            (x.re / r2, -self.re / r2)
        } else {
            let r = self.re.hypot(x.re);
            ((x.re / r) / r, (-self.re / r) / r)
        };
        let mut du = [0.0; D];
        for ((d, a), b) in du.iter_mut().zip(self.du).zip(x.du) {
            *d = times(a, sy) + times(b, sx);
        }
        Self { re: self.re.atan2(x.re), du }
    }
    fn sqrt(self) -> Self {
        let s = self.re.sqrt();
        self.chain(s, 0.5 / s)
    }
    fn hypot(self, o: Self) -> Self {
        let r = self.re.hypot(o.re);
        let (sa, sb) = (self.re / r, o.re / r);
        let mut du = [0.0; D];
        for ((d, a), b) in du.iter_mut().zip(self.du).zip(o.du) {
            *d = times(a, sa) + times(b, sb);
        }
        Self { re: r, du }
    }
    fn exp(self) -> Self {
        let e = self.re.exp();
        self.chain(e, e)
    }
    fn ln(self) -> Self {
        self.chain(self.re.ln(), 1.0 / self.re)
    }
    fn powi(self, n: i32) -> Self {
        // n − 1 as a float for i32::MIN, where it does not fit an i32
        let slope = match n.checked_sub(1) {
            _ if n == 0 => 0.0,
            Some(m) => f64::from(n) * self.re.powi(m),
            None => f64::from(n) * self.re.powf(f64::from(n) - 1.0),
        };
        self.chain(self.re.powi(n), slope)
    }
    fn powf(self, p: f64) -> Self {
        let slope = if p == 0.0 { 0.0 } else { p * self.re.powf(p - 1.0) };
        self.chain(self.re.powf(p), slope)
    }
    fn abs(self) -> Self {
        let s = if self.re > 0.0 {
            1.0
        } else if self.re < 0.0 {
            -1.0
        } else {
            0.0
        };
        self.chain(self.re.abs(), s)
    }
}

/// `g(x)` and its Jacobian `∂g/∂x` (`M × N`, row `i` the gradient of `g_i`) in one
/// evaluation of `g` on dual numbers, exact to rounding.
///
/// ```
/// use vesta_kalman::nonlinear::{jacobian, Real};
/// // range and bearing of the point x from the origin
/// let (v, j) = jacobian(|x| [x[0].hypot(x[1]), x[1].atan2(x[0])], &[3.0, 4.0]);
/// assert_eq!(v[0], 5.0);
/// assert!((j[0][0] - 0.6).abs() < 1e-15 && (j[0][1] - 0.8).abs() < 1e-15);
/// assert!((j[1][0] + 4.0 / 25.0).abs() < 1e-15 && (j[1][1] - 3.0 / 25.0).abs() < 1e-15);
/// ```
pub fn jacobian<const N: usize, const M: usize>(
    g: impl FnOnce(&[Dual<N>; N]) -> [Dual<N>; M],
    x: &SVec<N>,
) -> (SVec<M>, SMat<M, N>) {
    let vars: [Dual<N>; N] = std::array::from_fn(|j| Dual::variable(x[j], j));
    let out = g(&vars);
    (std::array::from_fn(|i| out[i].re), std::array::from_fn(|i| out[i].du))
}

/// The step of [`central_difference`] along `x_j`: `h_j = ε^{1/3} max(|x_j|, 1)` with `ε`
/// the machine epsilon (about `6.1e-6` for `|x_j| ≤ 1`), which balances the truncation
/// error `O(h²)` against the rounding error `O(ε/h)` of a central difference.
pub fn central_difference_step(xj: f64) -> f64 {
    f64::EPSILON.cbrt() * xj.abs().max(1.0)
}

/// The Jacobian of `g` at `x` by central differences,
///
/// $$ \frac{\partial g_i}{\partial x_j} \approx \frac{g_i(x + h_j e_j) - g_i(x - h_j e_j)}{2 h_j}, $$
///
/// with the step of [`central_difference_step`]: for models written on `f64` only (a
/// model written on [`Real`] gets exact derivatives from [`jacobian`]). Accurate to
/// about `1e-10` relative for smooth functions of unit scale; `2N` evaluations of `g`.
pub fn central_difference<const N: usize, const M: usize>(
    g: impl Fn(&SVec<N>) -> SVec<M>,
    x: &SVec<N>,
) -> SMat<M, N> {
    let mut jac = [[0.0; N]; M];
    for j in 0..N {
        let h = central_difference_step(x[j]);
        let (mut up, mut down) = (*x, *x);
        up[j] += h;
        down[j] -= h;
        // the step actually taken, after rounding x ± h
        let span = up[j] - down[j];
        let (gu, gd) = (g(&up), g(&down));
        for i in 0..M {
            jac[i][j] = (gu[i] - gd[i]) / span;
        }
    }
    jac
}

/// The worst entry found by [`check_jacobian`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JacobianCheck {
    /// Its row (the output component).
    pub row: usize,
    /// Its column (the input component).
    pub col: usize,
    /// The entry of the Jacobian checked.
    pub given: f64,
    /// The same entry by central differences.
    pub numeric: f64,
    /// `|given − numeric| / max(|numeric|, 1)`: a relative error for large entries, an
    /// absolute one for small ones (NaN, the worst, for a non-finite entry).
    pub error: f64,
}

/// Checks a Jacobian (a hand-written one, say) against [`central_difference`] at `x` and
/// reports the worst entry (for an empty Jacobian, `N = 0` or `M = 0`, there is none:
/// error 0 at `(0, 0)` with NaN entries). An error above about `1e-6` points to a wrong derivative; a
/// correct one typically gives `1e-9` or less.
///
/// ```
/// use vesta_kalman::nonlinear::check_jacobian;
/// let g = |x: &[f64; 2]| [x[0] * x[1], x[0].sin()];
/// let x = [0.5, 2.0];
/// let good = [[2.0, 0.5], [0.5f64.cos(), 0.0]];
/// assert!(check_jacobian(g, &good, &x).error < 1e-8);
/// let wrong = [[2.0, 0.5], [-0.5f64.cos(), 0.0]]; // a sign slip in ∂ sin x₀ / ∂x₀
/// let c = check_jacobian(g, &wrong, &x);
/// assert_eq!((c.row, c.col), (1, 0));
/// assert!(c.error > 1.0);
/// ```
pub fn check_jacobian<const N: usize, const M: usize>(
    g: impl Fn(&SVec<N>) -> SVec<M>,
    given: &SMat<M, N>,
    x: &SVec<N>,
) -> JacobianCheck {
    let numeric = central_difference(g, x);
    let mut worst = JacobianCheck { row: 0, col: 0, given: f64::NAN, numeric: f64::NAN, error: -1.0 };
    for i in 0..M {
        for j in 0..N {
            let (a, n) = (given[i][j], numeric[i][j]);
            let err = (a - n).abs() / n.abs().max(1.0);
            let err = if err.is_finite() { err } else { f64::NAN };
            // a NaN is the worst of all and stays so
            if worst.error.is_nan() {
                break;
            }
            if err.is_nan() || err > worst.error {
                worst = JacobianCheck { row: i, col: j, given: a, numeric: n, error: err };
            }
        }
    }
    if worst.error < 0.0 {
        worst.error = 0.0;
    }
    worst
}
