//! From images to geometry: the pixels of strong edges as points of the plane, ready for
//! `vesta-ransac`.

use crate::{FeaturesError, Result};
use glam::DVec2;
use vesta_conv::ImageView;

/// Which pixels of a gradient-magnitude image count as edge pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EdgeThreshold {
    /// Pixels with a value of at least this (finite, `≥ 0`; a pixel value, so `f32` as
    /// the images are).
    Absolute(f32),
    /// The strongest pixels: those strictly above the `q`-quantile of the image's finite
    /// values, `q ∈ [0, 1]` (`0.96` keeps at most the top 4 %). The quantile is the
    /// nearest-rank one: the value of rank `⌈q·n⌉` (at least 1) in ascending order of the
    /// `n` finite pixels.
    Quantile(f64),
}

/// The edge pixels of a gradient-magnitude image (say [`crate::gradient_magnitude`])
/// as points of the plane, in the workspace's geometry convention: pixel `(row, col)`
/// is the point `DVec2 { x: col, y: row }` (`x` to the right, `y` down, pixel centres at
/// integers; OpenCV's `(x, y)`). Pixels closer than `margin` to the image edge are
/// skipped (the gradient there is partly the border rule's). Points come in raster
/// order (row by row, left to right); non-finite pixels are never edge pixels.
///
/// ```
/// use vesta_features::{edge_points, EdgeThreshold, Image};
/// let mut g = Image::zeros(4, 5);
/// g[(1, 3)] = 2.0; // row 1, column 3
/// g[(2, 1)] = 0.5;
/// let pts = edge_points(g.view(), EdgeThreshold::Absolute(1.0), 0).unwrap();
/// assert_eq!(pts, vec![vesta_features::glam::DVec2::new(3.0, 1.0)]);
/// // the top 10 % of 20 pixels: above the value of rank 18, which is 0
/// assert_eq!(edge_points(g.view(), EdgeThreshold::Quantile(0.9), 0).unwrap().len(), 2);
/// ```
///
/// # Errors
/// [`FeaturesError::InvalidParameter`] for a threshold that is negative or not finite,
/// or a quantile outside `[0, 1]`.
pub fn edge_points(magnitude: ImageView<'_>, threshold: EdgeThreshold, margin: usize) -> Result<Vec<DVec2>> {
    // an empty image has no rows worth walking, however many it claims
    let (rows, cols) = if magnitude.is_empty() { (0, 0) } else { (magnitude.rows(), magnitude.cols()) };
    let rows_in = margin..rows.saturating_sub(margin);
    let cols_in = margin..cols.saturating_sub(margin);
    let keep: Box<dyn Fn(f32) -> bool> = match threshold {
        EdgeThreshold::Absolute(t) => {
            if !(t.is_finite() && t >= 0.0) {
                return Err(FeaturesError::InvalidParameter {
                    name: "threshold",
                    expected: "finite and >= 0",
                    value: f64::from(t),
                });
            }
            Box::new(move |v: f32| v >= t)
        }
        EdgeThreshold::Quantile(q) => {
            if !(0.0..=1.0).contains(&q) {
                return Err(FeaturesError::InvalidParameter {
                    name: "quantile",
                    expected: "in [0, 1]",
                    value: q,
                });
            }
            let mut values: Vec<f32> = magnitude.data().iter().copied().filter(|v| v.is_finite()).collect();
            if values.is_empty() {
                return Ok(Vec::new());
            }
            let rank = ((q * values.len() as f64).ceil() as usize).clamp(1, values.len());
            let (_, &mut cut, _) = values.select_nth_unstable_by(rank - 1, f32::total_cmp);
            Box::new(move |v: f32| v > cut)
        }
    };
    let mut out = Vec::new();
    for row in rows_in {
        let line = magnitude.row(row);
        for col in cols_in.clone() {
            let v = line[col];
            if v.is_finite() && keep(v) {
                out.push(DVec2::new(col as f64, row as f64));
            }
        }
    }
    Ok(out)
}
