//! Grey `f32` images: an owned [`Image`] and borrowed views, with zero-copy interop with
//! `image::ImageBuffer<Luma<f32>, _>` and conversions from and to 8- and 16-bit grey images.
//!
//! Convention (the workspace's, see the crate docs): a pixel is addressed `(row, col)`,
//! `row` counted from 0 at the top and `col` from 0 at the left; the homework's `I(x, y)`
//! is our `(row = x, col = y)`. Storage is row-major and contiguous: pixel `(row, col)` is
//! `data[row * cols + col]`. An `image::ImageBuffer` has `width = cols` and
//! `height = rows`, and its `get_pixel(x, y)` is our `(row = y, col = x)`.

use crate::{Border, ConvError, Result};
use image::{GrayImage, ImageBuffer, Luma};
use std::ops::{Deref, DerefMut, Index, IndexMut};

/// A 16-bit grey image as the `image` crate stores it.
pub type Gray16Image = ImageBuffer<Luma<u16>, Vec<u16>>;
/// A 32-bit float grey image as the `image` crate stores it.
pub type Gray32FImage = ImageBuffer<Luma<f32>, Vec<f32>>;

fn check_len(rows: usize, cols: usize, got: usize) -> Result<()> {
    let expected =
        rows.checked_mul(cols).ok_or(ConvError::BufferLength { rows, cols, expected: usize::MAX, got })?;
    if expected == got { Ok(()) } else { Err(ConvError::BufferLength { rows, cols, expected, got }) }
}

/// `(row, col)` of the first non-finite value in a row-major buffer.
fn first_non_finite(cols: usize, data: &[f32]) -> Option<(usize, usize)> {
    data.iter().position(|v| !v.is_finite()).map(|i| (i / cols, i % cols))
}

/// Checks the inputs of a filter call; returns `(rows, cols)`.
/// The most taps a kernel may have along one axis whatever the image: enough for a
/// Gaussian of the largest σ accepted (`10⁶`, radius `4·10⁶`).
pub const MAX_KERNEL_SIDE: usize = 8_000_001;

/// Checks that a kernel (or a window) of `kernel_rows × kernel_cols` taps may filter
/// `image`: along an axis of `n` pixels at most `max(2·n + 1, 1025)` taps. A kernel wider
/// than twice the image reads the border rule's extension many times over (work that
/// cannot matter in most rules, and a ring of rows too large for memory in all of them:
/// `smooth` with σ = 10⁶ on a 3x3 image would never come back), so it is refused rather
/// than run.
///
/// ```
/// use vesta_conv::{check_kernel_fits, Image};
/// let img = Image::zeros(4, 600);
/// assert!(check_kernel_fits(img.view(), 9, 1201).is_ok());
/// assert!(check_kernel_fits(img.view(), 1027, 3).is_err()); // over max(9, 1025) rows
/// ```
///
/// # Errors
/// [`ConvError::KernelTooLarge`].
pub fn check_kernel_fits<P: Pixel>(
    image: ImageView<'_, P>,
    kernel_rows: usize,
    kernel_cols: usize,
) -> Result<()> {
    let fits = |k: usize, n: usize| k <= n.saturating_mul(2).saturating_add(1).max(1025);
    if fits(kernel_rows, image.rows()) && fits(kernel_cols, image.cols()) {
        Ok(())
    } else {
        Err(ConvError::KernelTooLarge { kernel_rows, kernel_cols, rows: image.rows(), cols: image.cols() })
    }
}

pub(crate) fn validate<P: Pixel>(image: ImageView<'_, P>, border: Border) -> Result<(usize, usize)> {
    border.validate()?;
    if image.is_empty() {
        return Err(ConvError::EmptyImage { rows: image.rows(), cols: image.cols() });
    }
    Ok((image.rows(), image.cols()))
}

/// `rows · cols`, panicking (never wrapping) when it overflows.
pub(crate) fn pixel_count(rows: usize, cols: usize) -> usize {
    rows.checked_mul(cols).unwrap_or_else(|| panic!("a {rows}x{cols} image has more pixels than usize holds"))
}

/// An owned grey image of `f32` pixels, row-major and contiguous.
///
/// Values are usually intensities in `[0, 1]` (0 is black), but any finite value is
/// allowed: gradients are signed and filters may overshoot.
///
/// # Memory
/// A dropped image whose buffer holds at least 1 MiB leaves it to the thread that drops
/// it. That thread's next allocating call whose output needs 80–100 % of it takes it:
/// whatever an [`ImageBuilder`](crate::ImageBuilder) writes (the allocating filters
/// wherever rows stream whole, the gradients, Harris, Shi–Tomasi and the structure
/// tensor), and [`pyr_down`](crate::pyr_down). (Constructors such as [`Image::zeros`] and
/// [`Image::from_fn`] still allocate.) Each thread keeps at most 8 buffers and 128 MiB,
/// the oldest freed first.
///
/// Without it, glibc handed the memory of two or three large images freed together back
/// to the kernel, and the next call faulted it in again. `gradients` in a loop took 6.8x
/// the time of `gradients_into` at 1080p, and `structure_tensor` 4.7x its twin's.
///
/// [`Image::release_cache`] frees what the calling thread keeps, `vesta_conv::par::release_cache`
/// also what rayon's threads keep. Each thread keeps its own, so images made on one thread
/// and dropped on another (a pipeline, a parallel loop) stay with the thread that dropped
/// them. A reused buffer is written whole before the image exists, as fresh memory is.
///
/// ```
/// use vesta_conv::Image;
/// let img = Image::from_fn(2, 3, |row, col| (10 * row + col) as f32);
/// assert_eq!((img.rows(), img.cols()), (2, 3));
/// assert_eq!(img[(1, 2)], 12.0);
/// assert_eq!(img.row(1), &[10.0, 11.0, 12.0]);
/// ```
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Image {
    rows: usize,
    cols: usize,
    data: Vec<f32>,
}

impl Drop for Image {
    /// Leaves the buffer to this thread's cache if it is large enough ([`Image`], "Memory").
    fn drop(&mut self) {
        crate::cache::give(std::mem::take(&mut self.data));
    }
}

impl Image {
    /// Wraps a row-major buffer of `rows · cols` pixels.
    ///
    /// # Errors
    /// [`ConvError::BufferLength`] if `data.len() != rows · cols`.
    pub fn new(rows: usize, cols: usize, data: Vec<f32>) -> Result<Self> {
        check_len(rows, cols, data.len())?;
        Ok(Self { rows, cols, data })
    }

    /// An image of zeros.
    ///
    /// # Panics
    /// If `rows · cols` overflows or the memory cannot be had, as `vec!` panics.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self::filled(rows, cols, 0.0)
    }

    /// An image with every pixel equal to `value`.
    ///
    /// # Panics
    /// As [`Image::zeros`].
    pub fn filled(rows: usize, cols: usize, value: f32) -> Self {
        Self { rows, cols, data: vec![value; pixel_count(rows, cols)] }
    }

    /// An image whose pixel `(row, col)` is `f(row, col)`.
    ///
    /// # Panics
    /// As [`Image::zeros`].
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> f32) -> Self {
        let mut data = Vec::with_capacity(pixel_count(rows, cols));
        // an empty image has nothing to compute, however many rows of nothing it has
        for row in 0..if cols == 0 { 0 } else { rows } {
            for col in 0..cols {
                data.push(f(row, col));
            }
        }
        Self { rows, cols, data }
    }

    /// Number of rows (the image height).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns (the image width).
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// `true` if the image has no pixels.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The pixels, row-major.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// The pixels, row-major, mutable.
    pub fn data_mut(&mut self) -> &mut [f32] {
        &mut self.data
    }

    /// Gives up the buffer.
    pub fn into_vec(mut self) -> Vec<f32> {
        std::mem::take(&mut self.data)
    }

    /// Frees the buffers of dropped images that the calling thread keeps for its next
    /// allocating calls (see [`Image`], "Memory"), and returns how many bytes they held.
    /// Other threads' are left (`vesta_conv::par::release_cache` frees rayon's).
    ///
    /// ```
    /// use vesta_conv::Image;
    /// drop(Image::zeros(512, 1024)); // 2 MiB, kept
    /// assert_eq!(Image::release_cache(), 2 << 20);
    /// assert_eq!(Image::release_cache(), 0);
    /// ```
    pub fn release_cache() -> usize {
        crate::cache::release()
    }

    /// Pixel `(row, col)`, or `None` outside the image.
    pub fn get(&self, row: usize, col: usize) -> Option<f32> {
        self.view().get(row, col)
    }

    /// Row `row` as a slice.
    ///
    /// # Panics
    /// If `row >= rows` (a programmer error, like slice indexing).
    pub fn row(&self, row: usize) -> &[f32] {
        self.view().row(row)
    }

    /// A borrowed view of the whole image.
    pub fn view(&self) -> ImageView<'_> {
        ImageView { rows: self.rows, cols: self.cols, data: &self.data }
    }

    /// A mutable borrowed view of the whole image.
    pub fn view_mut(&mut self) -> ImageViewMut<'_> {
        ImageViewMut { rows: self.rows, cols: self.cols, data: &mut self.data }
    }

    /// Converts an 8-bit grey image to floats in `[0, 1]`: `v / 255`, exactly invertible
    /// by [`Image::to_luma8`].
    pub fn from_luma8(img: &GrayImage) -> Self {
        let (cols, rows) = img.dimensions();
        let data = img.as_raw().iter().map(|&v| f32::from(v) / 255.0).collect();
        Self { rows: rows as usize, cols: cols as usize, data }
    }

    /// Converts a 16-bit grey image to floats in `[0, 1]`: `v / 65535`, exactly
    /// invertible by [`Image::to_luma16`].
    pub fn from_luma16(img: &Gray16Image) -> Self {
        let (cols, rows) = img.dimensions();
        let data = img.as_raw().iter().map(|&v| f32::from(v) / 65535.0).collect();
        Self { rows: rows as usize, cols: cols as usize, data }
    }

    /// Converts to 8 bits: each pixel is **clamped to `[0, 1]`** (NaN becomes 0), then
    /// scaled by 255 and rounded to nearest. Signed images (gradients) and images
    /// outside `[0, 1]` (gradient magnitudes) lose their range: see
    /// [`Image::to_luma8_scaled`].
    pub fn to_luma8(&self) -> GrayImage {
        self.view().to_luma8()
    }

    /// Converts to 8 bits **scaled to the image's own range**: the smallest finite
    /// pixel becomes 0 and the largest 255,
    ///
    /// $$ q = \operatorname{round}\Big(255 \cdot \frac{v - v_{\min}}{v_{\max} - v_{\min}}\Big), $$
    ///
    /// non-finite pixels 0, and a constant image all 0. This is how a gradient image is
    /// shown.
    ///
    /// ```
    /// use vesta_conv::Image;
    /// let g = Image::new(1, 3, vec![-2.0, 0.0, 6.0]).unwrap();
    /// assert_eq!(g.to_luma8_scaled().as_raw(), &[0, 64, 255]);
    /// assert_eq!(g.to_luma8().as_raw(), &[0, 0, 255]); // clamped instead
    /// ```
    pub fn to_luma8_scaled(&self) -> GrayImage {
        self.view().to_luma8_scaled()
    }

    /// Converts to 16 bits: clamped to `[0, 1]` (NaN becomes 0), scaled by 65535, rounded.
    pub fn to_luma16(&self) -> Gray16Image {
        self.view().to_luma16()
    }

    /// Moves the pixels into an `image::ImageBuffer` without copying.
    pub fn into_buffer(mut self) -> Gray32FImage {
        let data = std::mem::take(&mut self.data);
        ImageBuffer::from_raw(self.cols as u32, self.rows as u32, data)
            .expect("rows · cols pixels always fill the buffer")
    }

    /// Takes the pixels of an `image::ImageBuffer` without copying.
    pub fn from_buffer(buf: Gray32FImage) -> Self {
        let (cols, rows) = buf.dimensions();
        let (rows, cols) = (rows as usize, cols as usize);
        let mut data = buf.into_raw();
        data.truncate(rows * cols);
        Self { rows, cols, data }
    }

    /// Checks that every pixel is finite. Filtering does not check (a NaN or infinity
    /// in the input spreads over the kernel's footprint in the output, as IEEE arithmetic
    /// dictates); call this where input may be untrusted.
    ///
    /// # Errors
    /// [`ConvError::NonFinitePixel`] naming the first offending pixel.
    pub fn check_finite(&self) -> Result<()> {
        self.view().check_finite()
    }
}

impl Index<(usize, usize)> for Image {
    type Output = f32;
    /// Pixel `(row, col)`; panics outside the image, like slice indexing.
    fn index(&self, (row, col): (usize, usize)) -> &f32 {
        assert!(
            row < self.rows && col < self.cols,
            "pixel ({row}, {col}) outside {}x{}",
            self.rows,
            self.cols
        );
        &self.data[row * self.cols + col]
    }
}

impl IndexMut<(usize, usize)> for Image {
    fn index_mut(&mut self, (row, col): (usize, usize)) -> &mut f32 {
        assert!(
            row < self.rows && col < self.cols,
            "pixel ({row}, {col}) outside {}x{}",
            self.rows,
            self.cols
        );
        &mut self.data[row * self.cols + col]
    }
}

impl<'a> From<&'a Image> for ImageView<'a> {
    fn from(img: &'a Image) -> Self {
        img.view()
    }
}

impl<'a> From<&'a mut Image> for ImageViewMut<'a> {
    fn from(img: &'a mut Image) -> Self {
        img.view_mut()
    }
}

/// The pixel types the filters read: `f32` as it is, and `u8`, a camera's native 8-bit
/// grey, read as `v / 255` (the values of [`Image::from_luma8`]). Each input row is
/// converted as it streams in, so an 8-bit image is filtered without a conversion pass,
/// with the bits of converting it first. Sealed.
pub trait Pixel: Copy + Send + Sync + std::fmt::Debug + private::Sealed + 'static {
    /// The value the filters read for this pixel.
    fn to_f32(self) -> f32;
    /// `out[k] = src[k].to_f32()` over a run of pixels (`src` and `out` of one length).
    fn widen(src: &[Self], out: &mut [f32]);
    /// The pixels themselves if they are the values the filters read (`f32`), so that
    /// the engine can read them in place.
    fn as_f32(src: &[Self]) -> Option<&[f32]>;
}

mod private {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for u8 {}
}

impl Pixel for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }

    #[inline(always)]
    fn widen(src: &[f32], out: &mut [f32]) {
        out.copy_from_slice(src);
    }

    #[inline(always)]
    fn as_f32(src: &[f32]) -> Option<&[f32]> {
        Some(src)
    }
}

impl Pixel for u8 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self) / 255.0
    }

    #[inline]
    fn widen(src: &[u8], out: &mut [f32]) {
        widen_u8(src, out);
    }

    #[inline(always)]
    fn as_f32(_: &[u8]) -> Option<&[f32]> {
        None
    }
}

vesta_linalg::simd_fn! {
    /// `out[k] = src[k] / 255` (an exact IEEE division, the bits of [`Image::from_luma8`]).
    fn widen_u8(src: &[u8], out: &mut [f32]) {
        assert_eq!(src.len(), out.len(), "one value per pixel");
        for (o, &v) in out.iter_mut().zip(src) {
            *o = f32::from(v) / 255.0;
        }
    }
}

/// A borrowed, read-only grey image: row-major, contiguous, of `f32` pixels (the default)
/// or of 8-bit ones (`ImageView<'_, u8>`, which the filters, gradients and Harris read as
/// `v / 255`; see [`Pixel`]).
///
/// ```
/// use vesta_conv::{convolve, kernels, Border, Image, ImageView};
/// let bytes = [0u8, 51, 102, 153, 204, 255];
/// let camera = ImageView::new(2, 3, &bytes[..]).unwrap(); // an 8-bit view, no copy
/// let converted = Image::from_luma8(&camera.to_luma8_buffer());
/// let k = kernels::gaussian3();
/// // filtering the bytes gives the bits of filtering their f32 conversion
/// assert_eq!(convolve(camera, &k, Border::Zero).unwrap(), convolve(&converted, &k, Border::Zero).unwrap());
/// ```
#[derive(Clone, Copy, Debug)]
pub struct ImageView<'a, P = f32> {
    rows: usize,
    cols: usize,
    data: &'a [P],
}

impl<'a, P: Pixel> ImageView<'a, P> {
    /// Views a row-major buffer of `rows · cols` pixels.
    ///
    /// # Errors
    /// [`ConvError::BufferLength`] if `data.len() != rows · cols`.
    pub fn new(rows: usize, cols: usize, data: &'a [P]) -> Result<Self> {
        check_len(rows, cols, data.len())?;
        Ok(Self { rows, cols, data })
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// `true` if the view has no pixels.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The pixels, row-major.
    pub fn data(&self) -> &'a [P] {
        self.data
    }

    /// Pixel `(row, col)`, or `None` outside the image.
    pub fn get(&self, row: usize, col: usize) -> Option<P> {
        (row < self.rows && col < self.cols).then(|| self.data[row * self.cols + col])
    }

    /// Row `row`.
    ///
    /// # Panics
    /// If `row >= rows`.
    #[inline]
    pub fn row(&self, row: usize) -> &'a [P] {
        &self.data[row * self.cols..(row + 1) * self.cols]
    }
}

impl<'a> ImageView<'a, u8> {
    /// Views the pixels of an 8-bit `image::GrayImage` without copying.
    pub fn from_luma8(img: &'a GrayImage) -> Self {
        let (cols, rows) = img.dimensions();
        let (rows, cols) = (rows as usize, cols as usize);
        Self { rows, cols, data: &img.as_raw()[..rows * cols] }
    }

    /// Copies the bytes into an `image::GrayImage`.
    ///
    /// # Panics
    /// If a side exceeds `u32::MAX`.
    pub fn to_luma8_buffer(&self) -> GrayImage {
        let side = |n: usize| u32::try_from(n).expect("a side of at most u32::MAX pixels");
        ImageBuffer::from_raw(side(self.cols), side(self.rows), self.data.to_vec()).expect("buffer fits")
    }

    /// Converts to an `f32` image, `v / 255`, as [`Image::from_luma8`].
    pub fn to_image(&self) -> Image {
        let mut data = vec![0.0; self.data.len()];
        widen_u8(self.data, &mut data);
        Image { rows: self.rows, cols: self.cols, data }
    }
}

impl<'a> From<&'a GrayImage> for ImageView<'a, u8> {
    fn from(img: &'a GrayImage) -> Self {
        ImageView::from_luma8(img)
    }
}

impl<'a> ImageView<'a> {
    /// Views the pixels of an `image::ImageBuffer<Luma<f32>, _>` without copying.
    ///
    /// ```
    /// use vesta_conv::image::{ImageBuffer, Luma};
    /// use vesta_conv::ImageView;
    /// // the image crate's from_fn gives (x, y) = (column, row)
    /// let buf: ImageBuffer<Luma<f32>, Vec<f32>> = ImageBuffer::from_fn(3, 2, |x, y| Luma([(x + 10 * y) as f32]));
    /// let v = ImageView::from_buffer(&buf);
    /// // the buffer's width is our column count, its height our row count
    /// assert_eq!((v.rows(), v.cols()), (2, 3));
    /// assert_eq!(v.get(1, 2), Some(12.0));
    /// assert!(std::ptr::eq(v.data().as_ptr(), buf.as_raw().as_ptr()));
    /// ```
    pub fn from_buffer<C: Deref<Target = [f32]>>(buf: &'a ImageBuffer<Luma<f32>, C>) -> Self {
        let (cols, rows) = buf.dimensions();
        let (rows, cols) = (rows as usize, cols as usize);
        let raw: &'a [f32] = buf.as_raw();
        Self { rows, cols, data: &raw[..rows * cols] }
    }

    /// Copies into an owned image.
    pub fn to_image(&self) -> Image {
        Image { rows: self.rows, cols: self.cols, data: self.data.to_vec() }
    }

    /// See [`Image::to_luma8`].
    pub fn to_luma8(&self) -> GrayImage {
        let data = self.data.iter().map(|&v| quantise(v, 255.0) as u8).collect();
        ImageBuffer::from_raw(self.cols as u32, self.rows as u32, data).expect("buffer fits")
    }

    /// See [`Image::to_luma8_scaled`].
    pub fn to_luma8_scaled(&self) -> GrayImage {
        let finite = || self.data.iter().copied().filter(|v| v.is_finite());
        let lo = finite().fold(f32::INFINITY, f32::min);
        let hi = finite().fold(f32::NEG_INFINITY, f32::max);
        // in f64: the span of two finite f32 values may overflow f32
        let span = f64::from(hi) - f64::from(lo);
        let data = self
            .data
            .iter()
            .map(|&v| {
                if !v.is_finite() || span <= 0.0 {
                    0
                } else {
                    ((f64::from(v) - f64::from(lo)) / span * 255.0).round() as u8
                }
            })
            .collect();
        ImageBuffer::from_raw(self.cols as u32, self.rows as u32, data).expect("buffer fits")
    }

    /// See [`Image::to_luma16`].
    pub fn to_luma16(&self) -> Gray16Image {
        let data = self.data.iter().map(|&v| quantise(v, 65535.0) as u16).collect();
        ImageBuffer::from_raw(self.cols as u32, self.rows as u32, data).expect("buffer fits")
    }

    /// See [`Image::check_finite`].
    ///
    /// # Errors
    /// [`ConvError::NonFinitePixel`] naming the first offending pixel.
    pub fn check_finite(&self) -> Result<()> {
        match first_non_finite(self.cols, self.data) {
            None => Ok(()),
            Some((row, col)) => Err(ConvError::NonFinitePixel { row, col }),
        }
    }
}

/// Clamp to [0, 1] (NaN to 0), scale, round to nearest.
fn quantise(v: f32, scale: f32) -> f32 {
    let c = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (c * scale).round()
}

/// A borrowed, writable grey image: row-major, contiguous. The target of the `_into`
/// functions, which reuse its buffer instead of allocating.
#[derive(Debug)]
pub struct ImageViewMut<'a> {
    rows: usize,
    cols: usize,
    data: &'a mut [f32],
}

impl<'a> ImageViewMut<'a> {
    /// Views a mutable row-major buffer of `rows · cols` pixels.
    ///
    /// # Errors
    /// [`ConvError::BufferLength`] if `data.len() != rows · cols`.
    pub fn new(rows: usize, cols: usize, data: &'a mut [f32]) -> Result<Self> {
        check_len(rows, cols, data.len())?;
        Ok(Self { rows, cols, data })
    }

    /// Views the pixels of a mutable `image::ImageBuffer<Luma<f32>, _>` without copying.
    pub fn from_buffer<C: DerefMut<Target = [f32]>>(buf: &'a mut ImageBuffer<Luma<f32>, C>) -> Self {
        let (cols, rows) = buf.dimensions();
        let (rows, cols) = (rows as usize, cols as usize);
        let raw: &'a mut [f32] = buf;
        Self { rows, cols, data: &mut raw[..rows * cols] }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The pixels, row-major.
    pub fn data(&self) -> &[f32] {
        self.data
    }

    /// The pixels, row-major, mutable.
    pub fn data_mut(&mut self) -> &mut [f32] {
        self.data
    }

    /// Checks that this output has the shape `rows × cols` of an input.
    ///
    /// # Errors
    /// [`ConvError::ShapeMismatch`].
    pub fn check_shape(&self, rows: usize, cols: usize) -> Result<()> {
        if (self.rows, self.cols) == (rows, cols) {
            Ok(())
        } else {
            Err(ConvError::ShapeMismatch { rows, cols, got_rows: self.rows, got_cols: self.cols })
        }
    }

    /// Reborrows as a read-only view.
    pub fn as_view(&self) -> ImageView<'_> {
        ImageView { rows: self.rows, cols: self.cols, data: self.data }
    }

    /// Reborrows mutably for a shorter lifetime.
    pub fn reborrow(&mut self) -> ImageViewMut<'_> {
        ImageViewMut { rows: self.rows, cols: self.cols, data: self.data }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn luma8_round_trip_is_exact() {
        let g = GrayImage::from_fn(256, 1, |x, _| Luma([x as u8]));
        let f = Image::from_luma8(&g);
        assert_eq!(f[(0, 255)], 1.0);
        assert_eq!(f[(0, 0)], 0.0);
        assert_eq!(f.to_luma8(), g);
    }

    #[test]
    fn luma16_round_trip_is_exact() {
        let g = Gray16Image::from_fn(1024, 1, |x, _| Luma([(x * 64 + x / 16) as u16]));
        assert_eq!(Image::from_luma16(&g).to_luma16(), g);
    }

    #[test]
    fn quantise_clamps() {
        let img = Image::new(1, 4, vec![-0.5, 1.5, f32::NAN, 0.5]).unwrap();
        assert_eq!(img.to_luma8().as_raw(), &[0, 255, 0, 128]);
    }

    #[test]
    fn bad_lengths_are_typed() {
        assert_eq!(
            Image::new(2, 3, vec![0.0; 5]).unwrap_err(),
            ConvError::BufferLength { rows: 2, cols: 3, expected: 6, got: 5 }
        );
        assert!(ImageView::<f32>::new(usize::MAX, 2, &[]).is_err());
        let mut buf = [0.0; 3];
        assert!(ImageViewMut::new(2, 2, &mut buf).is_err());
    }

    #[test]
    fn buffer_moves_without_copy() {
        let img = Image::from_fn(2, 3, |x, y| (x * 3 + y) as f32);
        let ptr = img.data().as_ptr();
        let buf = img.into_buffer();
        assert_eq!(buf.dimensions(), (3, 2));
        assert_eq!(buf.get_pixel(2, 1).0[0], 5.0);
        let back = Image::from_buffer(buf);
        assert_eq!(back.data().as_ptr(), ptr);
        let mut buf = back.into_buffer();
        let mut v = ImageViewMut::from_buffer(&mut buf);
        v.data_mut()[0] = 7.0;
        assert_eq!(buf.get_pixel(0, 0).0[0], 7.0);
    }

    #[test]
    fn finite_check_names_pixel() {
        let mut img = Image::zeros(3, 4);
        assert!(img.check_finite().is_ok());
        img[(2, 1)] = f32::INFINITY;
        assert_eq!(img.check_finite().unwrap_err(), ConvError::NonFinitePixel { row: 2, col: 1 });
    }
}
