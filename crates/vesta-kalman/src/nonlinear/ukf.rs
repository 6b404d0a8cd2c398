//! The unscented Kalman filter on fixed-size arrays.

use super::check::{check_mat, check_noise, check_vec, gather, split_partial};
use super::model::{Manifold, MeasurementModel, ProcessModel, Vector, WeightedPoints};
use crate::{FixedInnovation, FixedKalman, KalmanError, Result};
use vesta_estimate::CovarianceForm;
use vesta_linalg::LinalgError;
use vesta_linalg::small::{
    SMat, SVec, add, cholesky_in_place, inverse_diagonal, mul, mul_t_symmetric, solve_lower_in_place,
    solve_upper_t_in_place,
};

/// A set of `2n + 1` sigma points for `n` states: the mean `χ₀ = μ` and
/// `χ_{±j} = μ ⊕ (±√c · L e_j)` for the columns of the Cholesky factor `Σ = L Lᵀ`, with a
/// scale `c` and weights set by the parameters below (`W^m` for the mean, `W^c` for the
/// covariance; the `2n` outer points share one weight `W_i`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SigmaPoints {
    /// Van der Merwe's scaled set: with `λ = α² (n + κ) − n`, `c = n + λ`,
    ///
    /// $$ W^m_0 = \frac{\lambda}{n + \lambda}, \qquad W^c_0 = W^m_0 + 1 - \alpha^2 + \beta, \qquad W_i = \frac{1}{2 (n + \lambda)}. $$
    ///
    /// `0 < α ≤ 1` spreads the points (small `α` keeps them close to the mean, at the
    /// price of a large negative `W_0`), `β ≥ 0` weighs in prior knowledge of the
    /// distribution (2 is optimal for a Gaussian), and `κ` with `n + κ > 0` (often 0 or
    /// `3 − n`). As filterpy's `MerweScaledSigmaPoints`.
    Merwe {
        /// `α`, in `(0, 1]`.
        alpha: f64,
        /// `β ≥ 0`.
        beta: f64,
        /// `κ`, with `n + κ > 0`.
        kappa: f64,
    },
    /// Julier and Uhlmann's original set: `c = n + κ`,
    ///
    /// $$ W_0 = \frac{\kappa}{n + \kappa}, \qquad W_i = \frac{1}{2 (n + \kappa)}, $$
    ///
    /// the same for the mean and the covariance; `κ = 3 − n` matches the fourth moment of
    /// a Gaussian. As filterpy's `JulierSigmaPoints`.
    Julier {
        /// `κ`, with `n + κ > 0`.
        kappa: f64,
    },
}

/// The weights and scale of a [`SigmaPoints`] set for a number of states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SigmaWeights {
    /// `√c`, the factor on the columns of `L`.
    pub scale: f64,
    /// `W^m_0`, the centre's weight in the mean.
    pub mean_center: f64,
    /// `W^c_0`, the centre's weight in the covariance.
    pub cov_center: f64,
    /// `W_i`, every other point's weight (in both).
    pub other: f64,
}

impl SigmaPoints {
    /// The weights for `n` states.
    ///
    /// # Errors
    /// [`KalmanError::InvalidParameter`] naming `alpha`, `beta` or `kappa` when it is not
    /// finite or out of its range (see the variants), or when `c` or a weight is not a
    /// positive finite number in floating point (an `α` so small that `α²` underflows).
    ///
    /// ```
    /// use vesta_kalman::nonlinear::SigmaPoints;
    /// // Merwe with α = 1, β = 2, κ = 0 in 3 states: λ = 0, c = 3
    /// let w = SigmaPoints::Merwe { alpha: 1.0, beta: 2.0, kappa: 0.0 }.weights(3).unwrap();
    /// assert_eq!((w.mean_center, w.cov_center, w.other), (0.0, 2.0, 1.0 / 6.0));
    /// assert!(SigmaPoints::Julier { kappa: -3.0 }.weights(3).is_err()); // n + κ = 0
    /// ```
    pub fn weights(&self, n: usize) -> Result<SigmaWeights> {
        let bad = |what, value| Err(KalmanError::InvalidParameter { what, value });
        let n = n as f64;
        let (c, mean_center, cov_center) = match *self {
            Self::Merwe { alpha, beta, kappa } => {
                if !(alpha.is_finite() && alpha > 0.0 && alpha <= 1.0) {
                    return bad("alpha", alpha);
                }
                if !(beta.is_finite() && beta >= 0.0) {
                    return bad("beta", beta);
                }
                if !(kappa.is_finite() && n + kappa > 0.0) {
                    return bad("kappa", kappa);
                }
                let c = alpha * alpha * (n + kappa);
                if !(c > 0.0 && (1.0 / c).is_finite()) {
                    return bad("alpha", alpha);
                }
                let lambda = c - n;
                let wm = lambda / c;
                (c, wm, wm + 1.0 - alpha * alpha + beta)
            }
            Self::Julier { kappa } => {
                let c = n + kappa;
                if !(kappa.is_finite() && c > 0.0) {
                    return bad("kappa", kappa);
                }
                (c, kappa / c, kappa / c)
            }
        };
        let other = 0.5 / c;
        if !(mean_center.is_finite() && cov_center.is_finite() && other.is_finite()) {
            // c is tiny: α² (n + κ) for Merwe's set, n + κ for Julier's
            return match *self {
                Self::Merwe { alpha, .. } => bad("alpha", alpha),
                Self::Julier { kappa } => bad("kappa", kappa),
            };
        }
        Ok(SigmaWeights { scale: c.sqrt(), mean_center, cov_center, other })
    }
}

/// The unscented Kalman filter on fixed-size arrays, `N` states: each step carries
/// sigma points ([`SigmaPoints`]) through the nonlinear models in place of a
/// linearisation.
///
/// Prediction: `Y_i = f(χ_i, u, Δt)` for the sigma points of `N(μ, Σ)`, then
///
/// $$ \mu^- = \textstyle\bigoplus\text{-mean}_i (W^m_i, Y_i), \qquad \Sigma^- = \sum_i W^c_i (Y_i \ominus \mu^-)(Y_i \ominus \mu^-)^\top + Q. $$
///
/// Update: sigma points `χ_i` **drawn again** from the predicted `N(μ, Σ)` (so an update
/// needs no prediction before it, and sees the spread `Q` added), `Z_i = h(χ_i)`,
/// `ẑ` their weighted mean ([`MeasurementModel::mean`]), and
///
/// $$ S = \sum_i W^c_i (Z_i \ominus \hat z)(Z_i \ominus \hat z)^\top + R, \quad \Sigma_{xz} = \sum_i W^c_i (\chi_i \ominus \mu)(Z_i \ominus \hat z)^\top, \quad K = \Sigma_{xz} S^{-1}, $$
///
/// $$ \mu^+ = \mu \oplus K (y \ominus \hat z), \qquad \Sigma^+ = \Sigma - K S K^\top, $$
///
/// through the Cholesky factor `S = L_S L_Sᵀ` (no explicit inverse). `Σ − K S Kᵀ` is a
/// difference, which a very precise measurement of a wide prior cancels (a variance of
/// `7·10⁹` measured with one of `10⁻⁶` came out 90 % off, or negative); so by default the
/// posterior is formed, as everywhere in vesta, in the Joseph form, here through the
/// sigma points' statistical linearisation `H̃ = Σxzᵀ Σ⁻¹`:
///
/// $$ \Sigma^+ = (I - K \tilde H) \Sigma (I - K \tilde H)^\top + K \tilde R K^\top, \qquad \tilde R = R + \sum_i W^c_i \big(Z_i \ominus \hat z - \tilde H (\chi_i \ominus \mu)\big)\big(\cdot\big)^\top, $$
///
/// equal to `Σ − K S Kᵀ` in exact arithmetic (`H̃ Σ H̃ᵀ + R̃ = S`), but a sum of two
/// positive terms (`R̃ = R` for a linear `h`); [`FixedUkf::with_form`] with
/// [`CovarianceForm::Conditioning`] gives the difference, as filterpy computes it. Sums
/// over states use the state's [`Manifold`] (a heading averaged by the circular mean, its
/// differences wrapped), sums over measurements the model's
/// [`MeasurementModel::residual`] and [`MeasurementModel::mean`]. On a linear model the
/// unscented transform is exact and the filter gives the linear filter's estimates to
/// rounding (a test checks it).
///
/// The sigma points need `Σ` positive definite: a covariance that is not gives
/// `NotPositiveDefinite` naming `"covariance Σ for the sigma points"`, never a NaN. So the
/// filter never returns one that is not: a posterior that is not (a strongly nonlinear
/// `h`, the conditioning form) or a predicted covariance made indefinite by a negative
/// centre weight (Julier's `κ < 0`, say) is `NotPositiveDefinite` (`"posterior
/// covariance"`, `"predicted covariance"`), the estimate left as it was. A sigma point
/// whose offset wraps on the state's manifold (an angle spread past ±π) is
/// [`KalmanError::SigmaPointsWrap`].
///
/// ```
/// use vesta_kalman::nonlinear::{FixedUkf, MeasurementModel, Real, SigmaPoints};
/// use vesta_kalman::SMat;
/// struct Direct;
/// impl MeasurementModel<1, 1> for Direct {
///     fn h<S: Real>(&self, x: &[S; 1]) -> [S; 1] { [x[0]] }
///     fn noise(&self, _x: &[f64; 1]) -> SMat<1, 1> { [[1.0]] }
/// }
/// let points = SigmaPoints::Merwe { alpha: 1.0, beta: 2.0, kappa: 2.0 };
/// let mut ukf = FixedUkf::new([0.0], [[1.0]], points).unwrap();
/// // a linear measurement: the Kalman gain 1/2, as the linear filter
/// let inn = ukf.update(&Direct, &[2.0]).unwrap();
/// assert!((ukf.mean()[0] - 1.0).abs() < 1e-14 && (ukf.cov()[0][0] - 0.5).abs() < 1e-14);
/// assert!((inn.nis - 2.0).abs() < 1e-14);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct FixedUkf<const N: usize, S = Vector> {
    mean: SVec<N>,
    cov: SMat<N, N>,
    space: S,
    points: SigmaPoints,
    w: SigmaWeights,
    form: CovarianceForm,
}

/// Sigma points of an estimate: the outer points, their offsets `χ ⊖ μ` (as the
/// manifold recovers them), and the Cholesky factor of `Σ` (lower triangle).
struct Sigma<const N: usize> {
    points: Outer<N, N>,
    offsets: Outer<N, N>,
    factor: SMat<N, N>,
}

/// The `2N` outer sigma points: `[plus, minus]`.
type Outer<const D: usize, const N: usize> = [[SVec<D>; N]; 2];

impl<const N: usize> FixedUkf<N, Vector> {
    /// The filter from the prior `N(μ₀, Σ₀)` on plain vectors, with the sigma points
    /// `points`.
    ///
    /// # Errors
    /// As [`FixedKalman::new`] for the prior; as [`SigmaPoints::weights`] for the points.
    pub fn new(mean: SVec<N>, cov: SMat<N, N>, points: SigmaPoints) -> Result<Self> {
        let prior = FixedKalman::<N, 0, 0>::new(mean, cov)?;
        let w = points.weights(N)?;
        Ok(Self {
            mean: *prior.mean(),
            cov: *prior.cov(),
            space: Vector,
            points,
            w,
            form: CovarianceForm::default(),
        })
    }
}

impl<const N: usize> FixedUkf<N, Vector> {
    /// The filter from a prior given as a [`Gaussian`](vesta_estimate::Gaussian), as
    /// [`FixedKalman::from_gaussian`] takes it.
    ///
    /// # Errors
    /// [`KalmanError::Linalg`] with `DimensionMismatch` unless the prior has `N` entries;
    /// as [`SigmaPoints::weights`].
    pub fn from_gaussian(prior: &vesta_estimate::Gaussian, points: SigmaPoints) -> Result<Self> {
        let p = FixedKalman::<N, 0, 0>::from_gaussian(prior)?;
        Self::new(*p.mean(), *p.cov(), points)
    }
}

impl<const N: usize, S: Manifold<N>> FixedUkf<N, S> {
    /// The same filter on the manifold `space`; the mean is put on it (`μ ⊕ 0`).
    pub fn with_space<T: Manifold<N>>(self, space: T) -> FixedUkf<N, T> {
        let mean = space.add(&self.mean, &[0.0; N]);
        FixedUkf { mean, cov: self.cov, space, points: self.points, w: self.w, form: self.form }
    }

    /// The same filter with another covariance form for the update: the Joseph form
    /// through the sigma points' statistical linearisation (the default, see the type's
    /// docs), or [`CovarianceForm::Conditioning`], `Σ − K S Kᵀ` (filterpy's).
    #[must_use]
    pub fn with_form(mut self, form: CovarianceForm) -> Self {
        self.form = form;
        self
    }

    /// The covariance form in use.
    pub fn form(&self) -> CovarianceForm {
        self.form
    }

    /// The current mean.
    pub fn mean(&self) -> &SVec<N> {
        &self.mean
    }

    /// The current covariance (exactly symmetric).
    pub fn cov(&self) -> &SMat<N, N> {
        &self.cov
    }

    /// The state's manifold.
    pub fn space(&self) -> &S {
        &self.space
    }

    /// The sigma-point set.
    pub fn sigma_points(&self) -> SigmaPoints {
        self.points
    }

    /// Its weights for `N` states.
    pub fn weights(&self) -> SigmaWeights {
        self.w
    }

    /// The outer sigma points of `N(μ, Σ)` (the centre is `μ`).
    fn sigma(&self) -> Result<Sigma<N>> {
        let mut l = self.cov;
        cholesky_in_place(&mut l, N)
            .map_err(|e| KalmanError::from(e.named("covariance Σ for the sigma points")))?;
        let mut out = [[[0.0; N]; N]; 2];
        let mut offsets = [[[0.0; N]; N]; 2];
        for j in 0..N {
            // column j of L (its lower triangle; the rest of `l` is the old Σ)
            let col: SVec<N> = std::array::from_fn(|i| if i >= j { self.w.scale * l[i][j] } else { 0.0 });
            let neg: SVec<N> = std::array::from_fn(|i| -col[i]);
            out[0][j] = self.space.add(&self.mean, &col);
            out[1][j] = self.space.add(&self.mean, &neg);
            // each point must be where its offset says: an angle offset past ±π wraps,
            // and the point would stand for a spread it does not have (found in review)
            for (s, d) in [(0, &col), (1, &neg)] {
                let back = self.space.difference(&out[s][j], &self.mean);
                if let Some(index) = (0..N).find(|&i| !round_trips(back[i], d[i], self.mean[i])) {
                    return Err(KalmanError::SigmaPointsWrap { index, offset: d[index] });
                }
                offsets[s][j] = back;
            }
        }
        Ok(Sigma { points: out, offsets, factor: l })
    }

    /// Prediction through the process model (see the type's docs).
    ///
    /// # Errors
    /// [`KalmanError::Linalg`]: `NotPositiveDefinite` naming
    /// `"covariance Σ for the sigma points"`; `NonFinite` naming `"control input u"`,
    /// `"time step dt"`, `"process model f(x, u, dt)"` (at a sigma point), `"process noise
    /// Q"` or `"predicted mean"`; `NotSymmetric` or [`KalmanError::Estimate`] for `Q`;
    /// `Overflow` for a predicted covariance that overflows, `NotPositiveDefinite` naming
    /// `"predicted covariance"` for one that is not positive definite;
    /// [`KalmanError::SigmaPointsWrap`]. The estimate is then left as it was.
    pub fn predict<const P: usize, F: ProcessModel<N, P>>(
        &mut self,
        model: &F,
        u: &SVec<P>,
        dt: f64,
    ) -> Result<()> {
        self.predict_cross(model, u, dt).map(|_| ())
    }

    /// [`FixedUkf::predict`], returning the cross-covariance of the estimate before and
    /// after, `Σ_i W^c_i (χ_i ⊖ μ)(Y_i ⊖ μ⁻)ᵀ` (for the smoother).
    pub(crate) fn predict_cross<const P: usize, F: ProcessModel<N, P>>(
        &mut self,
        model: &F,
        u: &SVec<P>,
        dt: f64,
    ) -> Result<SMat<N, N>> {
        check_vec("control input u", u)?;
        check_vec("time step dt", &[dt])?;
        let sig = self.sigma()?;
        let chi = &sig.points;
        let q = check_noise("process noise Q", model.noise(&self.mean, u, dt))?;
        let f = |x: &SVec<N>| -> Result<SVec<N>> {
            let y = model.f(x, u, dt);
            check_vec("process model f(x, u, dt)", &y)?;
            Ok(y)
        };
        let y0 = f(&self.mean)?;
        let mut ys = [[[0.0; N]; N]; 2];
        for s in 0..2 {
            for j in 0..N {
                ys[s][j] = f(&chi[s][j])?;
            }
        }
        let points = self.weighted(&y0, ys.as_flattened(), self.w.mean_center);
        let mean = self.space.mean(&points);
        check_vec("predicted mean", &mean)?;
        let d0 = self.space.difference(&y0, &mean);
        let ds: Outer<N, N> = map_outer(&ys, |y| self.space.difference(y, &mean));
        let mut cov = spread_symmetric(&d0, ds.as_flattened(), &self.w);
        for i in 0..N {
            for j in 0..N {
                cov[i][j] += q[i][j];
            }
        }
        check_mat("predicted covariance", &cov)
            .map_err(|_| LinalgError::Overflow { what: "predicted covariance" })?;
        positive_definite("predicted covariance", &cov)?;
        let dx = &sig.offsets;
        let cross = spread(&[0.0; N], &d0, dx.as_flattened(), ds.as_flattened(), &self.w);
        check_mat("cross-covariance", &cross)
            .map_err(|_| LinalgError::Overflow { what: "cross-covariance" })?;
        (self.mean, self.cov) = (mean, cov);
        Ok(cross)
    }

    /// Update with a whole measurement `y` of the model (see the type's docs).
    ///
    /// # Errors
    /// [`KalmanError::Linalg`]: `NotPositiveDefinite` naming
    /// `"covariance Σ for the sigma points"` or `"innovation covariance S"`; `NonFinite`
    /// naming `"measurement y"`, `"measurement model h(x)"` (at a sigma point),
    /// `"predicted measurement"`, `"measurement residual"` or `"measurement noise R"`;
    /// `NotSymmetric` or [`KalmanError::Estimate`] for `R`; `Overflow` for a posterior that
    /// overflows, `NotPositiveDefinite` naming `"posterior covariance"` for one that is not
    /// positive definite; [`KalmanError::SigmaPointsWrap`]. The estimate is then left as it
    /// was.
    pub fn update<const M: usize, H: MeasurementModel<N, M>>(
        &mut self,
        model: &H,
        y: &SVec<M>,
    ) -> Result<FixedInnovation<M>> {
        check_vec("measurement y", y)?;
        self.update_mask(model, y, &[true; M])
    }

    /// Update with some components absent (`None`), conditioning on the present ones;
    /// `Ok(None)`, the estimate unchanged, with none present.
    ///
    /// # Errors
    /// As [`FixedUkf::update`].
    pub fn update_partial<const M: usize, H: MeasurementModel<N, M>>(
        &mut self,
        model: &H,
        y: &[Option<f64>; M],
    ) -> Result<Option<FixedInnovation<M>>> {
        match split_partial(y)? {
            None => Ok(None),
            Some((present, values)) => self.update_mask(model, &values, &present).map(Some),
        }
    }

    fn weighted<'a, const D: usize>(
        &self,
        center: &'a SVec<D>,
        others: &'a [SVec<D>],
        w_center: f64,
    ) -> WeightedPoints<'a, D> {
        WeightedPoints { center, others, w_center, w_other: self.w.other }
    }

    fn update_mask<const M: usize, H: MeasurementModel<N, M>>(
        &mut self,
        model: &H,
        y: &SVec<M>,
        present: &[bool; M],
    ) -> Result<FixedInnovation<M>> {
        let sig = self.sigma()?;
        let chi = &sig.points;
        let r = check_noise("measurement noise R", model.noise(&self.mean))?;
        let h = |x: &SVec<N>| -> Result<SVec<M>> {
            let z = model.h(x);
            check_vec("measurement model h(x)", &z)?;
            Ok(z)
        };
        let z0 = h(&self.mean)?;
        let mut zs = [[[0.0; M]; N]; 2];
        for s in 0..2 {
            for j in 0..N {
                zs[s][j] = h(&chi[s][j])?;
            }
        }
        let zhat = model.mean(&self.weighted(&z0, zs.as_flattened(), self.w.mean_center));
        check_vec("predicted measurement", &zhat)?;
        let dz0 = model.residual(&z0, &zhat);
        let dzs: Outer<M, N> = map_outer(&zs, |z| model.residual(z, &zhat));
        let dx0 = [0.0; N];
        let dxs = &sig.offsets;
        let yfull: SVec<M> = std::array::from_fn(|i| if present[i] { y[i] } else { zhat[i] });
        let e = model.residual(&yfull, &zhat);
        check_vec("measurement residual", &e)?;
        for d in std::iter::once(&dz0).chain(dzs.as_flattened()) {
            check_vec("measurement residual", d)?;
        }
        let mut s_full = spread_symmetric(&dz0, dzs.as_flattened(), &self.w);
        for a in 0..M {
            for b in 0..M {
                s_full[a][b] += r[a][b];
            }
        }
        let pxz_full: SMat<N, M> = spread(&dx0, &dz0, dxs.as_flattened(), dzs.as_flattened(), &self.w);
        let g = gather(present);
        let k = g.k;
        let mut l = g.block(&s_full);
        let ek = g.vec(&e);
        cholesky_in_place(&mut l, k).map_err(|e| KalmanError::from(e.named("innovation covariance S")))?;
        let inv = inverse_diagonal(&l, k);
        let mut alpha = ek;
        solve_lower_in_place(&l, &inv, k, &mut alpha);
        let nis: f64 = alpha[..k].iter().map(|z| z * z).sum();
        solve_upper_t_in_place(&l, &inv, k, &mut alpha);
        let pivots: SVec<M> = std::array::from_fn(|a| l[a][a]);
        // B = Σxz L⁻ᵀ: row i of B solves L bᵢ = (row i of Σxz, gathered)
        let mut b: SMat<N, M> = std::array::from_fn(|i| g.vec(&pxz_full[i]));
        let mut dx = [0.0; N];
        for i in 0..N {
            dx[i] = (0..k).map(|a| b[i][a] * alpha[a]).sum();
            solve_lower_in_place(&l, &inv, k, &mut b[i]);
        }
        let cov = match self.form {
            CovarianceForm::Conditioning => {
                let bbt = mul_t_symmetric(&b, &b);
                std::array::from_fn(|i| std::array::from_fn(|j| self.cov[i][j] - bbt[i][j]))
            }
            CovarianceForm::Joseph => {
                // gathered (a whole measurement is already: no copies)
                let whole = g.k == M;
                let dz: Outer<M, N> = if whole { dzs } else { map_outer(&dzs, |d| g.vec(d)) };
                let rk = if whole { r } else { g.block(&r) };
                self.joseph(
                    &if whole { dz0 } else { g.vec(&dz0) },
                    &dz,
                    dxs.as_flattened(),
                    &pxz_full,
                    &rk,
                    &g,
                    (&l, &inv),
                    &b,
                    &sig.factor,
                )
            }
        };
        let mean = self.space.add(&self.mean, &dx);
        let finite = nis.is_finite()
            && pivots[..k].iter().all(|l| l.is_finite())
            && mean.iter().all(|v| v.is_finite())
            && cov.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err(LinalgError::Overflow { what: "posterior or innovation statistics" }.into());
        }
        positive_definite("posterior covariance", &cov)?;
        (self.mean, self.cov) = (mean, cov);
        Ok(FixedInnovation { present: *present, residual: g.scatter(&ek), nis, pivots })
    }
}

impl<const N: usize, S: Manifold<N>> FixedUkf<N, S> {
    /// The posterior covariance in the Joseph form through the statistical linearisation
    /// `H̃ = Σxzᵀ Σ⁻¹` of the sigma points: `(I − K H̃) Σ (I − K H̃)ᵀ + K R̃ Kᵀ`, with
    /// `R̃ = R + Λ` and `Λ = Σ_i W^c_i (Z_i ⊖ ẑ − H̃ (χ_i ⊖ μ))(…)ᵀ` the spread the
    /// linearisation leaves (0 for a linear `h`). `H̃ Σ H̃ᵀ + R̃ = S`, so this is
    /// `Σ − K S Kᵀ` in exact arithmetic; but a sum of two positive terms (for a linear
    /// `h`, or a mildly nonlinear one), where `Σ − K S Kᵀ` is a difference that a very
    /// precise measurement of a wide prior cancels (found in review: a negative variance).
    #[allow(clippy::too_many_arguments)]
    fn joseph<const M: usize>(
        &self,
        dz0: &SVec<M>,
        dz: &Outer<M, N>,
        dx: &[SVec<N>],
        pxz: &SMat<N, M>,
        r: &SMat<M, M>,
        g: &super::check::Gather<M>,
        (ls, inv_s): (&SMat<M, M>, &SVec<M>),
        b: &SMat<N, M>,
        lp: &SMat<N, N>,
    ) -> SMat<N, N> {
        let k = g.k;
        // K = Σxz S⁻¹ = B L_S⁻¹: row i of K solves L_Sᵀ kᵢᵀ = bᵢᵀ
        let mut gain = *b;
        for row in &mut gain {
            solve_upper_t_in_place(ls, inv_s, k, row);
        }
        // H̃ = Σxzᵀ Σ⁻¹: row a solves Σ h̃ₐᵀ = column a of Σxz, with sigma()'s factor of Σ
        let inv_p = inverse_diagonal(lp, N);
        let mut ht = [[0.0; N]; M];
        for (a, row) in ht.iter_mut().enumerate().take(k) {
            *row = std::array::from_fn(|i| pxz[i][g.at(a)]);
            solve_lower_in_place(lp, &inv_p, N, row);
            solve_upper_t_in_place(lp, &inv_p, N, row);
        }
        // what the linearisation leaves at each sigma point (the centre's dx is 0)
        let fit = |dz: &SVec<M>, dx: &SVec<N>| -> SVec<M> {
            std::array::from_fn(|a| dz[a] - (0..N).map(|i| ht[a][i] * dx[i]).sum::<f64>())
        };
        let mut rest = [[[0.0; M]; N]; 2];
        for (j, d) in dx.iter().enumerate() {
            rest[j / N][j % N] = fit(&dz[j / N][j % N], d);
        }
        let lambda = spread_symmetric(dz0, rest.as_flattened(), &self.w);
        let rt: SMat<M, M> = std::array::from_fn(|a| std::array::from_fn(|b| r[a][b] + lambda[a][b]));
        let kh = mul(&gain, &ht);
        let ikh: SMat<N, N> =
            std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j)) - kh[i][j]));
        let p1 = mul_t_symmetric(&mul(&ikh, &self.cov), &ikh);
        let p2 = mul_t_symmetric(&mul(&gain, &rt), &gain);
        add(&p1, &p2)
    }
}

/// `true` when `back`, the offset recovered from a sigma point, is the offset `d` it was
/// made from, to rounding at the scale of the mean `m`.
#[inline(always)]
pub(crate) fn round_trips(back: f64, d: f64, m: f64) -> bool {
    (back - d).abs() <= 1e-9 * (d.abs() + m.abs()) + f64::MIN_POSITIVE
}

/// The UKF's covariances must be positive definite (the next sigma points need their
/// factor): `Σ − K S Kᵀ` is a difference, which a very precise measurement of a wide prior
/// can cancel to a negative variance, and a negative centre weight can make a predicted
/// covariance indefinite (found in review). Reported, never returned.
fn positive_definite<const N: usize>(what: &'static str, cov: &SMat<N, N>) -> Result<()> {
    let mut l = *cov;
    cholesky_in_place(&mut l, N).map_err(|e| KalmanError::from(e.named(what)))
}

/// `g` of every outer point (plain loops: `array::from_fn` over closures that call the
/// models was not inlined, and cost a tenth of a step).
#[inline(always)]
fn map_outer<const D: usize, const E: usize, const N: usize>(
    pts: &Outer<D, N>,
    mut g: impl FnMut(&SVec<D>) -> SVec<E>,
) -> Outer<E, N> {
    let mut out = [[[0.0; E]; N]; 2];
    for s in 0..2 {
        for j in 0..N {
            out[s][j] = g(&pts[s][j]);
        }
    }
    out
}

/// `Σ_i W^c_i a_i b_iᵀ` over a centre and the outer points.
fn spread<const R: usize, const C: usize>(
    a0: &SVec<R>,
    b0: &SVec<C>,
    a: &[SVec<R>],
    b: &[SVec<C>],
    w: &SigmaWeights,
) -> SMat<R, C> {
    std::array::from_fn(|i| std::array::from_fn(|j| outer_entry(a0, b0, a, b, w, i, j)))
}

/// `Σ_i W^c_i d_i d_iᵀ`: the upper triangle computed and mirrored, exactly symmetric.
fn spread_symmetric<const D: usize>(d0: &SVec<D>, d: &[SVec<D>], w: &SigmaWeights) -> SMat<D, D> {
    let mut out = [[0.0; D]; D];
    for i in 0..D {
        for j in i..D {
            out[i][j] = outer_entry(d0, d0, d, d, w, i, j);
            out[j][i] = out[i][j];
        }
    }
    out
}

#[inline(always)]
fn outer_entry<const R: usize, const C: usize>(
    a0: &SVec<R>,
    b0: &SVec<C>,
    a: &[SVec<R>],
    b: &[SVec<C>],
    w: &SigmaWeights,
    i: usize,
    j: usize,
) -> f64 {
    let mut outer = 0.0;
    for (ai, bi) in a.iter().zip(b) {
        outer += ai[i] * bi[j];
    }
    w.cov_center * a0[i] * b0[j] + w.other * outer
}
