//! Planes in 3-D point clouds (the homework's "planes in noisy 3-D depth images").

use crate::engine::consensus_by;
use crate::{Consensus, Estimator, Model};
use glam::DVec3;
use vesta_linalg::faer::{Mat, Side};

/// A plane `n·p + d = 0` with a unit normal `n`; the sign is fixed (the largest
/// component of `n` by magnitude, first on ties, is positive).
///
/// ```
/// use vesta_ransac::DVec3;
/// use vesta_ransac::Plane3;
/// let p = Plane3::through(DVec3::ZERO, DVec3::X, DVec3::Y).unwrap();
/// assert_eq!(p.normal(), DVec3::Z);
/// assert_eq!(p.distance(DVec3::new(5.0, -2.0, 3.0)), 3.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane3 {
    normal: DVec3,
    offset: f64,
}

impl Plane3 {
    /// The plane with normal `n` (any length) and offset `d`, normalised; `None` for a
    /// zero or non-finite normal.
    pub fn new(normal: DVec3, offset: f64) -> Option<Self> {
        let len = normal.length();
        if !(len > 0.0 && len.is_finite() && offset.is_finite()) {
            return None;
        }
        let (mut n, mut d) = (normal / len, offset / len);
        let a = n.abs();
        let lead = if a.x >= a.y && a.x >= a.z {
            n.x
        } else if a.y >= a.z {
            n.y
        } else {
            n.z
        };
        if lead < 0.0 {
            (n, d) = (-n, -d);
        }
        Some(Self { normal: n, offset: d })
    }

    /// The plane through three points; `None` when they are collinear (the cross
    /// product of the edges is below `10⁻¹²` of the product of their lengths).
    pub fn through(p1: DVec3, p2: DVec3, p3: DVec3) -> Option<Self> {
        let (u, v) = (p2 - p1, p3 - p1);
        let n = u.cross(v);
        if n.length() <= 1e-12 * u.length() * v.length() {
            return None;
        }
        Self::new(n, -n.dot(p1))
    }

    /// The unit normal.
    pub fn normal(&self) -> DVec3 {
        self.normal
    }

    /// The offset `d`.
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The signed distance `n·p + d`.
    pub fn signed_distance(&self, p: DVec3) -> f64 {
        self.normal.dot(p) + self.offset
    }

    /// The distance `|n·p + d|`.
    pub fn distance(&self, p: DVec3) -> f64 {
        self.signed_distance(p).abs()
    }
}

impl Model<DVec3> for Plane3 {
    #[inline]
    fn squared_residual(&self, p: &DVec3) -> f64 {
        let d = self.signed_distance(*p);
        d * d
    }

    fn consensus(&self, points: &[DVec3], t2: f64) -> Consensus {
        plane_consensus(self.normal, self.offset, points, t2)
    }
}

vesta_linalg::simd_fn! {
    /// The consensus kernel of a plane, compiled per SIMD level.
    fn plane_consensus(n: DVec3, d: f64, points: &[DVec3], t2: f64) -> Consensus {
        consensus_by::<DVec3, 4>(points, t2, |p| {
            let s = n.x * p.x + n.y * p.y + n.z * p.z + d;
            s * s
        })
    }
}

/// Estimates [`Plane3`]s: three points per sample; the refit is total least squares.
#[derive(Clone, Copy, Debug, Default)]
pub struct PlaneEstimator;

impl Estimator for PlaneEstimator {
    type Point = DVec3;
    type Model = Plane3;
    const SAMPLE_SIZE: usize = 3;

    fn fit_sample(&self, sample: &[DVec3], out: &mut Vec<Plane3>) {
        out.extend(Plane3::through(sample[0], sample[1], sample[2]));
    }

    /// Total least squares: the plane through the centroid whose normal is the
    /// eigenvector of the smallest eigenvalue of the 3x3 scatter matrix (faer's symmetric
    /// eigensolver). `None` for fewer than three points or collinear ones.
    fn refit(&self, inliers: &[DVec3]) -> Option<Plane3> {
        if inliers.len() < 3 {
            return None;
        }
        let centroid = inliers.iter().copied().sum::<DVec3>() / inliers.len() as f64;
        let mut s = [[0.0f64; 3]; 3];
        for p in inliers {
            let d = (*p - centroid).to_array();
            for i in 0..3 {
                for j in 0..3 {
                    s[i][j] += d[i] * d[j];
                }
            }
        }
        let m = Mat::from_fn(3, 3, |i, j| s[i][j]);
        let evd = m.self_adjoint_eigen(Side::Lower).ok()?;
        let ev = evd.S().column_vector();
        // collinear or coincident: the two largest eigenvalues are not both positive
        if ev[1].is_nan() || ev[1] <= 1e-12 * ev[2] {
            return None;
        }
        let u = evd.U();
        let n = DVec3::new(u[(0, 0)], u[(1, 0)], u[(2, 0)]);
        Plane3::new(n, -n.dot(centroid))
    }
}
