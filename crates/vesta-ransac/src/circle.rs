//! Circles in the plane.

use crate::{Estimator, Model};
use glam::DVec2;
use vesta_linalg::faer::Mat;

/// A circle: centre and radius; the residual of a point is its distance to the circle,
/// `|‖p − c‖ − r|`.
///
/// ```
/// use vesta_ransac::DVec2;
/// use vesta_ransac::Circle2;
/// let c = Circle2::through(DVec2::new(1.0, 0.0), DVec2::new(0.0, 1.0), DVec2::new(-1.0, 0.0)).unwrap();
/// assert!(c.center().length() < 1e-15 && (c.radius() - 1.0).abs() < 1e-15);
/// assert!((c.distance(DVec2::new(3.0, 0.0)) - 2.0).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle2 {
    center: DVec2,
    radius: f64,
}

impl Circle2 {
    /// The circle of centre `center` and radius `radius`; `None` unless the radius is
    /// finite and positive and the centre finite.
    pub fn new(center: DVec2, radius: f64) -> Option<Self> {
        (radius > 0.0 && radius.is_finite() && center.is_finite()).then_some(Self { center, radius })
    }

    /// The circle through three points (the circumcircle); `None` when they are
    /// collinear or two coincide.
    pub fn through(a: DVec2, b: DVec2, c: DVec2) -> Option<Self> {
        // with u = b − a, v = c − a, the centre is a + w where w solves
        // 2 [u; v] w = [|u|²; |v|²]
        let (u, v) = (b - a, c - a);
        let det = 2.0 * u.perp_dot(v);
        if det.abs() <= 1e-12 * u.length_squared().max(v.length_squared()) {
            return None;
        }
        let (uu, vv) = (u.length_squared(), v.length_squared());
        let w = DVec2::new(v.y * uu - u.y * vv, u.x * vv - v.x * uu) / det;
        Self::new(a + w, w.length())
    }

    /// The centre.
    pub fn center(&self) -> DVec2 {
        self.center
    }

    /// The radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The distance of a point to the circle, `|‖p − c‖ − r|`.
    pub fn distance(&self, p: DVec2) -> f64 {
        ((p - self.center).length() - self.radius).abs()
    }
}

impl Model<DVec2> for Circle2 {
    fn squared_residual(&self, p: &DVec2) -> f64 {
        let d = (*p - self.center).length() - self.radius;
        d * d
    }
}

/// Estimates [`Circle2`]s: three points per sample; the refit is algebraic.
#[derive(Clone, Copy, Debug, Default)]
pub struct CircleEstimator;

impl Estimator for CircleEstimator {
    type Point = DVec2;
    type Model = Circle2;
    const SAMPLE_SIZE: usize = 3;

    fn fit_sample(&self, sample: &[DVec2], out: &mut Vec<Circle2>) {
        out.extend(Circle2::through(sample[0], sample[1], sample[2]));
    }

    /// The algebraic (Kåsa) fit: with the points centred on their centroid `p̄`, the
    /// linear least squares
    ///
    /// $$ \min_{D, E, F} \sum_i (x_i^2 + y_i^2 + D x_i + E y_i + F)^2, $$
    ///
    /// solved through the Cholesky factor of its 3x3 normal equations (vesta-linalg);
    /// then `c = p̄ − (D, E)/2` and `r² = (D² + E²)/4 − F`. `None` for fewer than three
    /// points or collinear ones.
    fn refit(&self, inliers: &[DVec2]) -> Option<Circle2> {
        if inliers.len() < 3 {
            return None;
        }
        let mean = inliers.iter().copied().sum::<DVec2>() / inliers.len() as f64;
        let mut ata = [[0.0f64; 3]; 3];
        let mut atb = [0.0f64; 3];
        for p in inliers {
            let d = *p - mean;
            let row = [d.x, d.y, 1.0];
            let z = -d.length_squared();
            for i in 0..3 {
                for j in 0..3 {
                    ata[i][j] += row[i] * row[j];
                }
                atb[i] += row[i] * z;
            }
        }
        let a = Mat::from_fn(3, 3, |i, j| ata[i][j]);
        let b = Mat::from_fn(3, 1, |i, _| atb[i]);
        let x = vesta_linalg::spd_solve(a.as_ref(), b.as_ref()).ok()?;
        let (d, e, f) = (x[(0, 0)], x[(1, 0)], x[(2, 0)]);
        let r2 = 0.25 * (d * d + e * e) - f;
        Circle2::new(mean - 0.5 * DVec2::new(d, e), r2.max(0.0).sqrt())
    }
}
