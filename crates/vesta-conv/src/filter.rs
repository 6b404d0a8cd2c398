//! Convolution and correlation of an image with a [`Kernel`] or a [`SeparableKernel`].

use crate::engine::{AppendRows, Mode, SliceRows, Taps, run_band, whole_rows_fit};
use crate::images::validate;
use crate::out::ImageBuilder;
use crate::{Border, Image, ImageView, ImageViewMut, Kernel, Pixel, Result, SeparableKernel};
use std::borrow::Cow;

/// A kernel that the filters accept: a full [`Kernel`] (one 2-D pass,
/// `rows · cols` multiply-adds per pixel, unless it separates automatically: see
/// [`Kernel`]) or a [`SeparableKernel`] (two 1-D passes, `rows + cols`). Sealed: the
/// engine knows exactly these two.
pub trait Filter: private::Sealed {
    /// `(rows, cols)` of the kernel matrix.
    fn shape(&self) -> (usize, usize);
}

impl Filter for Kernel {
    fn shape(&self) -> (usize, usize) {
        (self.rows(), self.cols())
    }
}

impl Filter for SeparableKernel {
    fn shape(&self) -> (usize, usize) {
        (self.rows(), self.cols())
    }
}

pub(crate) mod private {
    use crate::engine::{Mode, Taps};

    pub trait Sealed {
        fn taps(&self, mode: Mode) -> Taps<'_>;
    }
}

fn oriented(v: &[f32], mode: Mode) -> Cow<'_, [f32]> {
    match mode {
        Mode::Correlate => Cow::Borrowed(v),
        Mode::Convolve => Cow::Owned(v.iter().rev().copied().collect()),
    }
}

impl private::Sealed for Kernel {
    fn taps(&self, mode: Mode) -> Taps<'_> {
        if let Some(s) = self.separable() {
            return s.taps(mode);
        }
        // reversing the row-major matrix rotates it by 180°: F'(i, j) = F(−i, −j)
        Taps::Full { w: oriented(self.data(), mode), kh: self.rows(), kw: self.cols() }
    }
}

impl private::Sealed for SeparableKernel {
    fn taps(&self, mode: Mode) -> Taps<'_> {
        Taps::Separable { c: oriented(self.col(), mode), r: oriented(self.row(), mode) }
    }
}

/// How the engine runs: on this thread, or over bands of rows on rayon's threads (the
/// same bits either way).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Exec {
    Seq,
    #[cfg(feature = "rayon")]
    Par,
}

pub(crate) fn filter_into<P: Pixel, F: Filter + ?Sized>(
    image: ImageView<'_, P>,
    kernel: &F,
    border: Border,
    mut out: ImageViewMut<'_>,
    mode: Mode,
    exec: Exec,
) -> Result<()> {
    let taps = checked_taps(image, kernel, border, mode)?;
    out.check_shape(image.rows(), image.cols())?;
    let rows = image.rows();
    match exec {
        Exec::Seq => run_band(
            image,
            &taps,
            border,
            0..rows,
            &mut SliceRows { out: out.data_mut(), cols: image.cols() },
        ),
        #[cfg(feature = "rayon")]
        Exec::Par => crate::engine::run_bands(image, &taps, border, kernel.shape().0, out.data_mut()),
    }
    Ok(())
}

/// The taps of `kernel` for `mode`, once the image, the border and the kernel's size have
/// been checked (what both [`filter_into`] and [`filter_alloc`] need first).
fn checked_taps<'k, P: Pixel, F: Filter + ?Sized>(
    image: ImageView<'_, P>,
    kernel: &'k F,
    border: Border,
    mode: Mode,
) -> Result<Taps<'k>> {
    validate(image, border)?;
    let (kh, kw) = kernel.shape();
    crate::check_kernel_fits(image, kh, kw)?;
    Ok(kernel.taps(mode))
}

/// [`filter_into`] into a new image of the input's shape.
pub(crate) fn filter_alloc<P: Pixel, F: Filter + ?Sized>(
    image: ImageView<'_, P>,
    kernel: &F,
    border: Border,
    mode: Mode,
    exec: Exec,
) -> Result<Image> {
    let (rows, cols) = (image.rows(), image.cols());
    let taps = checked_taps(image, kernel, border, mode)?;
    if whole_rows_fit(&taps, cols) {
        // the engine streams whole rows for these taps: the kernels store them straight
        // into the new image, each pixel once (filter_into streams the same rows into its
        // slice)
        match exec {
            Exec::Seq => {
                let mut out = ImageBuilder::of_shape(rows, cols);
                run_band(image, &taps, border, 0..rows, &mut AppendRows(&mut out));
                return Ok(out.finish());
            }
            #[cfg(feature = "rayon")]
            Exec::Par => {
                let band = crate::engine::band_rows(rows, kernel.shape().0);
                let out = ImageBuilder::of_shape(rows, cols).par_bands(band, |range, band| {
                    run_band(image, &taps, border, range, &mut AppendRows(band));
                    Ok::<(), std::convert::Infallible>(())
                });
                return Ok(out.unwrap_or_else(|never| match never {}));
            }
        }
    }
    // strips of a row are written apart: into a zero-filled image (only for rings of
    // rows beyond L2, where the cost of the fill is small beside the filtering)
    let mut out = Image::zeros(rows, cols);
    filter_into(image, kernel, border, out.view_mut(), mode, exec)?;
    Ok(out)
}

/// Convolves `image` with `kernel`: the homework's equation (3), a true convolution,
///
/// $$ (F * I)(x, y) = \sum_{i=-M}^{M} \sum_{j=-N}^{N} F(i, j)\, I(x - i,\, y - j) $$
///
/// with `x` the row and `y` the column, and `I` read outside the image by `border`
/// ([`Border::Zero`] is the homework's zero padding). The kernel is flipped, which is
/// what makes the impulse response the kernel itself: an image holding a single 1 at
/// `(x₀, y₀)` returns `out(x₀ + i, y₀ + j) = F(i, j)`, the matrix laid down as written (a
/// correlation lays it down rotated by 180°). The output has the shape of the input.
///
/// A [`Kernel`] runs as one 2-D pass, or, if it is rank 1 and larger than 3x3, as its
/// two 1-D factors ("Automatic separation" in [`Kernel`]: the bits then differ from the
/// 2-D sum by rounding); a [`SeparableKernel`] runs as two 1-D passes (horizontal, then
/// vertical, with the border applied to the input of each).
///
/// The homework's 4x4 example at `(1, 1)` with a 3x3 kernel:
///
/// ```
/// use vesta_conv::{convolve, Border, Image, Kernel};
/// let img = Image::from_fn(4, 4, |x, y| (4 * x + y) as f32); // I(x, y) = 4x + y
/// let f = Kernel::from_rows([[1., 2., 3.], [4., 5., 6.], [7., 8., 9.]]).unwrap();
/// let out = convolve(&img, &f, Border::Zero).unwrap();
/// // Σ_i Σ_j F(i, j) I(1 − i, 1 − j): F(−1, −1) = 1 meets I(2, 2) = 10, …, F(1, 1) = 9 meets I(0, 0) = 0
/// let by_hand: f32 = [(1., 10.), (2., 9.), (3., 8.), (4., 6.), (5., 5.), (6., 4.), (7., 2.), (8., 1.), (9., 0.)]
///     .iter().map(|(f, i)| f * i).sum();
/// assert_eq!(out[(1, 1)], by_hand);
/// assert_eq!(by_hand, 147.0);
/// ```
///
/// # Errors
/// [`crate::ConvError::EmptyImage`], [`crate::ConvError::NonFiniteBorder`],
/// [`crate::ConvError::KernelTooLarge`] (see [`crate::check_kernel_fits`]). (Kernels are validated
/// when they are built.)
pub fn convolve<'a, P: Pixel, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a, P>>,
    kernel: &F,
    border: Border,
) -> Result<Image> {
    filter_alloc(image.into(), kernel, border, Mode::Convolve, Exec::Seq)
}

/// [`convolve`] into a caller's buffer of the input's shape (no allocation of the output).
///
/// # Errors
/// As [`convolve`], and [`crate::ConvError::ShapeMismatch`] if `out` is not the input's shape.
pub fn convolve_into<'a, 'b, P: Pixel, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a, P>>,
    kernel: &F,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    filter_into(image.into(), kernel, border, out.into(), Mode::Convolve, Exec::Seq)
}

/// Correlates `image` with `kernel`: the same sum as [`convolve`] without the flip,
///
/// $$ (F \star I)(x, y) = \sum_{i=-M}^{M} \sum_{j=-N}^{N} F(i, j)\, I(x + i,\, y + j) $$
///
/// This is what `cv2.filter2D` and `scipy.ndimage.correlate` compute. For a kernel
/// symmetric under a 180° rotation (every Gaussian and box kernel) the two agree.
///
/// ```
/// use vesta_conv::{convolve, correlate, Border, Image, Kernel};
/// let img = Image::from_fn(5, 6, |row, col| ((row * 7 + col * 3) % 5) as f32);
/// let f = Kernel::from_rows([[0., 1., 0.], [0., 0., 2.], [0., 0., 0.]]).unwrap();
/// let a = correlate(&img, &f, Border::Reflect).unwrap();
/// let b = convolve(&img, &f.flipped(), Border::Reflect).unwrap();
/// assert_eq!(a, b);
/// // at (2, 2): 1·I(1, 2) + 2·I(2, 3)
/// assert_eq!(a[(2, 2)], img[(1, 2)] + 2.0 * img[(2, 3)]);
/// ```
///
/// # Errors
/// As [`convolve`].
pub fn correlate<'a, P: Pixel, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a, P>>,
    kernel: &F,
    border: Border,
) -> Result<Image> {
    filter_alloc(image.into(), kernel, border, Mode::Correlate, Exec::Seq)
}

/// [`correlate`] into a caller's buffer of the input's shape.
///
/// # Errors
/// As [`convolve_into`].
pub fn correlate_into<'a, 'b, P: Pixel, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a, P>>,
    kernel: &F,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    filter_into(image.into(), kernel, border, out.into(), Mode::Correlate, Exec::Seq)
}
