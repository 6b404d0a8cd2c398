//! Gaussian image pyramids (OpenCV's `pyrDown`) and bilinear sampling at sub-pixel
//! positions: what pyramidal feature tracking reads.

use crate::{Border, ConvError, Image, ImageView, Result};

/// The most levels above the base a [`Pyramid`] builds (a level of a 1 × 1 image is
/// 1 × 1 again: past about 30 levels every image is one pixel).
pub const MAX_PYRAMID_LEVELS: usize = 64;

/// The size of the next level down, as OpenCV's `pyrDown` makes it:
/// `(⌈rows/2⌉, ⌈cols/2⌉)`.
///
/// ```
/// assert_eq!(vesta_conv::pyr_down_size(1080, 1920), (540, 960));
/// assert_eq!(vesta_conv::pyr_down_size(5, 1), (3, 1));
/// ```
pub fn pyr_down_size(rows: usize, cols: usize) -> (usize, usize) {
    (rows / 2 + rows % 2, cols / 2 + cols % 2)
}

/// One level down a Gaussian pyramid: the 5-tap binomial kernel `[1, 4, 6, 4, 1] / 16`
/// along both axes, then every second row and column, as OpenCV's `pyrDown`:
///
/// $$ D(i, j) = \frac{1}{256} \sum_{a=-2}^{2} \sum_{b=-2}^{2} w_a w_b\, I(2i + a,\ 2j + b), \qquad w = (1, 4, 6, 4, 1), $$
///
/// of size [`pyr_down_size`], `I` read outside the image by `border` (OpenCV's default is
/// [`Border::Reflect101`]). Only the kept pixels are computed. The sums are taken in
/// OpenCV's order (`6 c + 4 (l + r) + (ll + rr)` along a row, then the same down the
/// column, times `1/256`), so that `f32` results agree with `cv2.pyrDown` to rounding.
/// Pixels are filtered as the crate's filters do: a NaN reaches the outputs that read it.
///
/// ```
/// use vesta_conv::{pyr_down, Border, Image};
/// // a constant image stays constant; a 5 × 4 image becomes 3 × 2
/// let out = pyr_down(Image::filled(5, 4, 0.5).view(), Border::Reflect101).unwrap();
/// assert_eq!((out.rows(), out.cols()), (3, 2));
/// assert!(out.data().iter().all(|&v| v == 0.5));
/// ```
///
/// # Errors
/// [`ConvError::EmptyImage`]; [`ConvError::NonFiniteBorder`] for a non-finite
/// [`Border::Constant`].
pub fn pyr_down(image: ImageView<'_>, border: Border) -> Result<Image> {
    border.validate()?;
    let (rows, cols) = (image.rows(), image.cols());
    if rows == 0 || cols == 0 {
        return Err(ConvError::EmptyImage { rows, cols });
    }
    let (out_rows, out_cols) = pyr_down_size(rows, cols);
    // each source row filtered along the row at the kept columns, unscaled (×16)
    let mut ext = vec![0.0f32; 2 * out_cols + 4];
    let row_pass = |r: usize, ext: &mut [f32], out: &mut [f32]| {
        border.extend(image.row(r), -2, ext);
        for (j, o) in out.iter_mut().enumerate() {
            let e = &ext[2 * j..2 * j + 5];
            *o = e[2] * 6.0 + (e[1] + e[3]) * 4.0 + (e[0] + e[4]);
        }
    };
    let mut h = vec![0.0f32; rows * out_cols];
    for (r, out) in h.chunks_exact_mut(out_cols).enumerate() {
        row_pass(r, &mut ext, out);
    }
    // a row outside the image under a constant rule: the constant, ×16 by the row pass
    let outside = vec![border_constant(border) * 16.0; out_cols];
    let at = |i: isize| -> &[f32] {
        match border.map_index(i, rows) {
            Some(p) => &h[p * out_cols..(p + 1) * out_cols],
            None => &outside,
        }
    };
    let mut data = Vec::with_capacity(out_rows * out_cols);
    for i in 0..out_rows {
        let c = 2 * i as isize;
        let (r0, r1, r2, r3, r4) = (at(c - 2), at(c - 1), at(c), at(c + 1), at(c + 2));
        data.extend(
            (0..out_cols).map(|j| (r2[j] * 6.0 + (r1[j] + r3[j]) * 4.0 + (r0[j] + r4[j])) * (1.0 / 256.0)),
        );
    }
    Image::new(out_rows, out_cols, data)
}

/// The value of a constant rule (0 for the others, which never read it).
fn border_constant(border: Border) -> f32 {
    match border {
        Border::Constant(v) => v,
        _ => 0.0,
    }
}

/// A Gaussian pyramid: the image, then [`pyr_down`] of each level, `max_level + 1`
/// images in all (OpenCV's `maxLevel`: 0 is the image alone), finest first.
///
/// ```
/// use vesta_conv::{Border, Image, Pyramid};
/// let p = Pyramid::build(Image::zeros(100, 60).view(), 3, Border::Reflect101).unwrap();
/// let sizes: Vec<_> = p.levels().iter().map(|l| (l.rows(), l.cols())).collect();
/// assert_eq!(sizes, [(100, 60), (50, 30), (25, 15), (13, 8)]);
/// ```
#[derive(Clone, Debug)]
pub struct Pyramid {
    levels: Vec<Image>,
}

impl Pyramid {
    /// The pyramid of `image` with `max_level` levels above it.
    ///
    /// # Errors
    /// [`ConvError::TooLarge`] for `max_level` above [`MAX_PYRAMID_LEVELS`]; as
    /// [`pyr_down`].
    pub fn build(image: ImageView<'_>, max_level: usize, border: Border) -> Result<Self> {
        if max_level > MAX_PYRAMID_LEVELS {
            return Err(ConvError::TooLarge {
                what: "pyramid levels",
                requested: max_level,
                max: MAX_PYRAMID_LEVELS,
            });
        }
        border.validate()?;
        if image.is_empty() {
            return Err(ConvError::EmptyImage { rows: image.rows(), cols: image.cols() });
        }
        let mut levels = Vec::with_capacity(max_level + 1);
        levels.push(image.to_image());
        for _ in 0..max_level {
            let next = pyr_down(levels.last().expect("the base").view(), border)?;
            levels.push(next);
        }
        Ok(Self { levels })
    }

    /// The levels, finest (the image itself) first.
    pub fn levels(&self) -> &[Image] {
        &self.levels
    }

    /// Level `k` (0 is the image), if there is one.
    pub fn level(&self, k: usize) -> Option<&Image> {
        self.levels.get(k)
    }

    /// `max_level + 1`.
    pub fn len(&self) -> usize {
        self.levels.len()
    }

    /// Never empty (there is always the image).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// The image at the sub-pixel position `(row, col)` (pixel centres at integers, the
/// workspace's convention), interpolated bilinearly between the four pixels around it:
///
/// $$ I(r_0 + a,\ c_0 + b) = (1 - a)(1 - b)\, I_{00} + (1 - a)\, b\, I_{01} + a (1 - b)\, I_{10} + a\, b\, I_{11}, \qquad 0 \le a, b < 1. $$
///
/// `None` outside `[0, rows − 1] × [0, cols − 1]` or for a non-finite position (a tracker
/// reports such a point as out of the image rather than guessing a border). The weights are
/// computed in `f64`.
///
/// ```
/// use vesta_conv::{sample_bilinear, Image};
/// let img = Image::from_fn(2, 2, |r, c| (10 * r + c) as f32); // 0 1 / 10 11
/// assert_eq!(sample_bilinear(img.view(), 0.5, 0.5), Some(5.5));
/// assert_eq!(sample_bilinear(img.view(), 1.0, 1.0), Some(11.0));
/// assert_eq!(sample_bilinear(img.view(), 1.5, 0.0), None);
/// ```
pub fn sample_bilinear(image: ImageView<'_>, row: f64, col: f64) -> Option<f32> {
    let (rows, cols) = (image.rows(), image.cols());
    if rows == 0 || cols == 0 || !(row >= 0.0 && col >= 0.0) {
        return None;
    }
    let (max_r, max_c) = ((rows - 1) as f64, (cols - 1) as f64);
    if !(row <= max_r && col <= max_c) {
        return None;
    }
    // the top-left pixel, kept inside so that the last row and column interpolate with a
    // weight of 0 on the pixel past them
    let r0 = (row.floor() as usize).min(rows.saturating_sub(2));
    let c0 = (col.floor() as usize).min(cols.saturating_sub(2));
    let (a, b) = (row - r0 as f64, col - c0 as f64);
    let r1 = (r0 + 1).min(rows - 1);
    let c1 = (c0 + 1).min(cols - 1);
    let px = |r: usize, c: usize| f64::from(image.row(r)[c]);
    let v =
        (1.0 - a) * ((1.0 - b) * px(r0, c0) + b * px(r0, c1)) + a * ((1.0 - b) * px(r1, c0) + b * px(r1, c1));
    Some(v as f32)
}
