//! Ready-made models of a ground robot: the unicycle, and range and bearing to known
//! landmarks.

use super::dual::Real;
use super::model::{Angles, Manifold, MeasurementModel, ProcessModel, WeightedPoints};
use crate::{KalmanError, Result};
use vesta_linalg::small::{SMat, SVec};

/// A unicycle (a differential-drive robot): state `[x, y, θ]` (metres, radians), input
/// `[v, ω]` (speed, turn rate), one Euler step of `Δt`,
///
/// $$ x' = x + v \Delta t \cos\theta, \qquad y' = y + v \Delta t \sin\theta, \qquad \theta' = \theta + \omega \Delta t, $$
///
/// with white process noise of spectral densities `noise_density = [q_x, q_y, q_θ]`:
/// `Q = diag(q) Δt`. Filter it on [`Unicycle::POSE`], which wraps the heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unicycle {
    /// `[q_x, q_y, q_θ]`, per second (m²/s, m²/s, rad²/s).
    pub noise_density: [f64; 3],
}

impl Unicycle {
    /// The pose's manifold: `θ` an angle.
    pub const POSE: Angles<3> = Angles::new([false, false, true]);
}

impl ProcessModel<3, 2> for Unicycle {
    #[inline]
    fn f<S: Real>(&self, x: &[S; 3], u: &[f64; 2], dt: f64) -> [S; 3] {
        let step = u[0] * dt;
        [x[0] + x[2].cos() * step, x[1] + x[2].sin() * step, x[2] + u[1] * dt]
    }

    fn noise(&self, _x: &SVec<3>, _u: &SVec<2>, dt: f64) -> SMat<3, 3> {
        let q = self.noise_density;
        [[q[0] * dt, 0.0, 0.0], [0.0, q[1] * dt, 0.0], [0.0, 0.0, q[2] * dt]]
    }
}

/// Range and bearing from a robot at `[x, y, θ]` to `L` landmarks at known places, `M =
/// 2L` components `[r_0, φ_0, r_1, φ_1, …]`:
///
/// $$ r_l = \lVert p_l - (x, y) \rVert, \qquad \varphi_l = \operatorname{atan2}(p_{l,y} - y,\ p_{l,x} - x) - \theta, $$
///
/// the bearing relative to the heading, with independent noises of variances
/// `range_var` and `bearing_var`. Residuals wrap the bearings to `(−π, π]`, and their
/// means are circular.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeBearing<const L: usize, const M: usize> {
    landmarks: [[f64; 2]; L],
    range_var: f64,
    bearing_var: f64,
}

impl<const L: usize, const M: usize> RangeBearing<L, M> {
    /// The sensor for `landmarks`.
    ///
    /// # Errors
    /// [`KalmanError::InvalidParameter`] unless `M = 2L` (`"measurement size M"`), the
    /// landmarks are finite (`"landmark"`), and the variances are finite and positive.
    ///
    /// ```
    /// use vesta_kalman::nonlinear::{MeasurementModel, RangeBearing};
    /// let sensor = RangeBearing::<1, 2>::new([[3.0, 4.0]], 0.01, 1e-4).unwrap();
    /// let y = sensor.h(&[0.0, 0.0, 0.0]);
    /// assert_eq!(y[0], 5.0);
    /// assert!((y[1] - 4f64.atan2(3.0)).abs() < 1e-15);
    /// assert!(RangeBearing::<1, 3>::new([[3.0, 4.0]], 0.01, 1e-4).is_err());
    /// ```
    pub fn new(landmarks: [[f64; 2]; L], range_var: f64, bearing_var: f64) -> Result<Self> {
        let bad = |what, value| Err(KalmanError::InvalidParameter { what, value });
        if M != 2 * L {
            return bad("measurement size M", M as f64);
        }
        if let Some(v) = landmarks.iter().flatten().find(|v| !v.is_finite()) {
            return bad("landmark", *v);
        }
        if !(range_var.is_finite() && range_var > 0.0) {
            return bad("range_var", range_var);
        }
        if !(bearing_var.is_finite() && bearing_var > 0.0) {
            return bad("bearing_var", bearing_var);
        }
        Ok(Self { landmarks, range_var, bearing_var })
    }

    /// The landmarks.
    pub fn landmarks(&self) -> &[[f64; 2]; L] {
        &self.landmarks
    }

    /// The measurement's manifold: every second component a bearing.
    #[inline]
    pub fn space() -> Angles<M> {
        Angles::new(std::array::from_fn(|i| i % 2 == 1))
    }
}

impl<const L: usize, const M: usize> MeasurementModel<3, M> for RangeBearing<L, M> {
    #[inline]
    fn h<S: Real>(&self, x: &[S; 3]) -> [S; M] {
        let mut out = [S::from_f64(0.0); M];
        for (l, p) in self.landmarks.iter().enumerate().take(M / 2) {
            let (dx, dy) = (-(x[0] - p[0]), -(x[1] - p[1]));
            // √(dx² + dy²) rather than hypot: distances in a robot's world do not
            // overflow, and hypot's care costs as much as the rest of the model
            out[2 * l] = (dx * dx + dy * dy).sqrt();
            out[2 * l + 1] = dy.atan2(dx) - x[2];
        }
        out
    }

    fn noise(&self, _x: &SVec<3>) -> SMat<M, M> {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| match (i == j, i % 2) {
                (false, _) => 0.0,
                (true, 0) => self.range_var,
                (true, _) => self.bearing_var,
            })
        })
    }

    #[inline]
    fn residual(&self, y: &SVec<M>, predicted: &SVec<M>) -> SVec<M> {
        Self::space().difference(y, predicted)
    }

    #[inline]
    fn mean(&self, points: &WeightedPoints<'_, M>) -> SVec<M> {
        Self::space().mean(points)
    }
}
