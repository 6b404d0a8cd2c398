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
//! 6. **Refinement** (see [`Refinement`]): by default the gradient method of OpenCV's
//!    `cornerSubPix` on the image; or parabolas (or a 2-D quadratic) fitted to the 3x3
//!    responses around each corner. Coordinates are `(row, col)` with pixel centres at
//!    integers.

use crate::gradient::gradients;
use crate::harris::{HarrisParams, harris_response};
use crate::{FeaturesError, Result};
use glam::DVec2;
use vesta_conv::{Border, ImageView};

/// A detected corner, in the workspace's `(row, col)` convention (pixel centres at
/// integers; see the crate docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    /// Row, sub-pixel (pixel centres at integers).
    pub row: f32,
    /// Column, sub-pixel.
    pub col: f32,
    /// The response at the integer peak.
    pub response: f32,
}

impl Corner {
    /// The corner as a point of the plane, `DVec2 { x: col, y: row }` (`x` to the right,
    /// `y` down: OpenCV's `(x, y)`), ready for `vesta-ransac` or any geometry.
    ///
    /// ```
    /// use vesta_features::Corner;
    /// let p = Corner { row: 2.5, col: 7.25, response: 1.0 }.to_point();
    /// assert_eq!((p.x, p.y), (7.25, 2.5));
    /// ```
    pub fn to_point(&self) -> DVec2 {
        DVec2::new(f64::from(self.col), f64::from(self.row))
    }
}

/// How a corner's integer peak is refined. Every variant is accepted wherever a
/// `Refinement` is taken ([`CornerParams::refinement`], [`refine_corners`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refinement {
    /// Report the integer peak.
    None,
    /// Along each axis, the vertex of the parabola through the response peak and its two
    /// neighbours, `d = (R₋ − R₊) / (2(R₋ − 2R₀ + R₊))`, clamped to `±½`. Exact for a
    /// response symmetric about its true peak and for any quadratic without a cross
    /// term; not at an X-junction seen through a wide window, whose response has four
    /// peaks around the corner. An axis at the image edge is not refined.
    Parabola,
    /// Fit `R ≈ R₀ + gᵀd + ½ dᵀHd` with central differences over the 3x3 neighbourhood
    /// of the response and move to `d = −H⁻¹g` (exact for any quadratic, cross term
    /// included) when `H` is negative definite and `|d| ≤ 1`; otherwise fall back to
    /// [`Refinement::Parabola`].
    Quadratic,
    /// The gradient-orthogonality method of OpenCV's `cornerSubPix`, on the image rather
    /// than the response (see [`refine_corners`]): the point `q` that every image gradient
    /// in a Gaussian-weighted window of this radius is most nearly orthogonal to. The most
    /// accurate on blurred and noisy corners, and the default.
    Gradient {
        /// Half-side of the window, in pixels (at least 1).
        radius: usize,
    },
}

impl Default for Refinement {
    /// `Gradient { radius: 5 }`, the 11x11 window of the usual `cornerSubPix(winSize =
    /// (5, 5))`: the integer peak of a Harris response can sit a pixel or more off an
    /// X-junction (a σ = 1 window puts four response peaks around it), and only the
    /// image's own gradients bring it back. A wider window averages more noise away (on a
    /// board blurred by σ = 1.2 with 3 % noise the median error is 0.23 px at radius 3,
    /// 0.11 at 5 and 0.07 at 7) but must not reach the next corner: radius 5 suits
    /// squares of 7 px and more.
    fn default() -> Self {
        Refinement::Gradient { radius: 5 }
    }
}

/// How local maxima of a response are selected, as `goodFeaturesToTrack` does it.
/// Every field is checked by [`Selection::validate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Selection {
    /// Radius `r` of the non-maximum suppression neighbourhood `(2r+1)²`. Default: `1`.
    pub nms_radius: usize,
    /// Fraction of the strongest response below which pixels are ignored, in `[0, 1]`.
    /// Default: `0.01` (as is usual with `goodFeaturesToTrack`).
    pub quality_level: f64,
    /// Minimum Euclidean distance between two corners, in pixels (finite, `≥ 0`).
    /// Default: `5.0`.
    pub min_distance: f64,
    /// Keep at most this many corners (`None`: all). Default: `None`.
    pub max_corners: Option<usize>,
    /// Ignore pixels closer than this to the image edge. `None` (the default) means the
    /// detector's own support in [`detect_corners`] (1 for the Sobel stencil plus the
    /// window's radius: 5 px for the default σ = 1 window), so that no corner is made of
    /// the border rule's extension of the image (with [`Border::Zero`] the image frame is
    /// an edge, and its four corners would be corners); `0` in [`select_corners`], which
    /// knows no detector.
    pub margin: Option<usize>,
}

impl Default for Selection {
    fn default() -> Self {
        Self { nms_radius: 1, quality_level: 0.01, min_distance: 5.0, max_corners: None, margin: None }
    }
}

impl Selection {
    /// The non-maximum suppression radius.
    #[must_use]
    pub fn with_nms_radius(mut self, r: usize) -> Self {
        self.nms_radius = r;
        self
    }

    /// The quality level.
    #[must_use]
    pub fn with_quality_level(mut self, q: f64) -> Self {
        self.quality_level = q;
        self
    }

    /// The minimum distance between corners.
    #[must_use]
    pub fn with_min_distance(mut self, d: f64) -> Self {
        self.min_distance = d;
        self
    }

    /// At most `n` corners.
    #[must_use]
    pub fn with_max_corners(mut self, n: usize) -> Self {
        self.max_corners = Some(n);
        self
    }

    /// The margin.
    #[must_use]
    pub fn with_margin(mut self, margin: usize) -> Self {
        self.margin = Some(margin);
        self
    }

    /// Checks the ranges stated on each field.
    ///
    /// # Errors
    /// [`FeaturesError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.quality_level) {
            return Err(FeaturesError::InvalidParameter {
                name: "quality_level",
                expected: "in [0, 1]",
                value: self.quality_level,
            });
        }
        if !(self.min_distance.is_finite() && self.min_distance >= 0.0) {
            return Err(FeaturesError::InvalidParameter {
                name: "min_distance",
                expected: "finite and >= 0",
                value: self.min_distance,
            });
        }
        Ok(())
    }
}

/// Everything [`detect_corners`] needs: the Harris response, the selection of its
/// maxima and the refinement, each defaulted as documented on its field, with one
/// builder method per setting.
///
/// ```
/// use vesta_features::{CornerParams, Refinement, Window};
/// let p = CornerParams::default().with_max_corners(100).with_window(Window::Box { side: 3 });
/// assert_eq!(p.selection.max_corners, Some(100));
/// assert_eq!(p.refinement, Refinement::Gradient { radius: 5 });
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CornerParams {
    /// The response. Default: a Gaussian window of σ = 1, `k = 0.04`.
    pub harris: HarrisParams,
    /// The selection of its maxima. Default: see [`Selection`].
    pub selection: Selection,
    /// The sub-pixel refinement. Default: [`Refinement::Gradient`] of radius 5.
    pub refinement: Refinement,
}

impl CornerParams {
    /// The Harris window.
    #[must_use]
    pub fn with_window(mut self, window: crate::Window) -> Self {
        self.harris.window = window;
        self
    }

    /// The Harris constant `k`.
    #[must_use]
    pub fn with_k(mut self, k: f64) -> Self {
        self.harris.k = k;
        self
    }

    /// The non-maximum suppression radius.
    #[must_use]
    pub fn with_nms_radius(mut self, r: usize) -> Self {
        self.selection = self.selection.with_nms_radius(r);
        self
    }

    /// The quality level.
    #[must_use]
    pub fn with_quality_level(mut self, q: f64) -> Self {
        self.selection = self.selection.with_quality_level(q);
        self
    }

    /// The minimum distance between corners.
    #[must_use]
    pub fn with_min_distance(mut self, d: f64) -> Self {
        self.selection = self.selection.with_min_distance(d);
        self
    }

    /// At most `n` corners.
    #[must_use]
    pub fn with_max_corners(mut self, n: usize) -> Self {
        self.selection = self.selection.with_max_corners(n);
        self
    }

    /// The margin (see [`Selection::margin`]).
    #[must_use]
    pub fn with_margin(mut self, margin: usize) -> Self {
        self.selection = self.selection.with_margin(margin);
        self
    }

    /// The refinement.
    #[must_use]
    pub fn with_refinement(mut self, refinement: Refinement) -> Self {
        self.refinement = refinement;
        self
    }

    /// Checks every part.
    ///
    /// # Errors
    /// Those of [`HarrisParams::validate`] and [`Selection::validate`], and
    /// [`FeaturesError::InvalidParameter`] for a gradient refinement of radius 0.
    pub fn validate(&self) -> Result<()> {
        self.harris.validate()?;
        self.selection.validate()?;
        check_refinement(self.refinement)
    }
}

fn check_refinement(refinement: Refinement) -> Result<()> {
    if refinement == (Refinement::Gradient { radius: 0 }) {
        return Err(FeaturesError::InvalidParameter {
            name: "refinement radius",
            expected: ">= 1",
            value: 0.0,
        });
    }
    Ok(())
}

/// Selects corners from a response image (Harris, Shi–Tomasi, or any other), strongest
/// first, at their integer peaks (refine them with [`refine_corners`]). An empty image,
/// or one with no positive response, yields no corners.
///
/// # Errors
/// [`FeaturesError::InvalidParameter`] from [`Selection::validate`];
/// [`FeaturesError::NonFiniteResponse`] for a NaN or infinite response pixel.
pub fn select_corners(response: ImageView<'_>, selection: &Selection) -> Result<Vec<Corner>> {
    selection.validate()?;
    Ok(peaks(response, selection, selection.margin.unwrap_or(0), Exec::Seq)?
        .into_iter()
        .map(|(v, x, y)| Corner { row: x as f32, col: y as f32, response: v })
        .collect())
}

/// How the selection runs: on this thread, or its scans by bands of rows on rayon's
/// threads. The corners are the same: the maximum of maxima is the maximum, the bands'
/// candidates are concatenated in raster order, and the sort's order is total (no two
/// candidates share a pixel), so any sort gives the one order.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Exec {
    Seq,
    #[cfg(feature = "rayon")]
    Par,
}

/// Rows per band of the threaded scans: four bands per thread, at least 64 rows each.
#[cfg(feature = "rayon")]
fn scan_band_rows(rows: usize) -> usize {
    rows.div_ceil(4 * rayon::current_num_threads().max(1)).max(64)
}

/// The selected integer peaks `(response, row, col)`, strongest first.
fn peaks(
    response: ImageView<'_>,
    params: &Selection,
    margin: usize,
    exec: Exec,
) -> Result<Vec<(f32, usize, usize)>> {
    let (rows, cols) = (response.rows(), response.cols());
    let r = response.data();
    let (max, finite) = match exec {
        Exec::Seq => max_response(r),
        #[cfg(feature = "rayon")]
        Exec::Par => {
            use rayon::prelude::*;
            r.par_chunks(scan_band_rows(rows) * cols.max(1))
                .map(max_response)
                .reduce(|| (0.0, true), |(m, f), (n, g)| (if n > m { n } else { m }, f && g))
        }
    };
    if !finite {
        let at = r.iter().position(|v| !v.is_finite()).expect("a non-finite pixel was seen");
        return Err(FeaturesError::NonFiniteResponse { row: at / cols, col: at % cols });
    }
    if max <= 0.0 || rows == 0 || cols == 0 {
        return Ok(Vec::new());
    }
    // quality_level ≥ 0, so anything above the threshold is also positive
    let threshold = (params.quality_level * f64::from(max)) as f32;
    let m = margin;
    let nr = params.nms_radius;
    let scan = |band: std::ops::Range<usize>| {
        let mut found = Vec::new();
        for x in band {
            let row = &r[x * cols..(x + 1) * cols];
            for y in m..cols.saturating_sub(m) {
                let v = row[y];
                if v > threshold && is_peak(r, rows, cols, x, y, nr) {
                    found.push((v, x, y));
                }
            }
        }
        found
    };
    let order = |a: &(f32, usize, usize), b: &(f32, usize, usize)| {
        b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2))
    };
    let inner = m..rows.saturating_sub(m);
    let candidates = match exec {
        Exec::Seq => {
            let mut c = scan(inner);
            c.sort_by(order);
            c
        }
        #[cfg(feature = "rayon")]
        Exec::Par => {
            use rayon::prelude::*;
            let band = scan_band_rows(rows);
            let parts: Vec<Vec<_>> = (0..inner.len().div_ceil(band))
                .into_par_iter()
                .map(|k| scan(inner.start + k * band..(inner.start + (k + 1) * band).min(inner.end)))
                .collect();
            let mut c = parts.concat();
            c.par_sort_unstable_by(order);
            c
        }
    };
    Ok(space_out(&candidates, params.min_distance, params.max_corners.unwrap_or(usize::MAX), rows, cols))
}

/// The largest response (0 if none is positive), and whether every pixel is finite,
/// sixteen lanes at a time: `v·0` is 0 for a finite `v` and NaN otherwise, and NaN
/// survives the sum.
fn max_response(r: &[f32]) -> (f32, bool) {
    let (mut lanes, mut probe) = ([0.0f32; 16], [0.0f32; 16]);
    let chunks = r.chunks_exact(16);
    let tail = chunks.remainder();
    for c in chunks {
        for l in 0..16 {
            lanes[l] = if c[l] > lanes[l] { c[l] } else { lanes[l] };
            probe[l] += c[l] * 0.0;
        }
    }
    let m = tail.iter().fold(0.0f32, |m, &v| if v > m { v } else { m });
    let p = tail.iter().fold(probe.iter().sum::<f32>(), |p, &v| p + v * 0.0);
    (lanes.iter().fold(m, |m, &v| m.max(v)), p == 0.0)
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
    // saturating: an nms_radius near usize::MAX means "the whole image", never a wrap
    for i in x.saturating_sub(nr)..x.saturating_add(nr).saturating_add(1).min(rows) {
        for j in y.saturating_sub(nr)..y.saturating_add(nr).saturating_add(1).min(cols) {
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
    min_distance: f64,
    max: usize,
    rows: usize,
    cols: usize,
) -> Vec<(f32, usize, usize)> {
    let mut kept: Vec<(f32, usize, usize)> = Vec::new();
    if min_distance <= 0.0 {
        kept.extend(candidates.iter().take(max));
        return kept;
    }
    let cell = min_distance.max(1.0);
    let (gr, gc) = ((rows as f64 / cell).ceil() as usize + 1, (cols as f64 / cell).ceil() as usize + 1);
    let mut grid: Vec<Vec<(usize, usize)>> = vec![Vec::new(); gr * gc];
    let d2 = min_distance * min_distance;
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

/// The Harris response, the selection of its maxima and the refinement, in one call
/// (OpenCV's `goodFeaturesToTrack` followed by `cornerSubPix`). An empty image has no
/// corners (an empty list, not an error).
///
/// With the defaults of [`CornerParams`] the corners of a blurred, noisy, rotated
/// checkerboard come out well under 0.1 px from the truth (a test measures it), and no
/// corner is made of the image frame whatever the border rule (see [`Selection::margin`]).
///
/// ```
/// use vesta_features::{detect_corners, Border, CornerParams, Image};
/// // one bright square: four corners, at its corner pixels' outer edges
/// let img = Image::from_fn(40, 40, |row, col| if (10..30).contains(&row) && (10..30).contains(&col) { 1.0 } else { 0.0 });
/// let corners = detect_corners(&img, &CornerParams::default(), Border::default()).unwrap();
/// assert_eq!(corners.len(), 4);
/// ```
///
/// # Errors
/// The errors of [`CornerParams::validate`], and of [`harris_response`] for a non-empty
/// image; [`FeaturesError::NonFiniteResponse`] when the response overflows `f32` (an
/// image of very large contrast; see that variant).
pub fn detect_corners<'a>(
    image: impl Into<ImageView<'a>>,
    params: &CornerParams,
    border: Border,
) -> Result<Vec<Corner>> {
    detect(
        image.into(),
        params,
        border,
        |i, p, b| harris_response(i, p, b),
        |i, b| gradients(i, b),
        Exec::Seq,
    )
}

/// Harris response (by `harris`), selection and refinement (on gradients by `grad`): the
/// one sequence of [`detect_corners`] and its threaded twin.
fn detect(
    image: ImageView<'_>,
    params: &CornerParams,
    border: Border,
    harris: impl FnOnce(ImageView<'_>, &HarrisParams, Border) -> Result<vesta_conv::Image>,
    grad: impl FnOnce(ImageView<'_>, Border) -> Result<crate::Gradients>,
    exec: Exec,
) -> Result<Vec<Corner>> {
    // the parts of CornerParams::validate, the window's taps kept for the margin
    let taps = params.harris.validate()?;
    params.selection.validate()?;
    check_refinement(params.refinement)?;
    if image.is_empty() {
        return Ok(Vec::new());
    }
    let response = harris(image, &params.harris, border)?;
    let support = 1 + taps.len() / 2;
    let margin = params.selection.margin.unwrap_or(support);
    let integer: Vec<Corner> = peaks(response.view(), &params.selection, margin, exec)?
        .into_iter()
        .map(|(v, x, y)| Corner { row: x as f32, col: y as f32, response: v })
        .collect();
    refine_with(image, response.view(), &integer, params.refinement, border, grad)
}

/// [`detect_corners`] on all of rayon's threads (feature `rayon`): the Harris response,
/// the gradients of the refinement, and the selection's scans for the maximum and the
/// candidate peaks by bands of rows, the candidates' sort on all threads; the greedy
/// spacing and the refinement as before. Bitwise identical results.
#[cfg(feature = "rayon")]
pub(crate) mod par {
    use super::{Corner, CornerParams, Exec, detect};
    use crate::Result;
    use vesta_conv::{Border, ImageView};

    /// [`crate::detect_corners`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::detect_corners`].
    pub fn detect_corners<'a>(
        image: impl Into<ImageView<'a>>,
        params: &CornerParams,
        border: Border,
    ) -> Result<Vec<Corner>> {
        detect(
            image.into(),
            params,
            border,
            |i, p, b| crate::harris::par::harris_response(i, p, b),
            |i, b| crate::gradient::par::gradients(i, b),
            Exec::Par,
        )
    }
}

/// Refines corners to sub-pixel positions. [`Refinement::Parabola`] and
/// [`Refinement::Quadratic`] fit the `response` around each corner's integer peak (the
/// corners' positions are rounded to find it); [`Refinement::Gradient`] works on the
/// `image`'s gradients. The two images must have the same shape.
///
/// The gradient method is that of OpenCV's `cornerSubPix` (Förstner's operator): for
/// the true corner `q`, every image gradient `g(p)` near it is orthogonal to `q − p` (on a
/// flat patch `g = 0`, on an edge through `q` the gradient is normal to the edge). So `q`
/// minimises
///
/// $$ \sum_p w(p)\, \big(g(p)^{\mathsf T} (q - p)\big)^2, \qquad\text{that is}\qquad \Big(\sum_p w\, g g^{\mathsf T}\Big) q = \sum_p w\, g g^{\mathsf T} p , $$
///
/// over the pixels `p` of a `(2·radius + 1)²` window with Gaussian weights `w` of
/// σ = `radius / 2` around the current estimate. The solve is iterated (at most 20
/// times, until the update is below `10⁻³` px); a corner whose system is singular, or
/// that would move more than `radius` or out of the image (beyond its pixels' outer
/// edges), keeps its position. Gradients are the Sobel
/// gradients of [`crate::gradients`] under `border`. The response is kept as is.
///
/// # Errors
/// [`FeaturesError::Conv`] for an empty image or a non-finite border constant;
/// [`FeaturesError::InvalidParameter`] for a gradient refinement of radius 0 or a corner
/// whose position is not finite (`value` is its index);
/// [`FeaturesError::ShapeMismatch`] for a response of another shape than the image.
pub fn refine_corners<'a>(
    image: impl Into<ImageView<'a>>,
    response: ImageView<'_>,
    corners: &[Corner],
    refinement: Refinement,
    border: Border,
) -> Result<Vec<Corner>> {
    refine_with(image.into(), response, corners, refinement, border, |i, b| gradients(i, b))
}

/// [`refine_corners`] with the image's gradients computed by `grad`.
fn refine_with(
    image: ImageView<'_>,
    response: ImageView<'_>,
    corners: &[Corner],
    refinement: Refinement,
    border: Border,
    grad: impl FnOnce(ImageView<'_>, Border) -> Result<crate::Gradients>,
) -> Result<Vec<Corner>> {
    check_refinement(refinement)?;
    if (response.rows(), response.cols()) != (image.rows(), image.cols()) {
        return Err(FeaturesError::ShapeMismatch {
            what: "response",
            rows: image.rows(),
            cols: image.cols(),
            got_rows: response.rows(),
            got_cols: response.cols(),
        });
    }
    if image.is_empty() {
        return Err(vesta_conv::ConvError::EmptyImage { rows: image.rows(), cols: image.cols() }.into());
    }
    let (rows, cols) = (image.rows(), image.cols());
    let integer = |k: &Corner| {
        let clamp = |v: f32, n: usize| (v.round().max(0.0) as usize).min(n.saturating_sub(1));
        (clamp(k.row, rows), clamp(k.col, cols))
    };
    let on_response = |hessian: bool| {
        corners
            .iter()
            .map(|k| {
                let (x, y) = integer(k);
                let (dx, dy) = refine(response.data(), rows, cols, x, y, hessian);
                Corner { row: x as f32 + dx, col: y as f32 + dy, response: k.response }
            })
            .collect()
    };
    if let Some(i) = corners.iter().position(|k| !(k.row.is_finite() && k.col.is_finite())) {
        return Err(FeaturesError::InvalidParameter {
            name: "corner position",
            expected: "finite",
            value: i as f64,
        });
    }
    let radius = match refinement {
        Refinement::None => return Ok(corners.to_vec()),
        Refinement::Parabola => return Ok(on_response(false)),
        Refinement::Quadratic => return Ok(on_response(true)),
        Refinement::Gradient { radius } => radius,
    };
    let g = grad(image, border)?;
    let rad = radius as isize;
    let inv2s2 = 2.0 / (radius as f64 * radius as f64); // 1 / (2σ²) with σ = radius / 2
    Ok(corners
        .iter()
        .map(|k| {
            let start = (f64::from(k.row), f64::from(k.col));
            let mut q = start;
            for _ in 0..20 {
                // positions far outside the image saturate, and their windows are empty
                let (cx, cy) = (q.0.round() as isize, q.1.round() as isize);
                let (mut a, mut b, mut c, mut bx, mut by) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
                for px in cx.saturating_sub(rad).max(0)..=cx.saturating_add(rad).min(rows as isize - 1) {
                    for py in cy.saturating_sub(rad).max(0)..=cy.saturating_add(rad).min(cols as isize - 1) {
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
            // a solution that moved too far, left the image or is not a number is no
            // refinement: the corner keeps its position
            let inside =
                (-0.5..=rows as f64 - 0.5).contains(&q.0) && (-0.5..=cols as f64 - 0.5).contains(&q.1);
            if (q.0 - start.0).hypot(q.1 - start.1) > radius as f64 || !inside {
                q = start;
            }
            Corner { row: q.0 as f32, col: q.1 as f32, response: k.response }
        })
        .collect())
}
