//! Models as traits, and the spaces their states and measurements live in.

use super::dual::{Dual, Real, jacobian};
use std::f64::consts::{PI, TAU};
use vesta_linalg::small::{SMat, SVec};

/// An angle wrapped to `(−π, π]`: `wrap_angle(3π/2) = −π/2`, `wrap_angle(−π) = π`. A
/// bearing residual of 359° is −1°. NaN for a non-finite angle.
///
/// ```
/// use vesta_kalman::nonlinear::wrap_angle;
/// use std::f64::consts::PI;
/// assert!((wrap_angle(359f64.to_radians()) + 1f64.to_radians()).abs() < 1e-12);
/// assert_eq!(wrap_angle(-PI), PI);
/// assert_eq!(wrap_angle(PI), PI);
/// ```
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    // the common cases without a division: already wrapped, or one turn out
    if a > -PI && a <= PI {
        return a;
    }
    let r = if a > PI { a - TAU } else { a + TAU };
    if r > -PI && r <= PI {
        return r;
    }
    let r = a.rem_euclid(TAU);
    // rem_euclid can round up to exactly 2π for a tiny negative a
    if r > PI { r - TAU } else { r }
}

/// Weighted points (the sigma points of an unscented transform): a centre and the
/// others, with the weight of the centre and one weight shared by the others (the case
/// of every sigma-point set here). The weights sum to 1; the centre's may be negative.
#[derive(Clone, Copy, Debug)]
pub struct WeightedPoints<'a, const D: usize> {
    pub(crate) center: &'a SVec<D>,
    pub(crate) others: &'a [SVec<D>],
    pub(crate) w_center: f64,
    pub(crate) w_other: f64,
}

impl<'a, const D: usize> WeightedPoints<'a, D> {
    /// A centre of weight `w_center` and other points of weight `w_other` each (to
    /// call a [`Manifold::mean`] directly; the filters make their own).
    pub fn new(center: &'a SVec<D>, others: &'a [SVec<D>], w_center: f64, w_other: f64) -> Self {
        Self { center, others, w_center, w_other }
    }

    /// The weight of the centre, and that of each other point.
    pub fn weights(&self) -> (f64, f64) {
        (self.w_center, self.w_other)
    }

    /// The other points.
    pub fn others(&self) -> &'a [SVec<D>] {
        self.others
    }

    /// The points with their weights `(w, p)`, the centre first.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &'a SVec<D>)> + '_ {
        std::iter::once((self.w_center, self.center)).chain(self.others.iter().map(|p| (self.w_other, p)))
    }

    /// The centre (the point the others spread around).
    pub fn center(&self) -> &'a SVec<D> {
        self.center
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        1 + self.others.len()
    }

    /// Never empty (there is always a centre).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// Where a state or a measurement lives: how to subtract two of them, how to add a
/// correction to one, and how to average weighted ones. The filters use nothing else,
/// so a state holding angles (or any manifold with a local chart) is filtered right by
/// giving its [`Manifold`]:
///
/// - `difference(a, b)` is `a ⊖ b`, the small vector taking `b` to `a` (for an angle, the
///   difference wrapped to `(−π, π]`);
/// - `add(x, dx)` is `x ⊕ dx` (for an angle, the sum wrapped);
/// - `mean(points)` is the weighted mean. The default is the mean in the chart at the
///   centre, `c ⊕ Σ w_i (p_i ⊖ c)`, right for any manifold while the points spread less
///   than the chart reaches.
///
/// [`Vector`] is plain vector arithmetic; [`Angles`] wraps the components it marks.
pub trait Manifold<const D: usize> {
    /// `a ⊖ b`.
    fn difference(&self, a: &SVec<D>, b: &SVec<D>) -> SVec<D>;
    /// `x ⊕ dx`.
    fn add(&self, x: &SVec<D>, dx: &SVec<D>) -> SVec<D>;
    /// The weighted mean of `points`.
    fn mean(&self, points: &WeightedPoints<'_, D>) -> SVec<D> {
        let c = points.center();
        let mut t = [0.0; D];
        for (w, p) in points.iter() {
            let d = self.difference(p, c);
            for i in 0..D {
                t[i] += w * d[i];
            }
        }
        self.add(c, &t)
    }
}

/// Plain vectors: `a − b`, `x + dx`, `Σ w_i p_i`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Vector;

impl<const D: usize> Manifold<D> for Vector {
    #[inline]
    fn difference(&self, a: &SVec<D>, b: &SVec<D>) -> SVec<D> {
        std::array::from_fn(|i| a[i] - b[i])
    }
    #[inline]
    fn add(&self, x: &SVec<D>, dx: &SVec<D>) -> SVec<D> {
        std::array::from_fn(|i| x[i] + dx[i])
    }
    /// `Σ w_i p_i`, computed as `c + Σ_{i≠c} w_i (p_i − c)` (the same sum, as the weights
    /// add to 1): a large negative centre weight (a small Merwe `α`) then does not cancel
    /// the digits of a large mean away (found in review: `α = 1e-4` at `|μ| = 10⁶` lost
    /// two hundredths).
    #[inline]
    fn mean(&self, points: &WeightedPoints<'_, D>) -> SVec<D> {
        let c = points.center;
        let mut t = [0.0; D];
        for p in points.others {
            for i in 0..D {
                t[i] += p[i] - c[i];
            }
        }
        std::array::from_fn(|i| c[i] + points.w_other * t[i])
    }
}

/// Vectors some of whose components are angles (radians): those are wrapped to
/// `(−π, π]` by [`Manifold::difference`] and [`Manifold::add`], and averaged by the
/// circular mean
///
/// $$ \bar\theta = \operatorname{atan2}\Big(\sum_i w_i \sin\theta_i,\ \sum_i w_i \cos\theta_i\Big); $$
///
/// the other components are plain. A robot's pose `[x, y, θ]` is
/// `Angles::new([false, false, true])`; a range–bearing measurement `[r, φ]` is
/// `Angles::new([false, true])`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Angles<const D: usize> {
    angle: [bool; D],
}

impl<const D: usize> Angles<D> {
    /// The components marked `true` are angles.
    pub const fn new(angle: [bool; D]) -> Self {
        Self { angle }
    }

    /// Which components are angles.
    pub fn angles(&self) -> &[bool; D] {
        &self.angle
    }
}

impl<const D: usize> Manifold<D> for Angles<D> {
    #[inline]
    fn difference(&self, a: &SVec<D>, b: &SVec<D>) -> SVec<D> {
        std::array::from_fn(|i| if self.angle[i] { wrap_angle(a[i] - b[i]) } else { a[i] - b[i] })
    }
    #[inline]
    fn add(&self, x: &SVec<D>, dx: &SVec<D>) -> SVec<D> {
        std::array::from_fn(|i| if self.angle[i] { wrap_angle(x[i] + dx[i]) } else { x[i] + dx[i] })
    }
    /// The circular mean of the angles, taken about the centre `θ_c` (the same angle,
    /// rotated: `θ_c + atan2(Σ w_i sin(θ_i − θ_c), Σ w_i cos(θ_i − θ_c))`), and the plain
    /// components as [`Vector`] averages them. When the weighted points are spread so wide
    /// that their resultant points away from the centre (`Σ w_i cos(θ_i − θ_c) ≤ 0`, which
    /// a negative centre weight brings about from a spread of about 1.5 rad), the
    /// circular mean would be the opposite angle; the mean in the chart at the centre,
    /// `θ_c + Σ w_i wrap(θ_i − θ_c)`, is taken instead (found in review: a heading of
    /// variance 3 came out π away).
    #[inline]
    fn mean(&self, points: &WeightedPoints<'_, D>) -> SVec<D> {
        let c = points.center;
        let (mut t, mut s, mut k, mut chart) = ([0.0; D], [0.0; D], [0.0; D], [0.0; D]);
        for p in points.others {
            for i in 0..D {
                if self.angle[i] {
                    let d = wrap_angle(p[i] - c[i]);
                    let (si, ci) = d.sin_cos();
                    s[i] += si;
                    k[i] += ci;
                    chart[i] += d;
                } else {
                    t[i] += p[i] - c[i];
                }
            }
        }
        let w = points.w_other;
        std::array::from_fn(|i| {
            if !self.angle[i] {
                return c[i] + w * t[i];
            }
            // the centre contributes sin 0 = 0 and cos 0 = 1
            let along = points.w_center + w * k[i];
            if along > 0.0 {
                wrap_angle(c[i] + (w * s[i]).atan2(along))
            } else {
                wrap_angle(c[i] + w * chart[i])
            }
        })
    }
}

/// A process model `x_{k+1} = f(x_k, u_k, Δt) + w_k`, `w_k ~ N(0, Q(x_k, u_k, Δt))`, of
/// `N` states and `P` inputs (`P = 0` for none).
///
/// Write [`ProcessModel::f`] once on a generic scalar [`Real`]: the filters evaluate it on
/// `f64`, and the extended filter's Jacobian `F = ∂f/∂x` comes by automatic
/// differentiation (the default [`ProcessModel::jacobian`]). Override `jacobian` to give
/// `F` by hand (check it with [`check_jacobian`](super::check_jacobian)), or, for a model
/// that can only be evaluated on `f64`, with
/// [`central_difference`](super::central_difference).
///
/// ```
/// use vesta_kalman::nonlinear::{ProcessModel, Real};
/// use vesta_kalman::SMat;
/// /// A unicycle: state [x, y, θ], input [speed, turn rate].
/// struct Unicycle;
/// impl ProcessModel<3, 2> for Unicycle {
///     fn f<S: Real>(&self, x: &[S; 3], u: &[f64; 2], dt: f64) -> [S; 3] {
///         [x[0] + x[2].cos() * (u[0] * dt), x[1] + x[2].sin() * (u[0] * dt), x[2] + u[1] * dt]
///     }
///     fn noise(&self, _x: &[f64; 3], _u: &[f64; 2], dt: f64) -> SMat<3, 3> {
///         [[1e-2 * dt, 0.0, 0.0], [0.0, 1e-2 * dt, 0.0], [0.0, 0.0, 1e-3 * dt]]
///     }
/// }
/// let (x1, jac) = Unicycle.jacobian(&[0.0, 0.0, 0.0], &[1.0, 0.5], 0.1);
/// assert_eq!(x1, [0.1, 0.0, 0.05]);
/// assert_eq!(jac[1][2], 0.1); // ∂y'/∂θ = v Δt cos θ
/// ```
pub trait ProcessModel<const N: usize, const P: usize> {
    /// `f(x, u, Δt)`.
    fn f<S: Real>(&self, x: &[S; N], u: &SVec<P>, dt: f64) -> [S; N];

    /// `Q(x, u, Δt)`, the covariance of the process noise (symmetric positive
    /// semi-definite; the filters check that it is finite and symmetric with a
    /// non-negative diagonal).
    fn noise(&self, x: &SVec<N>, u: &SVec<P>, dt: f64) -> SMat<N, N>;

    /// `f(x, u, Δt)` and `F = ∂f/∂x` there. The default differentiates
    /// [`ProcessModel::f`] on dual numbers.
    fn jacobian(&self, x: &SVec<N>, u: &SVec<P>, dt: f64) -> (SVec<N>, SMat<N, N>) {
        jacobian(|d: &[Dual<N>; N]| self.f(d, u, dt), x)
    }
}

/// A measurement model `y = h(x) + v`, `v ~ N(0, R(x))`, of `N` states and `M`
/// measurement components, with the space its measurements live in.
///
/// As for [`ProcessModel`], write [`MeasurementModel::h`] on a generic scalar and the
/// Jacobian `H = ∂h/∂x` comes by automatic differentiation. A measurement holding angles
/// (a bearing) says so through [`MeasurementModel::residual`] and
/// [`MeasurementModel::mean`], most simply by handing them to an [`Angles`]:
///
/// ```
/// use vesta_kalman::nonlinear::{Angles, Manifold, MeasurementModel, Real, WeightedPoints};
/// use vesta_kalman::SMat;
/// /// Range and bearing from the pose [x, y, θ] to a landmark at a known place.
/// struct RangeBearing { landmark: [f64; 2] }
/// const SPACE: Angles<2> = Angles::new([false, true]);
/// impl MeasurementModel<3, 2> for RangeBearing {
///     fn h<S: Real>(&self, x: &[S; 3]) -> [S; 2] {
///         let (dx, dy) = (-(x[0] - self.landmark[0]), -(x[1] - self.landmark[1]));
///         [dx.hypot(dy), dy.atan2(dx) - x[2]]
///     }
///     fn noise(&self, _x: &[f64; 3]) -> SMat<2, 2> {
///         [[0.01, 0.0], [0.0, 1e-4]]
///     }
///     fn residual(&self, y: &[f64; 2], predicted: &[f64; 2]) -> [f64; 2] {
///         SPACE.difference(y, predicted)
///     }
///     fn mean(&self, points: &WeightedPoints<'_, 2>) -> [f64; 2] {
///         SPACE.mean(points)
///     }
/// }
/// // a bearing of 179° predicted, −179° measured: 2° apart, not 358°
/// let e = RangeBearing { landmark: [0.0, 0.0] }
///     .residual(&[1.0, (-179f64).to_radians()], &[1.0, 179f64.to_radians()]);
/// assert!((e[1] - 2f64.to_radians()).abs() < 1e-12);
/// ```
pub trait MeasurementModel<const N: usize, const M: usize> {
    /// `h(x)`.
    fn h<S: Real>(&self, x: &[S; N]) -> [S; M];

    /// `R(x)`, the covariance of the measurement noise (checked as `Q` is, see
    /// [`ProcessModel::noise`]).
    fn noise(&self, x: &SVec<N>) -> SMat<M, M>;

    /// `h(x)` and `H = ∂h/∂x` there. The default differentiates [`MeasurementModel::h`] on
    /// dual numbers.
    fn jacobian(&self, x: &SVec<N>) -> (SVec<M>, SMat<M, N>) {
        jacobian(|d: &[Dual<N>; N]| self.h(d), x)
    }

    /// The residual `y ⊖ ŷ` of a measurement against a predicted one. The default is
    /// `y − ŷ`.
    fn residual(&self, y: &SVec<M>, predicted: &SVec<M>) -> SVec<M> {
        Vector.difference(y, predicted)
    }

    /// The weighted mean of predicted measurements (of the sigma points). The default is
    /// `Σ w_i ŷ_i`.
    fn mean(&self, points: &WeightedPoints<'_, M>) -> SVec<M> {
        Vector.mean(points)
    }
}
