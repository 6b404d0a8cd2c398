//! The linear-Gaussian state-space system of the homework's equations 17–19, and its
//! simulation.

use crate::error::{check_finite, check_len};
use crate::{KalmanError, Result};
use rand::Rng;
use vesta_estimate::Gaussian;
use vesta_linalg::Named;
use vesta_linalg::faer::{Col, ColRef, Mat, MatRef};

/// A discrete-time linear system with Gaussian noise (homework equations 17–19):
///
/// $$ x_{k+1} = A x_k + B u_k + w_k, \qquad y_k = C x_k + v_k, \qquad w_k \sim \mathcal N(0, \Sigma_w), \quad v_k \sim \mathcal N(0, \Sigma_v), $$
///
/// with `x ∈ ℝⁿ`, `u ∈ ℝᵖ` (`p = 0` for no control input), `y ∈ ℝᵐ`, and the noises
/// independent of each other and over time.
///
/// Everything is validated once, here: the shapes, finiteness, and that `Σw` and `Σv`
/// are covariances (symmetric within [`vesta_linalg::SYMMETRY_TOL`], then symmetrised
/// exactly; positive semi-definite). `Σw` may be singular (even zero: a deterministic
/// motion); `Σv` may be too, as long as each innovation covariance `C Σ Cᵀ + Σv` is
/// positive definite when it is needed. For a time-varying system build one
/// `LinearSystem` per step and hand each to [`crate::KalmanFilter::predict`] and
/// [`crate::KalmanFilter::update`].
///
/// ```
/// use vesta_kalman::{faer::mat, LinearSystem};
/// // a scalar random walk observed directly
/// let (one, q) = (mat![[1.0]], mat![[0.1]]);
/// let sys = LinearSystem::new(one.as_ref(), None, one.as_ref(), q.as_ref(), one.as_ref()).unwrap();
/// assert_eq!((sys.state_dim(), sys.input_dim(), sys.measurement_dim()), (1, 0, 1));
/// ```
#[derive(Clone, Debug)]
pub struct LinearSystem {
    a: Mat<f64>,
    b: Mat<f64>,
    c: Mat<f64>,
    sw: Mat<f64>,
    sv: Mat<f64>,
    /// The process noise as a Gaussian (for simulation).
    process: Gaussian,
    /// The measurement noise as a Gaussian (for simulation).
    measurement: Gaussian,
}

impl LinearSystem {
    /// The system `(A, B, C, Σw, Σv)`; `b = None` for no control input. The matrices are
    /// borrowed (`m.as_ref()`) and copied, as everywhere in the workspace.
    ///
    /// # Errors
    /// [`KalmanError::Linalg`] naming the matrix at fault: `DimensionMismatch` unless `A`
    /// is `n × n`, `B` is `n × p`, `C` is `m × n`, `Σw` is `n × n` and `Σv` is `m × m`;
    /// `NonFinite`; `NotSymmetric` for a noise covariance. [`KalmanError::Estimate`] for
    /// a noise covariance that is not positive semi-definite.
    pub fn new(
        a: MatRef<'_, f64>,
        b: Option<MatRef<'_, f64>>,
        c: MatRef<'_, f64>,
        sw: MatRef<'_, f64>,
        sv: MatRef<'_, f64>,
    ) -> Result<Self> {
        let n = a.nrows();
        let b = b.map_or_else(|| Mat::zeros(n, 0), |b| b.to_owned());
        let m = c.nrows();
        check_len("columns of A", n, a.ncols())?;
        check_len("rows of B", n, b.nrows())?;
        check_len("columns of C", n, c.ncols())?;
        check_len("rows of Σw", n, sw.nrows())?;
        check_len("columns of Σw", n, sw.ncols())?;
        check_len("rows of Σv", m, sv.nrows())?;
        check_len("columns of Σv", m, sv.ncols())?;
        for (what, mat) in [("A", a), ("B", b.as_ref()), ("C", c)] {
            vesta_linalg::check_finite(mat).named(what)?;
        }
        let named =
            |what: &'static str| move |e: vesta_estimate::EstimateError| KalmanError::from(e.named(what));
        let process = Gaussian::new(Col::zeros(n).as_ref(), sw).map_err(named("Σw"))?;
        let measurement = Gaussian::new(Col::zeros(m).as_ref(), sv).map_err(named("Σv"))?;
        let (sw, sv) = (process.cov().to_owned(), measurement.cov().to_owned());
        Ok(Self { a: a.to_owned(), b, c: c.to_owned(), sw, sv, process, measurement })
    }

    /// The white-noise-acceleration ("constant velocity") model of `axes` independent
    /// axes, state `[p_1, …, p_axes, v_1, …, v_axes]`, positions measured:
    ///
    /// $$ A = \begin{bmatrix} I & \Delta t\, I \\ 0 & I \end{bmatrix}, \quad C = \begin{bmatrix} I & 0 \end{bmatrix}, \quad \Sigma_w = q \begin{bmatrix} \Delta t^3/3\, I & \Delta t^2/2\, I \\ \Delta t^2/2\, I & \Delta t\, I \end{bmatrix}, \quad \Sigma_v = r I, $$
    ///
    /// `q` the acceleration noise's spectral density and `r` the measurement variance
    /// (the fields of [`ConstantVelocity`], named so that they cannot be swapped).
    /// With [`Control::Acceleration`] a known acceleration drives it,
    /// `B = [Δt²/2 I; Δt I]` (`p = axes`); with [`Control::None`] there is no input.
    ///
    /// ```
    /// use vesta_kalman::{ConstantVelocity, LinearSystem};
    /// // the peer kit's scenario (also ConstantVelocity::default())
    /// let cv = ConstantVelocity { axes: 2, dt: 0.1, accel_psd: 0.5, meas_var: 0.25, ..Default::default() };
    /// let sys = LinearSystem::constant_velocity(&cv).unwrap();
    /// assert_eq!((sys.state_dim(), sys.measurement_dim(), sys.input_dim()), (4, 2, 0));
    /// assert_eq!(sys.a()[(0, 2)], 0.1);
    /// ```
    ///
    /// # Errors
    /// [`KalmanError::InvalidParameter`] unless `1 ≤ axes ≤ 1024`, `dt > 0`,
    /// `accel_psd ≥ 0` and `meas_var > 0` (all finite).
    pub fn constant_velocity(params: &ConstantVelocity) -> Result<Self> {
        let ConstantVelocity { axes, dt, accel_psd: q, meas_var: r, control } = *params;
        let bad = |what, value| Err(KalmanError::InvalidParameter { what, value });
        if axes == 0 || axes > MAX_AXES {
            return bad("axes", axes as f64);
        }
        if !(dt.is_finite() && dt > 0.0) {
            return bad("dt", dt);
        }
        if !(q.is_finite() && q >= 0.0) {
            return bad("accel_psd", q);
        }
        if !(r.is_finite() && r > 0.0) {
            return bad("meas_var", r);
        }
        // each parameter in range, their products out of it: blame the step or the noise
        // (found in review: dt = 1e103 was reported as a non-finite Σw)
        if !(dt * dt * dt).is_finite() {
            return bad("dt", dt);
        }
        if !(q * dt * dt * dt / 3.0).is_finite() || !(q * dt).is_finite() {
            return bad("accel_psd", q);
        }
        let n = 2 * axes;
        // block (a, b) of a 2x2 block matrix of axes × axes identities
        let blocks = |k: [[f64; 2]; 2]| {
            Mat::from_fn(n, n, |i, j| if i % axes == j % axes { k[i / axes][j / axes] } else { 0.0 })
        };
        let a = blocks([[1.0, dt], [0.0, 1.0]]);
        let sw = blocks([[q * dt * dt * dt / 3.0, q * dt * dt / 2.0], [q * dt * dt / 2.0, q * dt]]);
        let c = Mat::from_fn(axes, n, |i, j| if i == j { 1.0 } else { 0.0 });
        let sv = Mat::from_fn(axes, axes, |i, j| if i == j { r } else { 0.0 });
        let b = match control {
            Control::None => None,
            Control::Acceleration => Some(Mat::from_fn(n, axes, |i, j| {
                if i % axes != j {
                    0.0
                } else if i < axes {
                    0.5 * dt * dt
                } else {
                    dt
                }
            })),
        };
        Self::new(a.as_ref(), b.as_ref().map(|b| b.as_ref()), c.as_ref(), sw.as_ref(), sv.as_ref())
    }

    /// State dimension `n`.
    pub fn state_dim(&self) -> usize {
        self.a.nrows()
    }

    /// Input dimension `p` (0 without a control input).
    pub fn input_dim(&self) -> usize {
        self.b.ncols()
    }

    /// Measurement dimension `m`.
    pub fn measurement_dim(&self) -> usize {
        self.c.nrows()
    }

    /// `A`.
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }

    /// `B` (`n × 0` without a control input).
    pub fn b(&self) -> MatRef<'_, f64> {
        self.b.as_ref()
    }

    /// `C`.
    pub fn c(&self) -> MatRef<'_, f64> {
        self.c.as_ref()
    }

    /// `Σw`, exactly symmetric.
    pub fn process_cov(&self) -> MatRef<'_, f64> {
        self.sw.as_ref()
    }

    /// `Σv`, exactly symmetric.
    pub fn measurement_cov(&self) -> MatRef<'_, f64> {
        self.sv.as_ref()
    }

    /// Checks a control input against `p`: `None` means `u = 0` and is always accepted.
    pub(crate) fn check_input(&self, u: Option<ColRef<'_, f64>>) -> Result<()> {
        if let Some(u) = u {
            check_len("control input u", self.input_dim(), u.nrows())?;
            check_finite("control input u", u.iter().copied())?;
        }
        Ok(())
    }

    /// `A x + B u` (the mean of the next state, equation 26).
    pub(crate) fn propagate(&self, x: ColRef<'_, f64>, u: Option<ColRef<'_, f64>>) -> Col<f64> {
        let mut next = &self.a * x;
        if let Some(u) = u.filter(|u| u.nrows() > 0) {
            next += &self.b * u;
        }
        next
    }

    /// Simulates `steps` steps from `x₀ ~ initial`: the true states `x_0..x_{steps−1}`
    /// and the measurements `y_k = C x_k + v_k` of each, with `inputs(k)` the control
    /// applied from `k` to `k + 1` (`None` for none). The noises are drawn from `rng`
    /// (`x₀`, then per step `v_k` and `w_k`), so a seed gives the same run, bit for bit.
    ///
    /// # Errors
    /// [`KalmanError::Linalg`] with `DimensionMismatch` for an `initial` or an input of
    /// the wrong size, `NonFinite` for a non-finite input; [`KalmanError::InvalidParameter`]
    /// (`"steps"`) for a run that would take more than 4 GiB
    /// (`steps · (8 (n + m) + 128)` bytes: the values and two vectors' own overhead per
    /// step), or that the allocator refuses.
    pub fn simulate<R: Rng + ?Sized>(
        &self,
        initial: &Gaussian,
        steps: usize,
        mut inputs: impl FnMut(usize) -> Option<Col<f64>>,
        rng: &mut R,
    ) -> Result<Simulation> {
        check_len("initial state", self.state_dim(), initial.dim())?;
        // the run is kept in memory: refuse one that could not be, before a byte is taken
        let too_long = || KalmanError::InvalidParameter { what: "steps", value: steps as f64 };
        let per_step = 8 * (self.state_dim() + self.measurement_dim()) + SIMULATED_STEP_OVERHEAD;
        if steps.checked_mul(per_step).is_none_or(|bytes| bytes > MAX_SIMULATION_BYTES) {
            return Err(too_long());
        }
        let (mut states, mut measurements) = (Vec::new(), Vec::new());
        states.try_reserve_exact(steps).map_err(|_| too_long())?;
        measurements.try_reserve_exact(steps).map_err(|_| too_long())?;
        let mut x = initial.sample(rng);
        for k in 0..steps {
            let v = self.measurement.sample(rng);
            measurements.push(&self.c * &x + v);
            let u = inputs(k);
            self.check_input(u.as_ref().map(|u| u.as_ref()))?;
            let w = self.process.sample(rng);
            let next = self.propagate(x.as_ref(), u.as_ref().map(|u| u.as_ref())) + w;
            states.push(std::mem::replace(&mut x, next));
        }
        Ok(Simulation { states, measurements })
    }
}

/// A simulated run: the true states and their measurements, `k = 0..steps−1`.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// `x_k`.
    pub states: Vec<Col<f64>>,
    /// `y_k = C x_k + v_k`.
    pub measurements: Vec<Col<f64>>,
}

/// The most axes [`LinearSystem::constant_velocity`] builds (a state of 2,048 entries).
const MAX_AXES: usize = 1024;

/// The most bytes a run of [`LinearSystem::simulate`] may take, 4 GiB.
const MAX_SIMULATION_BYTES: usize = 1 << 32;

/// What each step of a simulated run costs beyond its values: two `Col` headers and two
/// heap blocks' bookkeeping, rounded up.
const SIMULATED_STEP_OVERHEAD: usize = 128;

/// The parameters of [`LinearSystem::constant_velocity`]. The default is the peer kit's
/// scenario: two axes, `dt = 0.1`, `accel_psd = 0.5`, `meas_var = 0.25`, no control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantVelocity {
    /// Number of independent axes (the state has `2·axes` entries). Default: 2.
    pub axes: usize,
    /// Time step `Δt`, finite and positive. Default: 0.1.
    pub dt: f64,
    /// Spectral density `q` of the white acceleration noise, finite and `≥ 0`. Default: 0.5.
    pub accel_psd: f64,
    /// Variance `r` of each position measurement, finite and positive. Default: 0.25.
    pub meas_var: f64,
    /// The control input. Default: [`Control::None`].
    pub control: Control,
}

impl Default for ConstantVelocity {
    fn default() -> Self {
        Self { axes: 2, dt: 0.1, accel_psd: 0.5, meas_var: 0.25, control: Control::None }
    }
}

impl ConstantVelocity {
    /// The number of axes.
    #[must_use]
    pub fn with_axes(mut self, axes: usize) -> Self {
        self.axes = axes;
        self
    }

    /// The time step.
    #[must_use]
    pub fn with_dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }

    /// The acceleration noise's spectral density.
    #[must_use]
    pub fn with_accel_psd(mut self, q: f64) -> Self {
        self.accel_psd = q;
        self
    }

    /// The measurement variance.
    #[must_use]
    pub fn with_meas_var(mut self, r: f64) -> Self {
        self.meas_var = r;
        self
    }

    /// The control input.
    #[must_use]
    pub fn with_control(mut self, control: Control) -> Self {
        self.control = control;
        self
    }
}

/// The input of [`LinearSystem::constant_velocity`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Control {
    /// No control input (`p = 0`). Default.
    #[default]
    None,
    /// A known acceleration per axis.
    Acceleration,
}
