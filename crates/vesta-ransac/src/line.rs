//! Lines in the plane: the homework's slope form (equations 7 and 8) and the normal form
//! that the engine uses.

use crate::engine::consensus_by;
use crate::{Consensus, Estimator, Model};
use glam::DVec2;

/// A line in normal form, `a x + b y + c = 0` with `a² + b² = 1`: the unit normal
/// `n = (a, b)` and the offset `c`, so that the signed distance of `p` is `n·p + c`.
/// Vertical lines (`b = 0`) are as ordinary as any other. The sign is fixed (`b > 0`, or
/// `b = 0` and `a > 0`), so a line has one representation.
///
/// ```
/// use vesta_ransac::{DVec2, Line2};
/// let l = Line2::through(DVec2::new(0.0, 1.0), DVec2::new(2.0, 3.0)).unwrap();
/// assert!((l.slope().unwrap() - 1.0).abs() < 1e-15);
/// // the distance of the origin to y = x + 1 is 1/√2
/// assert!((l.distance(DVec2::ZERO) - 0.5f64.sqrt()).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line2 {
    normal: DVec2,
    offset: f64,
}

impl Line2 {
    /// The line `n·p + c = 0` for a normal `n = (a, b)` of any length and an offset `c`
    /// (`a x + b y + c = 0`), normalised, as [`crate::Plane3::new`] takes a plane; `None`
    /// when `|n|` is zero or subnormal (its direction lost to rounding), or anything, the
    /// normalised offset included, is not finite.
    ///
    /// ```
    /// use vesta_ransac::{DVec2, Line2};
    /// // y = 2x + 1 is −2x + y − 1 = 0
    /// let l = Line2::new(DVec2::new(-2.0, 1.0), -1.0).unwrap();
    /// assert!((l.slope().unwrap() - 2.0).abs() < 1e-15);
    /// ```
    pub fn new(normal: DVec2, offset: f64) -> Option<Self> {
        let (a, b, c) = (normal.x, normal.y, offset);
        let norm = a.hypot(b);
        // a subnormal normal has lost its direction to rounding: no line
        if !(norm >= f64::MIN_POSITIVE && norm.is_finite() && c.is_finite()) {
            return None;
        }
        let (mut a, mut b, mut c) = (a / norm, b / norm, c / norm);
        if !c.is_finite() {
            return None;
        }
        if b < 0.0 || (b == 0.0 && a < 0.0) {
            (a, b, c) = (-a, -b, -c);
        }
        Some(Self { normal: DVec2::new(a, b), offset: c })
    }

    /// The line through two points; `None` when they coincide.
    pub fn through(p1: DVec2, p2: DVec2) -> Option<Self> {
        let d = p2 - p1;
        // normal ⟂ direction: (−d_y, d_x); c = −n·p1
        Self::new(DVec2::new(-d.y, d.x), d.y * p1.x - d.x * p1.y)
    }

    /// The line through `point` with direction `dir`; `None` for a zero direction.
    pub fn from_point_direction(point: DVec2, dir: DVec2) -> Option<Self> {
        Self::through(point, point + dir)
    }

    /// The unit normal `(a, b)`.
    pub fn normal(&self) -> DVec2 {
        self.normal
    }

    /// The offset `c`.
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// A unit direction along the line, `(b, −a)`.
    pub fn direction(&self) -> DVec2 {
        DVec2::new(self.normal.y, -self.normal.x)
    }

    /// The signed distance `a p_x + b p_y + c`.
    #[inline]
    pub fn signed_distance(&self, p: DVec2) -> f64 {
        self.normal.x * p.x + self.normal.y * p.y + self.offset
    }

    /// The distance `|a p_x + b p_y + c|`.
    pub fn distance(&self, p: DVec2) -> f64 {
        self.signed_distance(p).abs()
    }

    /// The slope `m = −a/b`; `None` for a vertical line.
    pub fn slope(&self) -> Option<f64> {
        (self.normal.y != 0.0).then(|| -self.normal.x / self.normal.y)
    }

    /// The `y` at which the line crosses `x`; `None` for a vertical line.
    pub fn y_at(&self, x: f64) -> Option<f64> {
        (self.normal.y != 0.0).then(|| -(self.normal.x * x + self.offset) / self.normal.y)
    }

    /// The point of the line nearest to `p`.
    pub fn project(&self, p: DVec2) -> DVec2 {
        p - self.signed_distance(p) * self.normal
    }
}

impl Model<DVec2> for Line2 {
    #[inline]
    fn squared_residual(&self, p: &DVec2) -> f64 {
        let d = self.signed_distance(*p);
        d * d
    }

    fn consensus(&self, points: &[DVec2], t2: f64) -> Consensus {
        line_consensus(self.normal.x, self.normal.y, self.offset, points, t2)
    }
}

vesta_linalg::simd_fn! {
    /// The consensus kernel of a line, compiled per SIMD level: a multiply-add, a square,
    /// a comparison and a minimum per point, eight interleaved partial sums.
    fn line_consensus(a: f64, b: f64, c: f64, points: &[DVec2], t2: f64) -> Consensus {
        consensus_by::<DVec2, 8>(points, t2, |p| {
            let d = a * p.x + b * p.y + c;
            d * d
        })
    }
}

/// The homework's equation 7: the point `l(t) = [t, m(t − x₁) + y₁]` of the line through
/// `p1` and `p2`, `m = (y₂ − y₁)/(x₂ − x₁)`. `None` for a vertical line (`x₁ = x₂`),
/// which this form cannot express, and for a point that is not finite (a NaN or
/// infinite `t` or input, or a slope so steep that the product overflows).
pub fn slope_form_point(p1: DVec2, p2: DVec2, t: f64) -> Option<DVec2> {
    let m = slope_of(p1, p2)?;
    Some(DVec2::new(t, m * (t - p1.x) + p1.y)).filter(|p| p.is_finite())
}

/// The homework's equation 8, as written: the squared distance of `p` to the line
/// through `p1` and `p2` in slope form,
///
/// $$ d^2 = \frac{(p_y - y_1 - m p_x + m x_1)^2}{m^2 + 1}. $$
///
/// `None` for a vertical line, and where the slope form itself breaks down: a
/// non-finite input or a slope so steep that `m²` overflows (`∞/∞`). [`Line2`] computes
/// the same number in normal form (the tests check that the two agree), and handles
/// vertical and steep lines too.
///
/// ```
/// use vesta_ransac::DVec2;
/// use vesta_ransac::{slope_form_squared_distance, Line2, Model};
/// let (p1, p2, p) = (DVec2::new(0.0, 1.0), DVec2::new(2.0, 2.0), DVec2::new(3.0, -1.0));
/// let slope_form = slope_form_squared_distance(p1, p2, p).unwrap();
/// let normal_form = Line2::through(p1, p2).unwrap().squared_residual(&p);
/// assert!((slope_form - normal_form).abs() < 1e-12);
/// ```
pub fn slope_form_squared_distance(p1: DVec2, p2: DVec2, p: DVec2) -> Option<f64> {
    let m = slope_of(p1, p2)?;
    let num = p.y - p1.y - m * p.x + m * p1.x;
    Some(num * num / (m * m + 1.0)).filter(|d| d.is_finite())
}

fn slope_of(p1: DVec2, p2: DVec2) -> Option<f64> {
    let dx = p2.x - p1.x;
    let m = (p2.y - p1.y) / dx;
    (dx != 0.0 && m.is_finite()).then_some(m)
}

/// Estimates [`Line2`]s: two points per sample; the refit is total least squares.
#[derive(Clone, Copy, Debug, Default)]
pub struct LineEstimator;

impl Estimator for LineEstimator {
    type Point = DVec2;
    type Model = Line2;
    const SAMPLE_SIZE: usize = 2;

    fn fit_sample(&self, sample: &[DVec2], out: &mut Vec<Line2>) {
        out.extend(Line2::through(sample[0], sample[1]));
    }

    /// Total least squares: the line through the centroid along the principal axis of
    /// the points' scatter matrix, which minimises the sum of squared perpendicular
    /// distances. For the 2x2 scatter `[[Sxx, Sxy], [Sxy, Syy]]` the axis is at
    /// `θ = ½ atan2(2 Sxy, Sxx − Syy)`. `None` for fewer than two distinct points.
    fn refit(&self, inliers: &[DVec2]) -> Option<Line2> {
        if inliers.len() < 2 {
            return None;
        }
        let n = inliers.len() as f64;
        let centroid = inliers.iter().copied().sum::<DVec2>() / n;
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in inliers {
            let d = *p - centroid;
            sxx += d.x * d.x;
            sxy += d.x * d.y;
            syy += d.y * d.y;
        }
        if sxx + syy == 0.0 {
            return None;
        }
        let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        Line2::from_point_direction(centroid, DVec2::new(theta.cos(), theta.sin()))
    }
}
