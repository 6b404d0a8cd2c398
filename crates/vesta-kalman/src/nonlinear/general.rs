//! The extended and unscented filters on the general path: faer matrices, sizes known at
//! run time (a state that grows with the map, say), as [`crate::KalmanFilter`] is for the
//! linear filter. The updates run `vesta-estimate`'s conditioning:
//! [`vesta_estimate::condition_linear`] with `C = H` for the EKF (the code of
//! [`crate::KalmanFilter::update`]), [`JointGaussian::condition_residual`] on the
//! sigma points' joint for the UKF.

use super::dual::{Dual, Real};
use super::model::{MeasurementModel, ProcessModel, wrap_angle};
use super::ukf::{SigmaPoints, SigmaWeights};
use crate::error::check_len;
use crate::{Innovation, KalmanError, Result, StateEstimate};
use std::marker::PhantomData;
use vesta_estimate::{CovarianceForm, EstimateError, Gaussian, JointGaussian, condition_linear};
use vesta_linalg::faer::{Col, ColRef, Mat, MatRef};
use vesta_linalg::{Cholesky, LinalgError, SYMMETRY_TOL, congruence, symmetrize};

/// [`super::Manifold`] on the general path: states and measurements as slices of a
/// length known at run time.
pub trait DynManifold {
    /// `a ⊖ b`.
    fn difference(&self, a: &[f64], b: &[f64]) -> Vec<f64>;
    /// `x ⊕ dx`.
    fn add(&self, x: &[f64], dx: &[f64]) -> Vec<f64>;
    /// The weighted mean of `points` (the weights sum to 1; the first point is the
    /// centre). The default is the mean in the chart at the centre,
    /// `c ⊕ Σ w_i (p_i ⊖ c)`.
    fn mean(&self, points: &[Vec<f64>], weights: &[f64]) -> Vec<f64> {
        let Some(c) = points.first() else { return Vec::new() };
        let mut t = vec![0.0; c.len()];
        for (p, w) in points.iter().zip(weights) {
            for (ti, di) in t.iter_mut().zip(self.difference(p, c)) {
                *ti += w * di;
            }
        }
        self.add(c, &t)
    }
}

/// Plain vectors on the general path: `a − b`, `x + dx`, `Σ w_i p_i` (a type of its own
/// rather than [`super::Vector`], so that a file using both paths calls each
/// unambiguously).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DynVector;

impl DynManifold for DynVector {
    fn difference(&self, a: &[f64], b: &[f64]) -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x - y).collect()
    }
    fn add(&self, x: &[f64], dx: &[f64]) -> Vec<f64> {
        x.iter().zip(dx).map(|(x, d)| x + d).collect()
    }
    /// `c + Σ_{i≥1} w_i (p_i − c)`, `c` the first point, as [`super::Vector`] computes it.
    fn mean(&self, points: &[Vec<f64>], weights: &[f64]) -> Vec<f64> {
        let Some(c) = points.first() else { return Vec::new() };
        let mut t = vec![0.0; c.len()];
        for (p, w) in points.iter().zip(weights).skip(1) {
            for ((ti, pi), ci) in t.iter_mut().zip(p).zip(c) {
                *ti += w * (pi - ci);
            }
        }
        c.iter().zip(t).map(|(ci, ti)| ci + ti).collect()
    }
}

/// [`super::Angles`] on the general path: the components marked `true` are angles,
/// wrapped to `(−π, π]` and averaged by the circular mean. Components past the mask's
/// length are plain.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DynAngles {
    angle: Vec<bool>,
}

impl DynAngles {
    /// The components marked `true` are angles.
    pub fn new(angle: Vec<bool>) -> Self {
        Self { angle }
    }

    fn is_angle(&self, i: usize) -> bool {
        self.angle.get(i).copied().unwrap_or(false)
    }
}

impl DynManifold for DynAngles {
    fn difference(&self, a: &[f64], b: &[f64]) -> Vec<f64> {
        let d = a.iter().zip(b).map(|(x, y)| x - y);
        d.enumerate().map(|(i, v)| if self.is_angle(i) { wrap_angle(v) } else { v }).collect()
    }
    fn add(&self, x: &[f64], dx: &[f64]) -> Vec<f64> {
        let s = x.iter().zip(dx).map(|(x, d)| x + d);
        s.enumerate().map(|(i, v)| if self.is_angle(i) { wrap_angle(v) } else { v }).collect()
    }
    /// As [`super::Angles`]'s mean: the circular mean about the first point, or the chart
    /// mean there when the resultant points away from it.
    fn mean(&self, points: &[Vec<f64>], weights: &[f64]) -> Vec<f64> {
        let Some(c) = points.first() else { return Vec::new() };
        let w0 = weights.first().copied().unwrap_or(0.0);
        let d = c.len();
        let (mut t, mut s, mut k) = (vec![0.0; d], vec![0.0; d], vec![w0; d]);
        let mut chart = vec![0.0; d];
        for (p, w) in points.iter().zip(weights).skip(1) {
            for (i, (pi, ci)) in p.iter().zip(c).enumerate() {
                if self.is_angle(i) {
                    let di = wrap_angle(pi - ci);
                    let (si, co) = di.sin_cos();
                    s[i] += w * si;
                    k[i] += w * co;
                    chart[i] += w * di;
                } else {
                    t[i] += w * (pi - ci);
                }
            }
        }
        (0..d)
            .map(|i| match (self.is_angle(i), k[i] > 0.0) {
                (false, _) => c[i] + t[i],
                (true, true) => wrap_angle(c[i] + s[i].atan2(k[i])),
                (true, false) => wrap_angle(c[i] + chart[i]),
            })
            .collect()
    }
}

/// [`ProcessModel`] on the general path: `x_{k+1} = f(x_k, u_k, Δt) + w_k` with sizes
/// known at run time. `f` is written on a generic scalar, so the EKF differentiates it on
/// dual numbers (one evaluation per state) unless [`DynProcessModel::jacobian`] gives `F`.
/// The filters check every length and shape a model returns.
pub trait DynProcessModel {
    /// The number of states `n`.
    fn state_dim(&self) -> usize;
    /// The number of inputs `p` (0 for none).
    fn input_dim(&self) -> usize {
        0
    }
    /// `f(x, u, Δt)`, of length `n`.
    fn f<S: Real>(&self, x: &[S], u: &[f64], dt: f64) -> Vec<S>;
    /// `Q(x, u, Δt)`, `n × n`.
    fn noise(&self, x: &[f64], u: &[f64], dt: f64) -> Mat<f64>;
    /// `F = ∂f/∂x` (`n × n`), or `None` (the default) to differentiate `f`.
    fn jacobian(&self, x: &[f64], u: &[f64], dt: f64) -> Option<Mat<f64>> {
        let _ = (x, u, dt);
        None
    }
}

/// [`MeasurementModel`] on the general path: `y = h(x) + v` with sizes known at run time,
/// with the space its measurements live in.
pub trait DynMeasurementModel {
    /// The number of states `n`.
    fn state_dim(&self) -> usize;
    /// The number of measurement components `m`.
    fn measurement_dim(&self) -> usize;
    /// `h(x)`, of length `m`.
    fn h<S: Real>(&self, x: &[S]) -> Vec<S>;
    /// `R(x)`, `m × m`.
    fn noise(&self, x: &[f64]) -> Mat<f64>;
    /// `H = ∂h/∂x` (`m × n`), or `None` (the default) to differentiate `h`.
    fn jacobian(&self, x: &[f64]) -> Option<Mat<f64>> {
        let _ = x;
        None
    }
    /// `y ⊖ ŷ`; the default is `y − ŷ`.
    fn residual(&self, y: &[f64], predicted: &[f64]) -> Vec<f64> {
        DynVector.difference(y, predicted)
    }
    /// The weighted mean of predicted measurements; the default is `Σ w_i ŷ_i`.
    fn mean(&self, points: &[Vec<f64>], weights: &[f64]) -> Vec<f64> {
        DynVector.mean(points, weights)
    }
}

/// A fixed-size model on the general path: `AsDyn::<_, N, P>::new(model)` for a
/// [`ProcessModel<N, P>`], `AsDyn::<_, N, M>::new(model)` for a
/// [`MeasurementModel<N, M>`] (and so the ready-made [`super::Unicycle`] and
/// [`super::RangeBearing`] on [`Ekf`] and [`Ukf`]).
#[derive(Clone, Copy, Debug)]
pub struct AsDyn<T, const N: usize, const K: usize> {
    model: T,
    sizes: PhantomData<([(); N], [(); K])>,
}

impl<T, const N: usize, const K: usize> AsDyn<T, N, K> {
    /// The adapter.
    pub fn new(model: T) -> Self {
        Self { model, sizes: PhantomData }
    }

    /// The model adapted.
    pub fn model(&self) -> &T {
        &self.model
    }
}

/// A slice as an array: entries past its end are `zero` (the filters check every length
/// before they call a model, so only a direct call with a short slice sees the padding).
fn array<S: Copy, const D: usize>(x: &[S], zero: S) -> [S; D] {
    std::array::from_fn(|i| x.get(i).copied().unwrap_or(zero))
}

impl<T: ProcessModel<N, P>, const N: usize, const P: usize> DynProcessModel for AsDyn<T, N, P> {
    fn state_dim(&self) -> usize {
        N
    }
    fn input_dim(&self) -> usize {
        P
    }
    fn f<S: Real>(&self, x: &[S], u: &[f64], dt: f64) -> Vec<S> {
        self.model.f(&array::<S, N>(x, S::from_f64(0.0)), &array::<f64, P>(u, 0.0), dt).to_vec()
    }
    fn noise(&self, x: &[f64], u: &[f64], dt: f64) -> Mat<f64> {
        vesta_linalg::small::to_faer(&self.model.noise(&array(x, 0.0), &array(u, 0.0), dt))
    }
    fn jacobian(&self, x: &[f64], u: &[f64], dt: f64) -> Option<Mat<f64>> {
        Some(vesta_linalg::small::to_faer(&self.model.jacobian(&array(x, 0.0), &array(u, 0.0), dt).1))
    }
}

impl<T: MeasurementModel<N, M>, const N: usize, const M: usize> DynMeasurementModel for AsDyn<T, N, M> {
    fn state_dim(&self) -> usize {
        N
    }
    fn measurement_dim(&self) -> usize {
        M
    }
    fn h<S: Real>(&self, x: &[S]) -> Vec<S> {
        self.model.h(&array::<S, N>(x, S::from_f64(0.0))).to_vec()
    }
    fn noise(&self, x: &[f64]) -> Mat<f64> {
        vesta_linalg::small::to_faer(&self.model.noise(&array(x, 0.0)))
    }
    fn jacobian(&self, x: &[f64]) -> Option<Mat<f64>> {
        Some(vesta_linalg::small::to_faer(&self.model.jacobian(&array(x, 0.0)).1))
    }
    fn residual(&self, y: &[f64], predicted: &[f64]) -> Vec<f64> {
        self.model.residual(&array(y, 0.0), &array(predicted, 0.0)).to_vec()
    }
    fn mean(&self, points: &[Vec<f64>], weights: &[f64]) -> Vec<f64> {
        // the fixed trait's weighted points: a centre and the others sharing one weight
        let Some(first) = points.first() else { return Vec::new() };
        let others: Vec<[f64; M]> = points[1..].iter().map(|p| array(p, 0.0)).collect();
        let center = array(first, 0.0);
        let w_other = weights.get(1).copied().unwrap_or(0.0);
        let w_center = weights.first().copied().unwrap_or(1.0);
        let wp = super::WeightedPoints::new(&center, &others, w_center, w_other);
        self.model.mean(&wp).to_vec()
    }
}

fn check_slice(what: &'static str, v: &[f64]) -> Result<()> {
    super::check::check_vec(what, v)
}

fn check_shape(rows: &'static str, cols: &'static str, n: usize, m: usize, a: MatRef<'_, f64>) -> Result<()> {
    check_len(rows, n, a.nrows())?;
    check_len(cols, m, a.ncols())
}

/// A noise covariance a model returned: its shape, finite, symmetric within
/// [`SYMMETRY_TOL`] (then made exactly so), a non-negative diagonal.
fn check_noise(
    what: &'static str,
    rows: &'static str,
    cols: &'static str,
    n: usize,
    mut q: Mat<f64>,
) -> Result<Mat<f64>> {
    check_shape(rows, cols, n, n, q.as_ref())?;
    vesta_linalg::check_finite(q.as_ref()).map_err(|e| e.named(what))?;
    for i in 0..n {
        if q[(i, i)] < 0.0 {
            return Err(KalmanError::Estimate(EstimateError::NegativeVariance {
                what,
                index: i,
                value: q[(i, i)],
            }));
        }
    }
    vesta_linalg::check_symmetric(q.as_ref(), SYMMETRY_TOL).map_err(|e| e.named(what))?;
    symmetrize(q.as_mut())?;
    Ok(q)
}

/// `g(x)` and `∂g/∂x` (`m × n`) by `n` evaluations on dual numbers (one direction each).
fn differentiate(g: impl Fn(&[Dual<1>]) -> Vec<Dual<1>>, x: &[f64], m: usize) -> Result<Mat<f64>> {
    let mut jac = Mat::zeros(m, x.len());
    for j in 0..x.len() {
        let xd: Vec<Dual<1>> = x
            .iter()
            .enumerate()
            .map(|(i, &v)| if i == j { Dual::variable(v, 0) } else { Dual::from_f64(v) })
            .collect();
        let out = g(&xd);
        check_len("length of the model's output", m, out.len())?;
        for (i, o) in out.iter().enumerate() {
            jac[(i, j)] = o.du[0];
        }
    }
    Ok(jac)
}

/// The input as a slice: `None` is zeros of the model's input size.
fn input_of(p: usize, u: Option<ColRef<'_, f64>>) -> Result<Vec<f64>> {
    match u {
        None => Ok(vec![0.0; p]),
        Some(u) => {
            check_len("control input u", p, u.nrows())?;
            let u: Vec<f64> = u.iter().copied().collect();
            check_slice("control input u", &u)?;
            Ok(u)
        }
    }
}

/// `f(x)`, checked, and `F` (given or differentiated), checked.
fn process_step<F: DynProcessModel>(
    model: &F,
    x: &[f64],
    u: &[f64],
    dt: f64,
) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = x.len();
    let fx = model.f(x, u, dt);
    check_len("length of f(x, u, dt)", n, fx.len())?;
    check_slice("process model f(x, u, dt)", &fx)?;
    let jac = match model.jacobian(x, u, dt) {
        Some(j) => j,
        None => differentiate(|d| model.f(d, u, dt), x, n)?,
    };
    check_shape("rows of the Jacobian F", "columns of the Jacobian F", n, n, jac.as_ref())?;
    vesta_linalg::check_finite(jac.as_ref()).map_err(|e| e.named("Jacobian F of the process model"))?;
    Ok((fx, jac))
}

/// `h(x)`, checked, and `H` (given or differentiated), checked.
fn measurement_step<H: DynMeasurementModel>(model: &H, x: &[f64], m: usize) -> Result<(Vec<f64>, Mat<f64>)> {
    let hx = model.h(x);
    check_len("length of h(x)", m, hx.len())?;
    check_slice("measurement model h(x)", &hx)?;
    let jac = match model.jacobian(x) {
        Some(j) => j,
        None => differentiate(|d| model.h(d), x, m)?,
    };
    check_shape("rows of the Jacobian H", "columns of the Jacobian H", m, x.len(), jac.as_ref())?;
    vesta_linalg::check_finite(jac.as_ref()).map_err(|e| e.named("Jacobian H of the measurement model"))?;
    Ok((hx, jac))
}

/// A user's manifold, each output's length checked against the state's.
struct Checked<'a, S>(&'a S, usize);

impl<S: DynManifold> Checked<'_, S> {
    fn difference(&self, a: &[f64], b: &[f64]) -> Result<Vec<f64>> {
        let v = self.0.difference(a, b);
        check_len("length of the manifold's difference a ⊖ b", self.1, v.len())?;
        Ok(v)
    }
    fn add(&self, x: &[f64], dx: &[f64]) -> Result<Vec<f64>> {
        let v = self.0.add(x, dx);
        check_len("length of the manifold's sum x ⊕ dx", self.1, v.len())?;
        Ok(v)
    }
    fn mean(&self, points: &[Vec<f64>], weights: &[f64]) -> Result<Vec<f64>> {
        let v = self.0.mean(points, weights);
        check_len("length of the manifold's mean", self.1, v.len())?;
        Ok(v)
    }
}

/// Sigma points (the centre first), the weights of the mean, those of the covariance.
type SigmaSet = (Vec<Vec<f64>>, Vec<f64>, Vec<f64>);

fn overflow(what: &'static str) -> KalmanError {
    LinalgError::Overflow { what }.into()
}

/// The present components of `y` (`None` absent) and their values, `NonFinite` for a NaN.
fn present_of(y: &[Option<f64>]) -> Result<(Vec<bool>, Vec<f64>)> {
    let values: Vec<f64> = y.iter().map(|v| v.unwrap_or(0.0)).collect();
    check_slice("measurement y", &values)?;
    Ok((y.iter().map(Option::is_some).collect(), values))
}

/// `μ ⊕ 0` on a manifold, checked.
fn on_space<T: DynManifold>(space: &T, mean: ColRef<'_, f64>) -> Result<Col<f64>> {
    let x: Vec<f64> = mean.iter().copied().collect();
    let m = Checked(space, x.len()).add(&x, &vec![0.0; x.len()])?;
    check_slice("mean on the manifold", &m)?;
    Ok(Col::from_fn(m.len(), |i| m[i]))
}

/// The errors of the conditioning code in the fixed filters' words: `Σyy` is the
/// innovation covariance `S`, and since every input was checked finite, anything
/// non-finite inside is an overflow of the posterior or the innovation statistics (found
/// in review: four names for one failure across the four filters).
fn innovation_named(e: EstimateError) -> KalmanError {
    match e {
        EstimateError::Linalg(LinalgError::NotPositiveDefinite { index, .. }) => {
            LinalgError::NotPositiveDefinite { what: "innovation covariance S", index }.into()
        }
        EstimateError::Linalg(LinalgError::Overflow { .. } | LinalgError::NonFinite { .. }) => {
            overflow("posterior or innovation statistics")
        }
        other => other.into(),
    }
}

/// A covariance the UKF returns must be positive definite (see
/// [`super::FixedUkf`]'s docs): reported, never returned.
fn positive_definite(what: &'static str, cov: MatRef<'_, f64>) -> Result<()> {
    Cholesky::from_symmetric(cov).map(|_| ()).map_err(|e| e.named(what).into())
}

/// The extended Kalman filter on the general path: the equations of [`super::FixedEkf`]
/// (see there), with faer matrices and sizes known at run time, taking
/// [`DynProcessModel`]s and [`DynMeasurementModel`]s. Its update is the linear filter's
/// ([`vesta_estimate::condition_linear`], the Joseph form by default) applied to the
/// residual `y ⊖ h(μ)` with `C = H`; an iterated option as [`super::FixedEkf::with_iterations`].
#[derive(Clone, Debug)]
pub struct Ekf<S = DynVector> {
    state: StateEstimate,
    form: CovarianceForm,
    space: S,
    iterations: usize,
    tolerance: f64,
}

impl Ekf<DynVector> {
    /// Starts from the prior, on plain vectors, with the Joseph form.
    pub fn new(prior: &Gaussian) -> Self {
        Self {
            state: StateEstimate { mean: prior.mean().to_owned(), cov: prior.cov().to_owned() },
            form: CovarianceForm::default(),
            space: DynVector,
            iterations: 1,
            tolerance: 0.0,
        }
    }
}

impl<S: DynManifold> Ekf<S> {
    /// The same filter on the manifold `space`; the mean is put on it (`μ ⊕ 0`).
    ///
    /// # Errors
    /// [`KalmanError::Linalg`]: `DimensionMismatch` when the manifold's `add` returns a
    /// vector of another length, `NonFinite` when it returns a NaN.
    pub fn with_space<T: DynManifold>(self, space: T) -> Result<Ekf<T>> {
        let mean = on_space(&space, self.state.mean.as_ref())?;
        let state = StateEstimate { mean, cov: self.state.cov };
        Ok(Ekf { state, form: self.form, space, iterations: self.iterations, tolerance: self.tolerance })
    }

    /// The same filter with another covariance form.
    #[must_use]
    pub fn with_form(mut self, form: CovarianceForm) -> Self {
        self.form = form;
        self
    }

    /// The iterated EKF, as [`super::FixedEkf::with_iterations`].
    ///
    /// # Errors
    /// As [`super::FixedEkf::with_iterations`].
    pub fn with_iterations(mut self, max_iterations: usize, tolerance: f64) -> Result<Self> {
        super::check::check_iterations(max_iterations, tolerance)?;
        (self.iterations, self.tolerance) = (max_iterations, tolerance);
        Ok(self)
    }

    /// The covariance form in use.
    pub fn form(&self) -> CovarianceForm {
        self.form
    }

    /// The state's manifold.
    pub fn space(&self) -> &S {
        &self.space
    }

    /// The current mean.
    pub fn mean(&self) -> ColRef<'_, f64> {
        self.state.mean.as_ref()
    }

    /// The current covariance.
    pub fn cov(&self) -> MatRef<'_, f64> {
        self.state.cov.as_ref()
    }

    /// The current estimate.
    pub fn state(&self) -> &StateEstimate {
        &self.state
    }

    /// Prediction through the model with the input `u` (`None`: zeros) over `dt`.
    ///
    /// # Errors
    /// As [`super::FixedEkf::predict`], and `DimensionMismatch` for a model of another
    /// state size, an input of the wrong length, or a model returning a value, a Jacobian
    /// or a `Q` of the wrong shape (`"length of f(x, u, dt)"`, `"rows of the Jacobian F"`,
    /// `"rows of Q"`, …). The estimate is then left as it was.
    pub fn predict<F: DynProcessModel>(
        &mut self,
        model: &F,
        u: Option<ColRef<'_, f64>>,
        dt: f64,
    ) -> Result<()> {
        self.predict_cross(model, u, dt).map(|_| ())
    }

    /// [`Ekf::predict`], returning `Cov(x_k, x_{k+1}) = Σ Fᵀ` (for the smoother).
    pub(crate) fn predict_cross<F: DynProcessModel>(
        &mut self,
        model: &F,
        u: Option<ColRef<'_, f64>>,
        dt: f64,
    ) -> Result<Mat<f64>> {
        let n = self.state.mean.nrows();
        check_len("state of the process model", n, model.state_dim())?;
        let u = input_of(model.input_dim(), u)?;
        check_slice("time step dt", &[dt])?;
        let x: Vec<f64> = self.state.mean.iter().copied().collect();
        let (fx, jac) = process_step(model, &x, &u, dt)?;
        let q = check_noise("process noise Q", "rows of Q", "columns of Q", n, model.noise(&x, &u, dt))?;
        let sp = Checked(&self.space, n);
        let mean = sp.add(&fx, &vec![0.0; n])?;
        check_slice("process model f(x, u, dt)", &mean)?;
        let mut cov = congruence(jac.as_ref(), self.state.cov.as_ref())
            .map_err(|_| overflow("predicted covariance"))?
            + q;
        symmetrize(cov.as_mut())?;
        if vesta_linalg::check_finite(cov.as_ref()).is_err() {
            return Err(overflow("predicted covariance"));
        }
        let cross = &self.state.cov * jac.transpose();
        if vesta_linalg::check_finite(cross.as_ref()).is_err() {
            return Err(overflow("cross-covariance"));
        }
        self.state = StateEstimate { mean: Col::from_fn(n, |i| mean[i]), cov };
        Ok(cross)
    }

    /// Update with a whole measurement.
    ///
    /// # Errors
    /// As [`super::FixedEkf::update`], and `DimensionMismatch` for a model of another
    /// state size, a measurement of the wrong length, or a model returning a value, a
    /// Jacobian or an `R` of the wrong shape (`"length of h(x)"`, `"rows of the Jacobian
    /// H"`, `"rows of R"`, …).
    pub fn update<H: DynMeasurementModel>(&mut self, model: &H, y: ColRef<'_, f64>) -> Result<Innovation> {
        check_len("measurement y", model.measurement_dim(), y.nrows())?;
        let y: Vec<Option<f64>> = y.iter().map(|&v| Some(v)).collect();
        let (present, values) = present_of(&y)?;
        self.update_mask(model, &values, present)
    }

    /// Update with some components absent (`None`); `Ok(None)` with none present.
    ///
    /// # Errors
    /// As [`Ekf::update`].
    pub fn update_partial<H: DynMeasurementModel>(
        &mut self,
        model: &H,
        y: &[Option<f64>],
    ) -> Result<Option<Innovation>> {
        check_len("measurement y", model.measurement_dim(), y.len())?;
        let (present, values) = present_of(y)?;
        if !present.contains(&true) {
            return Ok(None);
        }
        self.update_mask(model, &values, present).map(Some)
    }

    fn update_mask<H: DynMeasurementModel>(
        &mut self,
        model: &H,
        y: &[f64],
        present: Vec<bool>,
    ) -> Result<Innovation> {
        let n = self.state.mean.nrows();
        let m = model.measurement_dim();
        check_len("state of the measurement model", n, model.state_dim())?;
        let mu: Vec<f64> = self.state.mean.iter().copied().collect();
        let r = check_noise("measurement noise R", "rows of R", "columns of R", m, model.noise(&mu))?;
        let idx: Vec<usize> = (0..m).filter(|&i| present[i]).collect();
        let k = idx.len();
        let rk = Mat::from_fn(k, k, |a, b| r[(idx[a], idx[b])]);
        let zero = Col::<f64>::zeros(n);
        let (mut x, mut first, mut cov) = (mu.clone(), None, self.state.cov.clone());
        for it in 0..self.iterations {
            let (yhat, jac) = measurement_step(model, &x, m)?;
            let yfull: Vec<f64> = (0..m).map(|i| if present[i] { y[i] } else { yhat[i] }).collect();
            let mut e = model.residual(&yfull, &yhat);
            check_len("length of the measurement residual", m, e.len())?;
            check_slice("measurement residual", &e)?;
            if it > 0 {
                let d = Checked(&self.space, n).difference(&mu, &x)?;
                for (i, ei) in e.iter_mut().enumerate() {
                    *ei -= (0..n).map(|j| jac[(i, j)] * d[j]).sum::<f64>();
                }
            }
            let hk = Mat::from_fn(k, n, |a, j| jac[(idx[a], j)]);
            let ek = Col::from_fn(k, |a| e[idx[a]]);
            let u = condition_linear(
                zero.as_ref(),
                self.state.cov.as_ref(),
                hk.as_ref(),
                rk.as_ref(),
                ek.as_ref(),
                self.form,
            )
            .map_err(innovation_named)?;
            let dx: Vec<f64> = u.mean.iter().copied().collect();
            let next = Checked(&self.space, n).add(&mu, &dx)?;
            if first.is_none() {
                let mut residual = Col::zeros(m);
                for (a, &i) in idx.iter().enumerate() {
                    residual[i] = ek[a];
                }
                first = Some(Innovation {
                    present: present.clone(),
                    residual,
                    cov: u.innovation_cov,
                    nis: u.nis,
                    log_det: u.log_det,
                });
            }
            let step = Checked(&self.space, n).difference(&next, &x)?;
            x = next;
            cov = u.cov;
            let converged = (0..n).all(|j| step[j].abs() <= self.tolerance * cov[(j, j)].sqrt());
            if converged {
                break;
            }
        }
        let inn = first.expect("at least one iteration");
        if !x.iter().all(|v| v.is_finite()) {
            return Err(overflow("posterior or innovation statistics"));
        }
        self.state = StateEstimate { mean: Col::from_fn(n, |i| x[i]), cov };
        Ok(inn)
    }
}

/// The unscented Kalman filter on the general path: the equations of
/// [`super::FixedUkf`] (see there; sigma points drawn again for each update), with faer
/// matrices and sizes known at run time. Its update conditions the sigma points' joint
/// Gaussian of state and measurement with [`JointGaussian::condition_residual`], the
/// code of Problem 3's conditioning.
#[derive(Clone, Debug)]
pub struct Ukf<S = DynVector> {
    state: StateEstimate,
    space: S,
    points: SigmaPoints,
    w: SigmaWeights,
    form: CovarianceForm,
}

impl Ukf<DynVector> {
    /// Starts from the prior, on plain vectors, with the sigma points `points`.
    ///
    /// # Errors
    /// As [`SigmaPoints::weights`].
    pub fn new(prior: &Gaussian, points: SigmaPoints) -> Result<Self> {
        let w = points.weights(prior.dim())?;
        Ok(Self {
            state: StateEstimate { mean: prior.mean().to_owned(), cov: prior.cov().to_owned() },
            space: DynVector,
            points,
            w,
            form: CovarianceForm::default(),
        })
    }
}

impl<S: DynManifold> Ukf<S> {
    /// The same filter on the manifold `space`; the mean is put on it (`μ ⊕ 0`).
    ///
    /// # Errors
    /// As [`Ekf::with_space`].
    pub fn with_space<T: DynManifold>(self, space: T) -> Result<Ukf<T>> {
        let mean = on_space(&space, self.state.mean.as_ref())?;
        let state = StateEstimate { mean, cov: self.state.cov };
        Ok(Ukf { state, space, points: self.points, w: self.w, form: self.form })
    }

    /// The same filter with another covariance form for the update, as
    /// [`super::FixedUkf::with_form`] (the Joseph form through the sigma points'
    /// statistical linearisation by default).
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
    pub fn mean(&self) -> ColRef<'_, f64> {
        self.state.mean.as_ref()
    }

    /// The current covariance.
    pub fn cov(&self) -> MatRef<'_, f64> {
        self.state.cov.as_ref()
    }

    /// The current estimate.
    pub fn state(&self) -> &StateEstimate {
        &self.state
    }

    /// The state's manifold.
    pub fn space(&self) -> &S {
        &self.space
    }

    /// The sigma-point set.
    pub fn sigma_points(&self) -> SigmaPoints {
        self.points
    }

    /// The `2n + 1` sigma points of the current estimate, the centre first, and the
    /// weights of the mean and of the covariance.
    fn sigma(&self) -> Result<SigmaSet> {
        let n = self.state.mean.nrows();
        let chol = Cholesky::new(self.state.cov.as_ref())
            .map_err(|e| e.named("covariance Σ for the sigma points"))?;
        let l = chol.l();
        let mu: Vec<f64> = self.state.mean.iter().copied().collect();
        let mut pts = Vec::with_capacity(2 * n + 1);
        pts.push(mu.clone());
        for sign in [1.0, -1.0] {
            for j in 0..n {
                let col: Vec<f64> = (0..n).map(|i| sign * self.w.scale * l[(i, j)]).collect();
                let sp = Checked(&self.space, n);
                let p = sp.add(&mu, &col)?;
                let back = sp.difference(&p, &mu)?;
                if let Some(index) = (0..n).find(|&i| !super::ukf::round_trips(back[i], col[i], mu[i])) {
                    return Err(KalmanError::SigmaPointsWrap { index, offset: col[index] });
                }
                pts.push(p);
            }
        }
        let mut wm = vec![self.w.other; 2 * n + 1];
        let mut wc = wm.clone();
        (wm[0], wc[0]) = (self.w.mean_center, self.w.cov_center);
        Ok((pts, wm, wc))
    }

    /// Prediction through the model with the input `u` (`None`: zeros) over `dt`.
    ///
    /// # Errors
    /// As [`super::FixedUkf::predict`], and `DimensionMismatch` for a model of another
    /// state size, an input of the wrong length, or a model returning a value or a `Q` of
    /// the wrong shape. The estimate is then left as it was.
    pub fn predict<F: DynProcessModel>(
        &mut self,
        model: &F,
        u: Option<ColRef<'_, f64>>,
        dt: f64,
    ) -> Result<()> {
        self.predict_cross(model, u, dt).map(|_| ())
    }

    /// [`Ukf::predict`], returning `Cov(x_k, x_{k+1}) = Σ_i W^c_i (χ_i ⊖ μ)(Y_i ⊖ μ⁻)ᵀ`
    /// (for the smoother).
    pub(crate) fn predict_cross<F: DynProcessModel>(
        &mut self,
        model: &F,
        u: Option<ColRef<'_, f64>>,
        dt: f64,
    ) -> Result<Mat<f64>> {
        let n = self.state.mean.nrows();
        check_len("state of the process model", n, model.state_dim())?;
        let u = input_of(model.input_dim(), u)?;
        check_slice("time step dt", &[dt])?;
        let (chi, wm, wc) = self.sigma()?;
        let mu: Vec<f64> = self.state.mean.iter().copied().collect();
        let q = check_noise("process noise Q", "rows of Q", "columns of Q", n, model.noise(&mu, &u, dt))?;
        let mut ys = Vec::with_capacity(chi.len());
        for c in &chi {
            let y = model.f(c, &u, dt);
            check_len("length of f(x, u, dt)", n, y.len())?;
            check_slice("process model f(x, u, dt)", &y)?;
            ys.push(y);
        }
        let sp = Checked(&self.space, n);
        let mean = sp.mean(&ys, &wm)?;
        check_slice("predicted mean", &mean)?;
        let ds = ys.iter().map(|y| sp.difference(y, &mean)).collect::<Result<Vec<_>>>()?;
        let mut cov = Mat::from_fn(n, n, |i, j| {
            q[(i, j)] + ds.iter().zip(&wc).map(|(d, w)| w * d[i] * d[j]).sum::<f64>()
        });
        symmetrize(cov.as_mut())?;
        if vesta_linalg::check_finite(cov.as_ref()).is_err() {
            return Err(overflow("predicted covariance"));
        }
        positive_definite("predicted covariance", cov.as_ref())?;
        let dx = chi.iter().map(|c| sp.difference(c, &mu)).collect::<Result<Vec<_>>>()?;
        let cross = Mat::from_fn(n, n, |i, j| {
            dx.iter().zip(&ds).zip(&wc).map(|((a, b), w)| w * a[i] * b[j]).sum::<f64>()
        });
        if vesta_linalg::check_finite(cross.as_ref()).is_err() {
            return Err(overflow("cross-covariance"));
        }
        self.state = StateEstimate { mean: Col::from_fn(n, |i| mean[i]), cov };
        Ok(cross)
    }

    /// Update with a whole measurement.
    ///
    /// # Errors
    /// As [`super::FixedUkf::update`], and `DimensionMismatch` for a model of another
    /// state size, a measurement of the wrong length, or a model returning a value or an
    /// `R` of the wrong shape.
    pub fn update<H: DynMeasurementModel>(&mut self, model: &H, y: ColRef<'_, f64>) -> Result<Innovation> {
        check_len("measurement y", model.measurement_dim(), y.nrows())?;
        let y: Vec<Option<f64>> = y.iter().map(|&v| Some(v)).collect();
        let (present, values) = present_of(&y)?;
        self.update_mask(model, &values, present)
    }

    /// Update with some components absent (`None`); `Ok(None)` with none present.
    ///
    /// # Errors
    /// As [`Ukf::update`].
    pub fn update_partial<H: DynMeasurementModel>(
        &mut self,
        model: &H,
        y: &[Option<f64>],
    ) -> Result<Option<Innovation>> {
        check_len("measurement y", model.measurement_dim(), y.len())?;
        let (present, values) = present_of(y)?;
        if !present.contains(&true) {
            return Ok(None);
        }
        self.update_mask(model, &values, present).map(Some)
    }

    fn update_mask<H: DynMeasurementModel>(
        &mut self,
        model: &H,
        y: &[f64],
        present: Vec<bool>,
    ) -> Result<Innovation> {
        let n = self.state.mean.nrows();
        let m = model.measurement_dim();
        check_len("state of the measurement model", n, model.state_dim())?;
        let (chi, wm, wc) = self.sigma()?;
        let mu = &chi[0];
        let r = check_noise("measurement noise R", "rows of R", "columns of R", m, model.noise(mu))?;
        let mut zs = Vec::with_capacity(chi.len());
        for c in &chi {
            let z = model.h(c);
            check_len("length of h(x)", m, z.len())?;
            check_slice("measurement model h(x)", &z)?;
            zs.push(z);
        }
        let zhat = model.mean(&zs, &wm);
        check_len("length of the predicted measurement", m, zhat.len())?;
        check_slice("predicted measurement", &zhat)?;
        let mut dz = Vec::with_capacity(zs.len());
        for z in &zs {
            let d = model.residual(z, &zhat);
            check_len("length of the measurement residual", m, d.len())?;
            check_slice("measurement residual", &d)?;
            dz.push(d);
        }
        let sp = Checked(&self.space, n);
        let dx = chi.iter().map(|c| sp.difference(c, mu)).collect::<Result<Vec<_>>>()?;
        let yfull: Vec<f64> = (0..m).map(|i| if present[i] { y[i] } else { zhat[i] }).collect();
        let e = model.residual(&yfull, &zhat);
        check_len("length of the measurement residual", m, e.len())?;
        check_slice("measurement residual", &e)?;
        let idx: Vec<usize> = (0..m).filter(|&i| present[i]).collect();
        let k = idx.len();
        let s = Mat::from_fn(k, k, |a, b| {
            r[(idx[a], idx[b])] + dz.iter().zip(&wc).map(|(d, w)| w * d[idx[a]] * d[idx[b]]).sum::<f64>()
        });
        let pxz = Mat::from_fn(n, k, |i, a| {
            dx.iter().zip(&dz).zip(&wc).map(|((x, z), w)| w * x[i] * z[idx[a]]).sum::<f64>()
        });
        let joint = JointGaussian::new(
            Col::<f64>::zeros(n).as_ref(),
            Col::<f64>::zeros(k).as_ref(),
            self.state.cov.as_ref(),
            pxz.as_ref(),
            s.as_ref(),
        )
        .map_err(innovation_named)?;
        let ek = Col::from_fn(k, |a| e[idx[a]]);
        let u = joint.condition_residual(ek.as_ref()).map_err(innovation_named)?;
        let step: Vec<f64> = u.mean.iter().copied().collect();
        let mean = sp.add(mu, &step)?;
        if !mean.iter().all(|v| v.is_finite()) {
            return Err(overflow("posterior or innovation statistics"));
        }
        let cov = match self.form {
            CovarianceForm::Conditioning => u.cov,
            CovarianceForm::Joseph => {
                // as FixedUkf's: H̃ = Σxzᵀ Σ⁻¹, R̃ = R + Λ, (I − K H̃) Σ (I − K H̃)ᵀ + K R̃ Kᵀ
                let chol = Cholesky::from_symmetric(self.state.cov.as_ref())
                    .map_err(|e| e.named("covariance Σ for the sigma points"))?;
                let ht = chol.solve(pxz.as_ref())?.transpose().to_owned();
                let rest: Vec<Col<f64>> = dz
                    .iter()
                    .zip(&dx)
                    .map(|(z, x)| {
                        let hx = &ht * Col::from_fn(n, |i| x[i]);
                        Col::from_fn(k, |a| z[idx[a]] - hx[a])
                    })
                    .collect();
                let rt = Mat::from_fn(k, k, |a, b| {
                    r[(idx[a], idx[b])] + rest.iter().zip(&wc).map(|(d, w)| w * d[a] * d[b]).sum::<f64>()
                });
                let ikh = Mat::<f64>::identity(n, n) - &u.gain * &ht;
                let mut p = congruence(ikh.as_ref(), self.state.cov.as_ref())?
                    + congruence(u.gain.as_ref(), rt.as_ref())?;
                symmetrize(p.as_mut())?;
                if vesta_linalg::check_finite(p.as_ref()).is_err() {
                    return Err(overflow("posterior or innovation statistics"));
                }
                p
            }
        };
        positive_definite("posterior covariance", cov.as_ref())?;
        let mut residual = Col::zeros(m);
        for (a, &i) in idx.iter().enumerate() {
            residual[i] = ek[a];
        }
        self.state = StateEstimate { mean: Col::from_fn(n, |i| mean[i]), cov };
        Ok(Innovation { present, residual, cov: u.innovation_cov, nis: u.nis, log_det: u.log_det })
    }
}
