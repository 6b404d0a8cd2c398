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
    // A ring of five rows filtered along the row at the kept columns (unscaled, ×16),
    // keyed by their position (−2 ..= rows + 1): output row i reads positions 2i − 2 ..
    // 2i + 2, so consecutive rows share three and compute two, and five consecutive
    // positions never share a slot. The input is read once and nothing of its size is
    // stored.
    let mut ring = vec![0.0f32; 5 * out_cols];
    let mut tags = [isize::MIN; 5];
    let (mut ext, mut even, mut odd) = ([0.0f32; 4], vec![0.0f32; out_cols + 2], vec![0.0f32; out_cols + 2]);
    let outside = border.constant() * 16.0;
    let mut data = crate::cache::take(out_rows * out_cols);
    for i in 0..out_rows {
        let c = 2 * i as isize;
        for q in c - 2..=c + 2 {
            let slot = q.rem_euclid(5) as usize;
            if tags[slot] == q {
                continue;
            }
            tags[slot] = q;
            let out = &mut ring[slot * out_cols..(slot + 1) * out_cols];
            match border.map_index(q, rows) {
                None => out.fill(outside),
                Some(p) => {
                    // positions 2k − 2 and 2k − 1 of the row, k = 0 ..= out_cols + 1: the
                    // in-image pairs straight from the row, the two ends through the border
                    let src = image.row(p);
                    let pairs = src.len() / 2;
                    for ((pair, e), o) in src.chunks_exact(2).zip(&mut even[1..]).zip(&mut odd[1..]) {
                        (*e, *o) = (pair[0], pair[1]);
                    }
                    border.extend(src, -2, &mut ext[..2]);
                    (even[0], odd[0]) = (ext[0], ext[1]);
                    let n = 2 * (out_cols + 1 - pairs);
                    border.extend(src, 2 * pairs as isize, &mut ext[..n]);
                    for (k, pair) in ext[..n].chunks_exact(2).enumerate() {
                        (even[pairs + 1 + k], odd[pairs + 1 + k]) = (pair[0], pair[1]);
                    }
                    // 6 c + 4 (l + r) + (ll + rr), OpenCV's order
                    let taps = even.iter().zip(&even[1..]).zip(&even[2..]).zip(odd.iter().zip(&odd[1..]));
                    for (o, (((e0, e1), e2), (o0, o1))) in out.iter_mut().zip(taps) {
                        *o = e1 * 6.0 + (o0 + o1) * 4.0 + (e0 + e2);
                    }
                }
            }
        }
        let row = |q: isize| {
            let slot = q.rem_euclid(5) as usize;
            &ring[slot * out_cols..(slot + 1) * out_cols]
        };
        let (r0, r1, r2, r3, r4) = (row(c - 2), row(c - 1), row(c), row(c + 1), row(c + 2));
        let rows5 = r0.iter().zip(r1).zip(r2).zip(r3).zip(r4);
        data.extend(rows5.map(|((((a, b), m), d), e)| (m * 6.0 + (b + d) * 4.0 + (a + e)) * (1.0 / 256.0)));
    }
    Image::new(out_rows, out_cols, data)
}

/// A Gaussian pyramid: the image, then [`pyr_down`] of each level, `max_level + 1`
/// images in all (OpenCV's `maxLevel`: 0 is the image alone), finest first. The image
/// itself is borrowed, not copied; the levels above it are owned.
///
/// ```
/// use vesta_conv::{Border, Image, Pyramid};
/// let img = Image::zeros(100, 60);
/// let p = Pyramid::build(img.view(), 3, Border::Reflect101).unwrap();
/// let sizes: Vec<_> = (0..p.len()).map(|k| p.level(k).map(|l| (l.rows(), l.cols()))).collect();
/// assert_eq!(sizes, [Some((100, 60)), Some((50, 30)), Some((25, 15)), Some((13, 8))]);
/// assert!(p.level(4).is_none());
/// ```
#[derive(Clone, Debug)]
pub struct Pyramid<'a> {
    base: ImageView<'a>,
    above: Vec<Image>,
}

impl<'a> Pyramid<'a> {
    /// The pyramid of `image` with `max_level` levels above it.
    ///
    /// # Errors
    /// [`ConvError::TooLarge`] for `max_level` above [`MAX_PYRAMID_LEVELS`]; as
    /// [`pyr_down`].
    pub fn build(image: ImageView<'a>, max_level: usize, border: Border) -> Result<Self> {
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
        let mut above: Vec<Image> = Vec::with_capacity(max_level);
        for _ in 0..max_level {
            let next = pyr_down(above.last().map_or(image, Image::view), border)?;
            above.push(next);
        }
        Ok(Self { base: image, above })
    }

    /// Level `k` (0 is the image), if there is one.
    pub fn level(&self, k: usize) -> Option<ImageView<'_>> {
        match k {
            0 => Some(self.base),
            _ => self.above.get(k - 1).map(Image::view),
        }
    }

    /// `max_level + 1`.
    pub fn len(&self) -> usize {
        1 + self.above.len()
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
