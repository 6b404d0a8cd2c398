//! Corner selection from a response image, as OpenCV's `goodFeaturesToTrack` does it
//! (which no other Rust crate offers), with sub-pixel refinement.
//!
//! 1. **Threshold**: keep pixels with `R > quality_level · max R` (and `R > 0`).
//! 2. **Non-maximum suppression**: keep a pixel only if it is the maximum of its
//!    `(2r+1)²` neighbourhood; ties go to the pixel first in raster order, so a plateau
//!    yields one candidate.
//! 3. **Order**: by response, strongest first; equal responses by row, then column.
//! 4. **Minimum distance**: walk the candidates in order and drop any closer than
//!    `min_distance` (Euclidean) to one already kept.
//! 5. **Count**: keep at most `max_corners`.
//! 6. **Refinement**: fit parabolas (or a 2-D quadratic) to the 3x3 responses around
//!    each corner and move it to the vertex (see [`Refinement`]). Coordinates are `(row, col)` with pixel
//!    centres at integers.

use crate::gradient::gradients;
use crate::harris::{HarrisParams, harris_response};
use crate::{FeaturesError, Result};
use vesta_conv::{Border, ImageView};

/// A detected corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    /// Row, sub-pixel (pixel centres at integers).
    pub row: f32,
    /// Column, sub-pixel.
    pub col: f32,
    /// The response at the integer peak.
    pub response: f32,
}

/// How a corner's integer peak is refined. An axis at the image edge is not refined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Refinement {
    /// Report the integer peak.
    None,
    /// Along each axis, the vertex of the parabola through the peak and its two
    /// neighbours, `d = (R₋ − R₊) / (2(R₋ − 2R₀ + R₊))`, clamped to `±½`. Exact for a
    /// response symmetric about its true peak (the X-junction of a checkerboard) and for
    /// any quadratic without a cross term. Default.
    #[default]
    Parabola,
    /// Fit `R ≈ R₀ + gᵀd + ½ dᵀHd` with central differences over the 3x3 neighbourhood
    /// and move to `d = −H⁻¹g` (exact for any quadratic, cross term included) when `H` is
    /// negative definite and `|d| ≤ 1`; otherwise fall back to [`Refinement::Parabola`].
    Quadratic,
    /// The gradient-orthogonality method of OpenCV's `cornerSubPix`, on the image rather
    /// than the response (see [`refine_corners`]): the point `q` that every image gradient
    /// in a Gaussian-weighted window of this radius is most nearly orthogonal to. The most
    /// accurate on blurred and noisy corners. Needs the image, so only
    /// [`detect_corners`] and [`refine_corners`] take it.
    Gradient {
        /// Half-side of the window, in pixels (at least 1).
        radius: usize,
    },
}

/// Parameters of corner selection. Every field is checked by [`CornerParams::validate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerParams {
    /// Radius `r` of the non-maximum suppression neighbourhood `(2r+1)²`. Default: `1`.
    pub nms_radius: usize,
    /// Fraction of the strongest response below which pixels are ignored, in `[0, 1]`.
    /// Default: `0.01` (as is usual with `goodFeaturesToTrack`).
    pub quality_level: f32,
    /// Minimum Euclidean distance between two corners, in pixels (finite, `≥ 0`).
    /// Default: `5.0`.
    pub min_distance: f32,
    /// Keep at most this many corners (`None`: all). Default: `None`.
    pub max_corners: Option<usize>,
    /// Ignore pixels closer than this to the image edge. Default: `0`.
    pub margin: usize,
    /// Sub-pixel refinement. Default: [`Refinement::Parabola`].
    pub refinement: Refinement,
}

impl Default for CornerParams {
    fn default() -> Self {
        Self {
            nms_radius: 1,
            quality_level: 0.01,
            min_distance: 5.0,
            max_corners: None,
            margin: 0,
            refinement: Refinement::Parabola,
        }
    }
}

impl CornerParams {
    /// Checks the ranges stated on each field.
    ///
    /// # Errors
    /// [`FeaturesError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.quality_level) {
            return Err(FeaturesError::InvalidParameter {
                name: "quality_level",
                expected: "in [0, 1]",
                value: f64::from(self.quality_level),
            });
        }
        if !(self.min_distance.is_finite() && self.min_distance >= 0.0) {
            return Err(FeaturesError::InvalidParameter {
                name: "min_distance",
                expected: "finite and >= 0",
                value: f64::from(self.min_distance),
            });
        }
        if self.refinement == (Refinement::Gradient { radius: 0 }) {
            return Err(FeaturesError::InvalidParameter {
                name: "refinement radius",
                expected: ">= 1",
                value: 0.0,
            });
        }
        Ok(())
    }
}

/// Selects corners from a response image (Harris, Shi–Tomasi, or any other), strongest
/// first. An empty image, or one with no positive response, yields no corners.
///
/// [`Refinement::Gradient`] needs the image and is an error here: use [`detect_corners`],
/// or select with [`Refinement::None`] and call [`refine_corners`].
///
/// # Errors
/// [`FeaturesError::InvalidParameter`] from [`CornerParams::validate`], or for
/// [`Refinement::Gradient`].
pub fn select_corners(response: ImageView<'_>, params: &CornerParams) -> Result<Vec<Corner>> {
    params.validate()?;
    if let Refinement::Gradient { radius } = params.refinement {
        return Err(FeaturesError::InvalidParameter {
            name: "refinement",
            expected: "not Gradient without the image (use detect_corners or refine_corners)",
            value: radius as f64,
        });
    }
    let (rows, cols) = (response.rows(), response.cols());
    let r = response.data();
    let max = max_response(r);
    if max <= 0.0 || rows == 0 || cols == 0 {
        return Ok(Vec::new());
    }
    // quality_level ≥ 0, so anything above the threshold is also positive
    let threshold = params.quality_level * max;
    let m = params.margin;
    let nr = params.nms_radius;
    let mut candidates = Vec::new();
    for x in m..rows.saturating_sub(m) {
        let row = &r[x * cols..(x + 1) * cols];
        for y in m..cols.saturating_sub(m) {
            let v = row[y];
            if v > threshold && is_peak(r, rows, cols, x, y, nr) {
                candidates.push((v, x, y));
            }
        }
    }
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let kept =
        space_out(&candidates, params.min_distance, params.max_corners.unwrap_or(usize::MAX), rows, cols);
    Ok(kept
        .into_iter()
        .map(|(v, x, y)| {
            let (dx, dy) = match params.refinement {
                Refinement::None => (0.0, 0.0),
                Refinement::Parabola => refine(r, rows, cols, x, y, false),
                Refinement::Quadratic => refine(r, rows, cols, x, y, true),
                Refinement::Gradient { .. } => unreachable!("rejected above"),
            };
            Corner { row: x as f32 + dx, col: y as f32 + dy, response: v }
        })
        .collect())
}

/// The largest finite response (0 if none is positive), sixteen lanes at a time; a NaN
/// never wins a comparison and so is ignored.
fn max_response(r: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 16];
    let chunks = r.chunks_exact(16);
    let tail = chunks.remainder();
    for c in chunks {
        for l in 0..16 {
            lanes[l] = if c[l] > lanes[l] && c[l].is_finite() { c[l] } else { lanes[l] };
        }
    }
    let m = tail.iter().fold(0.0f32, |m, &v| if v > m && v.is_finite() { v } else { m });
    lanes.iter().fold(m, |m, &v| m.max(v))
}

/// `true` if `(x, y)` beats every neighbour within Chebyshev radius `nr`: strictly, or
/// by coming first in raster order on a tie.
fn is_peak(r: &[f32], rows: usize, cols: usize, x: usize, y: usize, nr: usize) -> bool {
    let v = r[x * cols + y];
    if nr == 1 && x > 0 && y > 0 && x + 1 < rows && y + 1 < cols {
        // the common 3x3 case, unrolled: earlier neighbours must be strictly smaller,
        // later ones no larger
        let (up, mid, down) = ((x - 1) * cols + y, x * cols + y, (x + 1) * cols + y);
        return r[up - 1] < v
            && r[up] < v
            && r[up + 1] < v
            && r[mid - 1] < v
            && r[mid + 1] <= v
            && r[down - 1] <= v
            && r[down] <= v
            && r[down + 1] <= v;
    }
    for i in x.saturating_sub(nr)..(x + nr + 1).min(rows) {
        for j in y.saturating_sub(nr)..(y + nr + 1).min(cols) {
            let q = r[i * cols + j];
            let before = (i, j) < (x, y);
            // a NaN neighbour is no evidence of a peak: it fails both comparisons
            if !(q < v || (q == v && !before)) {
                return false;
            }
        }
    }
    true
}

/// Greedy minimum-distance selection over candidates sorted strongest first, with a grid
/// of cells `min_distance` wide so that each check looks at nine cells only.
fn space_out(
    candidates: &[(f32, usize, usize)],
    min_distance: f32,
    max: usize,
    rows: usize,
    cols: usize,
) -> Vec<(f32, usize, usize)> {
    let mut kept: Vec<(f32, usize, usize)> = Vec::new();
    if min_distance <= 0.0 {
        kept.extend(candidates.iter().take(max));
        return kept;
    }
    let cell = f64::from(min_distance).max(1.0);
    let (gr, gc) = ((rows as f64 / cell).ceil() as usize + 1, (cols as f64 / cell).ceil() as usize + 1);
    let mut grid: Vec<Vec<(usize, usize)>> = vec![Vec::new(); gr * gc];
    let d2 = f64::from(min_distance) * f64::from(min_distance);
    for &(v, x, y) in candidates {
        if kept.len() >= max {
            break;
        }
        let (cx, cy) = ((x as f64 / cell) as usize, (y as f64 / cell) as usize);
        let near = (cx.saturating_sub(1)..(cx + 2).min(gr)).any(|i| {
            (cy.saturating_sub(1)..(cy + 2).min(gc)).any(|j| {
                grid[i * gc + j].iter().any(|&(px, py)| {
                    let (dx, dy) = (px as f64 - x as f64, py as f64 - y as f64);
                    dx * dx + dy * dy < d2
                })
            })
        });
        if !near {
            grid[cx * gc + cy].push((x, y));
            kept.push((v, x, y));
        }
    }
    kept
}

/// Sub-pixel offset `(dx, dy)` of the response peak at `(x, y)`.
fn refine(r: &[f32], rows: usize, cols: usize, x: usize, y: usize, hessian: bool) -> (f32, f32) {
    let at = |i: usize, j: usize| f64::from(r[i * cols + j]);
    let rx = x > 0 && x + 1 < rows;
    let ry = y > 0 && y + 1 < cols;
    let c = at(x, y);
    // 1-D parabola through (−1, a), (0, c), (1, b): vertex at (a − b) / (2(a − 2c + b))
    let parabola = |a: f64, b: f64| {
        let den = a - 2.0 * c + b;
        if den < 0.0 { ((a - b) / (2.0 * den)).clamp(-0.5, 0.5) } else { 0.0 }
    };
    if hessian && rx && ry {
        let gx = 0.5 * (at(x + 1, y) - at(x - 1, y));
        let gy = 0.5 * (at(x, y + 1) - at(x, y - 1));
        let hxx = at(x + 1, y) - 2.0 * c + at(x - 1, y);
        let hyy = at(x, y + 1) - 2.0 * c + at(x, y - 1);
        let hxy = 0.25 * (at(x + 1, y + 1) - at(x + 1, y - 1) - at(x - 1, y + 1) + at(x - 1, y - 1));
        let det = hxx * hyy - hxy * hxy;
        if hxx < 0.0 && det > 0.0 {
            let dx = -(hyy * gx - hxy * gy) / det;
            let dy = -(hxx * gy - hxy * gx) / det;
            if dx.abs() <= 1.0 && dy.abs() <= 1.0 {
                return (dx as f32, dy as f32);
            }
        }
    }
    let dx = if rx { parabola(at(x - 1, y), at(x + 1, y)) } else { 0.0 };
    let dy = if ry { parabola(at(x, y - 1), at(x, y + 1)) } else { 0.0 };
    (dx as f32, dy as f32)
}

/// Harris response then corner selection, in one call. An empty image has no corners
/// (an empty list, not an error).
///
/// ```
/// use vesta_conv::{Border, Image};
/// use vesta_features::{detect_corners, CornerParams, HarrisParams};
/// // one bright square: four corners, near its four corner pixels' outer edges
/// let img = Image::from_fn(40, 40, |x, y| if (10..30).contains(&x) && (10..30).contains(&y) { 1.0 } else { 0.0 });
/// let corners = detect_corners(&img, &HarrisParams::default(), &CornerParams::default(), Border::Replicate).unwrap();
/// assert_eq!(corners.len(), 4);
/// ```
///
/// # Errors
/// The errors of [`harris_response`] for a non-empty image, and of [`CornerParams::validate`].
pub fn detect_corners<'a>(
    image: impl Into<ImageView<'a>>,
    harris: &HarrisParams,
    params: &CornerParams,
    border: Border,
) -> Result<Vec<Corner>> {
    let image = image.into();
    harris.validate()?;
    params.validate()?;
    if image.is_empty() {
        return Ok(Vec::new());
    }
    let response = harris_response(image, harris, border)?;
    match params.refinement {
        Refinement::Gradient { radius } => {
            let integer =
                select_corners(response.view(), &CornerParams { refinement: Refinement::None, ..*params })?;
            refine_corners(image, &integer, radius, border)
        }
        _ => select_corners(response.view(), params),
    }
}

/// Refines corners to sub-pixel accuracy by the gradient-orthogonality method of
/// OpenCV's `cornerSubPix` (Förstner's operator): for the true corner `q`, every
/// image gradient `g(p)` near it is orthogonal to `q − p` (on a flat patch `g = 0`, on an
/// edge through `q` the gradient is normal to the edge). So `q` minimises
///
/// $$ \sum_p w(p)\, \big(g(p)^{\mathsf T} (q - p)\big)^2, \qquad\text{that is}\qquad \Big(\sum_p w\, g g^{\mathsf T}\Big) q = \sum_p w\, g g^{\mathsf T} p , $$
///
/// over the pixels `p` of a `(2·radius + 1)²` window with Gaussian weights `w` of
/// σ = `radius / 2` around the current estimate. The solve is iterated (at most 20
/// times, until the update is below `10⁻³` px); a corner whose system is singular, or
/// that would move more than `radius`, keeps its position. Gradients are the Sobel
/// gradients of [`crate::gradients`] under `border`. The response is kept as is.
///
/// # Errors
/// Empty image or non-finite border constant; [`FeaturesError::InvalidParameter`] for
/// `radius = 0`.
pub fn refine_corners<'a>(
    image: impl Into<ImageView<'a>>,
    corners: &[Corner],
    radius: usize,
    border: Border,
) -> Result<Vec<Corner>> {
    if radius == 0 {
        return Err(FeaturesError::InvalidParameter { name: "radius", expected: ">= 1", value: 0.0 });
    }
    let g = gradients(image, border)?;
    let (rows, cols) = (g.h.rows(), g.h.cols());
    let rad = radius as isize;
    let inv2s2 = 2.0 / (radius as f64 * radius as f64); // 1 / (2σ²) with σ = radius / 2
    Ok(corners
        .iter()
        .map(|k| {
            let start = (f64::from(k.row), f64::from(k.col));
            let mut q = start;
            for _ in 0..20 {
                let (cx, cy) = (q.0.round() as isize, q.1.round() as isize);
                let (mut a, mut b, mut c, mut bx, mut by) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
                for px in (cx - rad).max(0)..=(cx + rad).min(rows as isize - 1) {
                    for py in (cy - rad).max(0)..=(cy + rad).min(cols as isize - 1) {
                        let (dx, dy) = (px as f64 - q.0, py as f64 - q.1);
                        let w = (-(dx * dx + dy * dy) * inv2s2).exp();
                        let p = (px as usize, py as usize);
                        // the gradient as a vector in (row, col): (∂I/∂x, ∂I/∂y) ∝ (−∇v, −∇h);
                        // the sign cancels in g gᵀ
                        let (gx, gy) = (f64::from(g.v[p]), f64::from(g.h[p]));
                        let (gxx, gxy, gyy) = (w * gx * gx, w * gx * gy, w * gy * gy);
                        a += gxx;
                        b += gxy;
                        c += gyy;
                        bx += gxx * px as f64 + gxy * py as f64;
                        by += gxy * px as f64 + gyy * py as f64;
                    }
                }
                let det = a * c - b * b;
                if det.is_nan() || det <= 1e-12 * (a + c) * (a + c) {
                    break;
                }
                let next = ((c * bx - b * by) / det, (a * by - b * bx) / det);
                let moved = (next.0 - q.0).hypot(next.1 - q.1);
                q = next;
                if moved < 1e-3 {
                    break;
                }
            }
            if (q.0 - start.0).hypot(q.1 - start.1) > radius as f64 || !q.0.is_finite() || !q.1.is_finite() {
                q = start;
            }
            Corner { row: q.0 as f32, col: q.1 as f32, response: k.response }
        })
        .collect())
}
