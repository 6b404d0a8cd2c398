//! Sobel gradients (homework equation 5) as true convolutions, and the gradient
//! magnitude (equation 6) and orientation in one fused pass.
//!
//! # Sign convention
//! With `x` the row and `y` the column and the kernel flipped, as equation (3) demands,
//!
//! $$ \nabla_h(x, y) = (G_h * I)(x, y) = \sum_{i=-1}^{1} s_i \,\big\[ I(x - i, y - 1) - I(x - i, y + 1) \big\], \qquad s = (1, 2, 1), $$
//!
//! which is **positive where the intensity decreases** along `y` (to the right), and
//! likewise `∇v = G_v * I` is positive where it decreases along `x` (downwards).
//! `cv2.Sobel(dx=1)` correlates instead and returns `−∇h` (and `dy=1` returns `−∇v`);
//! `skimage.filters.sobel_h/v` also correlate and divide by 4, and `skimage.filters.sobel`
//! returns the magnitude divided by `4√2`. The magnitude, equation (6), is the same for all.

use crate::Result;
use vesta_conv::{
    Border, BorderedRows, Image, ImageBuilder, ImageView, ImageViewMut, OutRow, Pixel, PushRow,
};

/// The two Sobel gradient images of equation (5).
#[derive(Clone, Debug, PartialEq)]
pub struct Gradients {
    /// `∇h = G_h * I`: positive where the intensity decreases to the right.
    pub h: Image,
    /// `∇v = G_v * I`: positive where the intensity decreases downwards.
    pub v: Image,
}

/// Pixels per vector chunk: the streaming layer's [`vesta_conv::ROW_CHUNK`].
const L: usize = vesta_conv::ROW_CHUNK;

fn lanes(src: &[f32], at: usize) -> &[f32; L] {
    src[at..at + L].try_into().expect("chunk in range")
}

/// What a fused pass writes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Output {
    Both,
    Magnitude,
    Orientation,
}

/// Sobel at every column of a row from the three rows `a = I(x−1)`, `b = I(x)`,
/// `c = I(x+1)`, each extended by one column per side (`len = n + 2`).
#[inline(always)]
fn sobel_at(a: &[f32], b: &[f32], c: &[f32], k: usize) -> (f32, f32) {
    stencil([a[k], a[k + 1], a[k + 2]], [b[k], b[k + 2]], [c[k], c[k + 1], c[k + 2]])
}

/// The Sobel stencil of equation (5), the one place its arithmetic is written: from the
/// rows above (`a`), at (`b`, its left and right pixels) and below (`c`) a pixel, each
/// at the columns left, at and right of it,
/// `∇h = (a₋ − a₊) + 2(b₋ − b₊) + (c₋ − c₊)` and `∇v = (a₋ − c₋) + 2(a₀ − c₀) + (a₊ − c₊)`,
/// with fused multiply-adds in this order on every path. The two are one formula, the
/// second on the transposed neighbourhood, so transposing an image swaps its gradients
/// exactly; and the differences come first, so that a flat image of any finite level
/// (even near `f32::MAX`) has gradient 0, not `inf − inf`.
#[inline(always)]
fn stencil(a: [f32; 3], b: [f32; 2], c: [f32; 3]) -> (f32, f32) {
    let (e0, e1, e2) = (a[0] - a[2], b[0] - b[1], c[0] - c[2]);
    let (d0, d1, d2) = (a[0] - c[0], a[1] - c[1], a[2] - c[2]);
    (e1.mul_add(2.0, e0) + e2, d1.mul_add(2.0, d0) + d2)
}

/// The stencil at the `L` pixels from column `y`: the same operations as [`sobel_at`],
/// lane by lane, on fixed-size chunks the compiler keeps in vector registers.
#[inline(always)]
fn sobel_chunk(a: &[f32], b: &[f32], c: &[f32], y: usize) -> ([f32; L], [f32; L]) {
    let (a0, a1, a2) = (lanes(a, y), lanes(a, y + 1), lanes(a, y + 2));
    let (b0, b2) = (lanes(b, y), lanes(b, y + 2));
    let (c0, c1, c2) = (lanes(c, y), lanes(c, y + 1), lanes(c, y + 2));
    let mut h = [0.0f32; L];
    let mut v = [0.0f32; L];
    for l in 0..L {
        (h[l], v[l]) = stencil([a0[l], a1[l], a2[l]], [b0[l], b2[l]], [c0[l], c1[l], c2[l]]);
    }
    (h, v)
}

vesta_linalg::simd_fn! {
    /// One output row of the fused pass: the gradients of `n = out0.len()` pixels, then the
    /// chosen output (`out1` is used for `Both` only). The vector chunks perform the same
    /// operations as [`sobel_at`], lane by lane.
    fn sobel_row(a: &[f32], b: &[f32], c: &[f32], output: Output, out0: &mut OutRow<'_>, out1: &mut OutRow<'_>) {
        let n = out0.len();
        let finish = |h: f32, v: f32| match output {
            Output::Magnitude => h.mul_add(h, v * v).sqrt(),
            Output::Orientation => v.atan2(h),
            Output::Both => h,
        };
        let mut y = 0;
        if output != Output::Orientation {
            while y + L <= n {
                let (h, v) = sobel_chunk(a, b, c, y);
                if output == Output::Both {
                    out0.put(y, &h);
                    out1.put(y, &v);
                } else {
                    let mut m = [0.0f32; L];
                    for l in 0..L {
                        m[l] = h[l].mul_add(h[l], v[l] * v[l]).sqrt();
                    }
                    out0.put(y, &m);
                }
                y += L;
            }
        }
        for k in y..n {
            let (h, v) = sobel_at(a, b, c, k);
            out0.set(k, finish(h, v));
            if output == Output::Both {
                out1.set(k, v);
            }
        }
    }
}

/// The fused pass over the output rows `first..first + out0.len() / cols` (a band),
/// written to `out0` (and `out1` for [`Output::Both`]) from their first element. Each
/// row is computed from the three input rows around it alone, so bands computed apart
/// give the bits of one pass over the whole image.
fn fused_band<P: Pixel>(
    image: ImageView<'_, P>,
    border: Border,
    output: Output,
    first: usize,
    out0: &mut [f32],
    out1: &mut [f32],
) -> Result<()> {
    let cols = image.cols();
    let mut window = BorderedRows::new(image, border, 1, 3)?;
    for k in 0..out0.len() / cols.max(1) {
        let w = window.window((first + k) as isize - 1);
        let r = k * cols..(k + 1) * cols;
        let o1 = if output == Output::Both { &mut out1[r.clone()] } else { &mut out1[..0] };
        sobel_row(w.row(0), w.row(1), w.row(2), output, &mut OutRow::new(&mut out0[r]), &mut OutRow::new(o1));
    }
    Ok(())
}

/// The fused pass over the output rows `rows`, pushed in order into `o0` (and `o1` for
/// [`Output::Both`]): each row straight into the new images' memory ([`ImageBuilder`] or
/// one thread's [`vesta_conv::Band`] of it), never zero-filled first.
fn fused_rows<P: Pixel, B: PushRow>(
    image: ImageView<'_, P>,
    border: Border,
    output: Output,
    rows: std::ops::Range<usize>,
    o0: &mut B,
    mut o1: Option<&mut B>,
) -> Result<()> {
    let mut window = BorderedRows::new(image, border, 1, 3)?;
    for x in rows {
        let w = window.window(x as isize - 1);
        let (a, b, c) = (w.row(0), w.row(1), w.row(2));
        o0.push_row(|r0| match o1.as_deref_mut() {
            Some(o1) => o1.push_row(|r1| sobel_row(a, b, c, output, r0, r1)),
            None => sobel_row(a, b, c, output, r0, &mut OutRow::new(&mut [])),
        });
    }
    Ok(())
}

/// The fused pass into new images, each output pixel written once ([`fused_rows`]). (The
/// second image has no rows unless `output` is [`Output::Both`].)
fn fused_alloc<P: Pixel>(image: ImageView<'_, P>, border: Border, output: Output) -> Result<(Image, Image)> {
    let (rows, cols) = (image.rows(), image.cols());
    let both = output == Output::Both;
    let (mut o0, mut o1) =
        (ImageBuilder::new(rows, cols)?, ImageBuilder::new(if both { rows } else { 0 }, cols)?);
    fused_rows(image, border, output, 0..rows, &mut o0, both.then_some(&mut o1))?;
    Ok((o0.finish(), o1.finish()))
}

/// Rows per band on rayon's threads: four bands per thread, at least 16 rows each.
#[cfg(feature = "rayon")]
fn par_band_rows(rows: usize) -> usize {
    rows.div_ceil(4 * rayon::current_num_threads().max(1)).max(16)
}

/// [`fused_alloc`] over bands of rows on rayon's threads, each band written once into
/// its rows of the new images: the same bits.
#[cfg(feature = "rayon")]
fn fused_par_alloc<P: Pixel>(
    image: ImageView<'_, P>,
    border: Border,
    output: Output,
) -> Result<(Image, Image)> {
    let (rows, cols) = (image.rows(), image.cols());
    // validate once, on this thread, so that a band cannot fail alone
    BorderedRows::new(image, border, 1, 3)?;
    let band = par_band_rows(rows);
    if output == Output::Both {
        let [h, v] = ImageBuilder::par_bands_n(
            [ImageBuilder::new(rows, cols)?, ImageBuilder::new(rows, cols)?],
            band,
            |range, [b0, b1]| fused_rows(image, border, output, range, b0, Some(b1)),
        )?;
        Ok((h, v))
    } else {
        let out = ImageBuilder::new(rows, cols)?
            .par_bands(band, |range, b0| fused_rows(image, border, output, range, b0, None))?;
        Ok((out, Image::new(0, cols, Vec::new()).expect("no pixels")))
    }
}

/// [`fused_band`] over bands of rows on rayon's threads: the same bits.
#[cfg(feature = "rayon")]
fn fused_par<P: Pixel>(
    image: ImageView<'_, P>,
    border: Border,
    output: Output,
    out0: &mut [f32],
    out1: &mut [f32],
) -> Result<()> {
    use rayon::prelude::*;
    let (rows, cols) = (image.rows(), image.cols());
    // validate once, on this thread, so that a band cannot fail alone
    BorderedRows::new(image, border, 1, 3)?;
    let band = par_band_rows(rows) * cols.max(1);
    if output == Output::Both {
        out0.par_chunks_mut(band)
            .zip(out1.par_chunks_mut(band))
            .enumerate()
            .try_for_each(|(b, (o0, o1))| fused_band(image, border, output, b * band / cols, o0, o1))
    } else {
        out0.par_chunks_mut(band)
            .enumerate()
            .try_for_each(|(b, o0)| fused_band(image, border, output, b * band / cols, o0, &mut []))
    }
}

/// The gradient functions on rayon's threads (re-exported in [`crate::par`]).
#[cfg(feature = "rayon")]
pub(crate) mod par {
    use super::{Gradients, Output, fused_par, fused_par_alloc};
    use crate::Result;
    use vesta_conv::{Border, Image, ImageView, ImageViewMut, Pixel};

    /// [`crate::gradients`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::gradients`].
    pub fn gradients<'a, P: Pixel>(image: impl Into<ImageView<'a, P>>, border: Border) -> Result<Gradients> {
        let (h, v) = fused_par_alloc(image.into(), border, Output::Both)?;
        Ok(Gradients { h, v })
    }

    /// [`crate::gradient_magnitude`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::gradients`].
    pub fn gradient_magnitude<'a, P: Pixel>(
        image: impl Into<ImageView<'a, P>>,
        border: Border,
    ) -> Result<Image> {
        Ok(fused_par_alloc(image.into(), border, Output::Magnitude)?.0)
    }

    /// [`crate::gradient_magnitude_into`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::gradient_magnitude_into`].
    pub fn gradient_magnitude_into<'a, 'b, P: Pixel>(
        image: impl Into<ImageView<'a, P>>,
        border: Border,
        out: impl Into<ImageViewMut<'b>>,
    ) -> Result<()> {
        let (image, mut out) = (image.into(), out.into());
        out.check_shape(image.rows(), image.cols())?;
        fused_par(image, border, Output::Magnitude, out.data_mut(), &mut [])
    }

    /// [`crate::gradient_orientation`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::gradients`].
    pub fn gradient_orientation<'a, P: Pixel>(
        image: impl Into<ImageView<'a, P>>,
        border: Border,
    ) -> Result<Image> {
        Ok(fused_par_alloc(image.into(), border, Output::Orientation)?.0)
    }

    /// [`crate::gradients_into`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::gradients_into`].
    pub fn gradients_into<'a, 'b, 'c, P: Pixel>(
        image: impl Into<ImageView<'a, P>>,
        border: Border,
        h: impl Into<ImageViewMut<'b>>,
        v: impl Into<ImageViewMut<'c>>,
    ) -> Result<()> {
        let (image, mut h, mut v) = (image.into(), h.into(), v.into());
        h.check_shape(image.rows(), image.cols())?;
        v.check_shape(image.rows(), image.cols())?;
        fused_par(image, border, Output::Both, h.data_mut(), v.data_mut())
    }

    /// [`crate::gradient_orientation_into`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::gradient_magnitude_into`].
    pub fn gradient_orientation_into<'a, 'b, P: Pixel>(
        image: impl Into<ImageView<'a, P>>,
        border: Border,
        out: impl Into<ImageViewMut<'b>>,
    ) -> Result<()> {
        let (image, mut out) = (image.into(), out.into());
        out.check_shape(image.rows(), image.cols())?;
        fused_par(image, border, Output::Orientation, out.data_mut(), &mut [])
    }
}

/// Both Sobel gradients `∇h = G_h * I` and `∇v = G_v * I` (equation 5), true
/// convolutions with `I` read outside the image by `border`, in one pass.
///
/// They equal [`vesta_conv::convolve`] with [`vesta_conv::kernels::sobel_h`] and
/// [`vesta_conv::kernels::sobel_v`] up to rounding (exactly, for images whose values and
/// sums are representable, such as integers).
///
/// ```
/// use vesta_features::{Border, Image};
/// // intensity rising to the right by 1 per column: ∇h = −(1 + 2 + 1)·2 = −8, ∇v = 0
/// let ramp = Image::from_fn(5, 6, |_, col| col as f32);
/// let g = vesta_features::gradients(&ramp, Border::Replicate).unwrap();
/// assert_eq!((g.h[(2, 2)], g.v[(2, 2)]), (-8.0, 0.0));
/// ```
///
/// The two new images are each written once. In a loop over frames, dropping them leaves
/// their buffers to the next call on the same thread (`vesta_conv::Image`, "Memory"), so
/// that it costs about what [`gradients_into`] does (0.98x at 1080p and 1.04x at 4K,
/// against 6.8x and 7.7x when the freed memory went back to the system;
/// `benches/README.md`, session 17).
///
/// # Errors
/// Empty image or non-finite border constant ([`crate::FeaturesError::Conv`]).
pub fn gradients<'a, P: Pixel>(image: impl Into<ImageView<'a, P>>, border: Border) -> Result<Gradients> {
    let (h, v) = fused_alloc(image.into(), border, Output::Both)?;
    Ok(Gradients { h, v })
}

/// The gradient magnitude of equation (6),
///
/// $$ \lVert \nabla I(x, y) \rVert = \sqrt{\nabla_h(x, y)^2 + \nabla_v(x, y)^2} , $$
///
/// in one fused pass: the two gradients live only in registers, never as images.
///
/// # Errors
/// As [`gradients`].
pub fn gradient_magnitude<'a, P: Pixel>(image: impl Into<ImageView<'a, P>>, border: Border) -> Result<Image> {
    Ok(fused_alloc(image.into(), border, Output::Magnitude)?.0)
}

/// [`gradient_magnitude`] into a caller's buffer of the input's shape.
///
/// # Errors
/// As [`gradients`], and a shape mismatch of `out`.
pub fn gradient_magnitude_into<'a, 'b, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    let (image, mut out) = (image.into(), out.into());
    out.check_shape(image.rows(), image.cols())?;
    fused_band(image, border, Output::Magnitude, 0, out.data_mut(), &mut [])
}

/// [`gradients`] into a caller's two images of the input's shape (`h` for `∇h`, `v` for
/// `∇v`).
///
/// # Errors
/// As [`gradients`], and a shape mismatch of `h` or `v`.
pub fn gradients_into<'a, 'b, 'c, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    border: Border,
    h: impl Into<ImageViewMut<'b>>,
    v: impl Into<ImageViewMut<'c>>,
) -> Result<()> {
    let (image, mut h, mut v) = (image.into(), h.into(), v.into());
    h.check_shape(image.rows(), image.cols())?;
    v.check_shape(image.rows(), image.cols())?;
    fused_band(image, border, Output::Both, 0, h.data_mut(), v.data_mut())
}

/// The gradient orientation `atan2(∇v, ∇h)` in radians, in `(−π, π]`, in one fused pass.
/// With the signs above, `0` points to decreasing `y` (intensity falling to the right
/// gives `∇h > 0`) and `π/2` to intensity falling downwards. A zero gradient gives `0`.
///
/// # Errors
/// As [`gradients`].
pub fn gradient_orientation<'a, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    border: Border,
) -> Result<Image> {
    Ok(fused_alloc(image.into(), border, Output::Orientation)?.0)
}

/// [`gradient_orientation`] into a caller's buffer of the input's shape.
///
/// # Errors
/// As [`gradient_magnitude_into`].
pub fn gradient_orientation_into<'a, 'b, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    let (image, mut out) = (image.into(), out.into());
    out.check_shape(image.rows(), image.cols())?;
    fused_band(image, border, Output::Orientation, 0, out.data_mut(), &mut [])
}

vesta_linalg::simd_fn! {
    /// The gradient products `∇h², ∇v², ∇h∇v` of one extended row triple, for the
    /// structure tensor: `n` columns from rows of `n + 2` values, written side by side into
    /// `out` (`3n` values). The gradients exist only in registers.
    pub(crate) fn sobel_products_row(a: &[f32], b: &[f32], c: &[f32], out: &mut [f32]) {
        let n = out.len() / 3;
        let (hh, rest) = out.split_at_mut(n);
        let (vv, hv) = rest.split_at_mut(n);
        let mut y = 0;
        while y + L <= n {
            let (h, v) = sobel_chunk(a, b, c, y);
            let (mut ph, mut pv, mut phv) = ([0.0f32; L], [0.0f32; L], [0.0f32; L]);
            for l in 0..L {
                ph[l] = h[l] * h[l];
                pv[l] = v[l] * v[l];
                phv[l] = h[l] * v[l];
            }
            hh[y..y + L].copy_from_slice(&ph);
            vv[y..y + L].copy_from_slice(&pv);
            hv[y..y + L].copy_from_slice(&phv);
            y += L;
        }
        for k in y..n {
            let (h, v) = sobel_at(a, b, c, k);
            hh[k] = h * h;
            vv[k] = v * v;
            hv[k] = h * v;
        }
    }
}
