//! The structure tensor and the Harris and Shi–Tomasi corner responses, in one fused
//! streaming pass: Sobel gradients, their products, the window sum and the response are
//! computed row by row in buffers that stay in cache; no intermediate image is written.
//!
//! # Definitions
//! With `∇h, ∇v` the Sobel gradients of [`crate::gradients`] and `w` a window of weights
//! summing to 1,
//!
//! $$ M(x, y) = \sum_{u, v} w(u, v) \begin{bmatrix} \nabla_h^2 & \nabla_h \nabla_v \\ \nabla_h \nabla_v & \nabla_v^2 \end{bmatrix}(x + u, y + v) = \begin{bmatrix} A & C \\ C & B \end{bmatrix}, $$
//!
//! $$ R_{\text{Harris}} = \det M - k\,(\operatorname{tr} M)^2 = AB - C^2 - k (A + B)^2, \qquad R_{\text{Shi–Tomasi}} = \lambda_{\min}(M) = \tfrac{A + B}{2} - \sqrt{\big(\tfrac{A - B}{2}\big)^2 + C^2}. $$
//!
//! `R` is positive at corners (both eigenvalues large), negative on edges (one large), and
//! near zero in flat regions.
//!
//! # Borders
//! The border rule is honoured all the way through: the pipeline computes exactly what it
//! would on the image extended to the whole plane by `border`, cropped to the image. (So
//! with [`Border::Zero`] the image's own frame is an edge, as it is for every later stage.)
//!
//! # Scale
//! Gradients are the raw Sobel sums and the window weights sum to 1, so `R` scales as the
//! fourth power of the intensity. OpenCV's `cornerHarris` sums the window unnormalised and
//! scales the derivatives by its own factor; its `R` differs from this one by a constant
//! factor, which moves no corner and no relative threshold.

use crate::gradient::sobel_products_row;
use crate::{FeaturesError, Result};
use vesta_conv::{
    Border, BorderedRows, ConvError, Image, ImageBuilder, ImageView, ImageViewMut, OutRow, Pixel, PushRow,
    RowRing, RowsView, filter_row, kernels,
};

/// The window `w` of the structure tensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Window {
    /// A `side × side` box of equal weights `1/side²` (`side` odd). `Box { side: 3 }` is
    /// the window of OpenCV's `cornerHarris(blockSize = 3)`.
    Box {
        /// Side in pixels, odd, at least 1.
        side: usize,
    },
    /// A Gaussian of standard deviation `sigma`, truncated at `⌊4σ + ½⌋` and normalised
    /// (scikit-image's `corner_harris` uses σ = 1).
    Gaussian {
        /// Standard deviation in pixels, finite and positive.
        sigma: f64,
    },
}

impl Default for Window {
    /// `Gaussian { sigma: 1.0 }`.
    fn default() -> Self {
        Window::Gaussian { sigma: 1.0 }
    }
}

impl Window {
    /// The 1-D taps of the window (it is separable), summing to 1.
    ///
    /// # Errors
    /// [`FeaturesError::InvalidWindow`] for an even or zero side,
    /// [`FeaturesError::Conv`] with `TooLarge` for a side beyond
    /// [`vesta_conv::MAX_KERNEL_SIDE`] and `InvalidSigma` for a σ out of range.
    pub fn taps(self) -> Result<Vec<f32>> {
        match self {
            Window::Box { side } => {
                if side == 0 || side.is_multiple_of(2) {
                    return Err(FeaturesError::InvalidWindow { side });
                }
                if side > vesta_conv::MAX_KERNEL_SIDE {
                    let max = vesta_conv::MAX_KERNEL_SIDE;
                    return Err(ConvError::TooLarge { what: "box window side", requested: side, max }.into());
                }
                Ok(vec![1.0 / side as f32; side])
            }
            Window::Gaussian { sigma } => {
                let g = kernels::gaussian(sigma)?;
                Ok(g.row().to_vec())
            }
        }
    }
}

/// Parameters of the Harris response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HarrisParams {
    /// The window of the structure tensor. Default: `Window::Gaussian { sigma: 1.0 }`, the
    /// window of scikit-image's `corner_harris`: round (no preferred direction, unlike a
    /// box) and wide enough to average the Sobel products over a corner's neighbourhood,
    /// while corners 5 px apart stay apart.
    pub window: Window,
    /// The Harris constant `k` in `det M − k (tr M)²`, in `(0, 0.25)`. Default: `0.04`
    /// (the value of Harris and Stephens, and of OpenCV's and scikit-image's examples).
    pub k: f64,
}

impl Default for HarrisParams {
    fn default() -> Self {
        Self { window: Window::default(), k: 0.04 }
    }
}

impl HarrisParams {
    /// The window.
    #[must_use]
    pub fn with_window(mut self, window: Window) -> Self {
        self.window = window;
        self
    }

    /// The constant `k`.
    #[must_use]
    pub fn with_k(mut self, k: f64) -> Self {
        self.k = k;
        self
    }

    /// Checks `k` and the window.
    ///
    /// # Errors
    /// [`FeaturesError::InvalidK`], and the errors of [`Window::taps`].
    pub fn validate(&self) -> Result<Vec<f32>> {
        if !(self.k > 0.0 && self.k < 0.25) {
            return Err(FeaturesError::InvalidK { k: self.k });
        }
        self.window.taps()
    }
}

/// The three distinct entries of the structure tensor at every pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct StructureTensor {
    /// `A = Σ w ∇h²`.
    pub a: Image,
    /// `B = Σ w ∇v²`.
    pub b: Image,
    /// `C = Σ w ∇h ∇v`.
    pub c: Image,
}

/// What the pipeline writes at the end of each row.
#[derive(Clone, Copy, PartialEq)]
enum Finish {
    /// `A, B, C` into three rows.
    Tensor,
    /// `AB − C² − k(A + B)²` into one row.
    Harris(f32),
    /// `λ_min` into one row.
    ShiTomasi,
}

/// Pixels per vector chunk: the streaming layer's [`vesta_conv::ROW_CHUNK`].
const L: usize = vesta_conv::ROW_CHUNK;

/// The tensor entries at one pixel from their window sums, finished.
#[inline(always)]
fn finish_px(a: f32, b: f32, c: f32, finish: Finish) -> f32 {
    match finish {
        Finish::Harris(k) => {
            let t = a + b;
            a.mul_add(b, -(c * c)) - k * t * t
        }
        Finish::ShiTomasi => {
            let d = 0.5 * (a - b);
            0.5 * (a + b) - d.mul_add(d, c * c).sqrt()
        }
        Finish::Tensor => a,
    }
}

vesta_linalg::simd_fn! {
    /// The vertical window pass over the product ring and the response, fused, for one
    /// output row: [`finish_rows`].
    fn tensor_finish_row(
        rows: RowsView<'_>,
        taps: &[f32],
        finish: Finish,
        out: &mut [OutRow<'_>; 1],
        b_out: &mut [OutRow<'_>; 1],
        c_out: &mut [OutRow<'_>; 1],
    ) {
        finish_rows(rows, taps, finish, out, b_out, c_out);
    }
}

vesta_linalg::simd_fn! {
    /// [`tensor_finish_row`] for [`BLOCK`] consecutive output rows: [`finish_rows`].
    fn tensor_finish_block(
        rows: RowsView<'_>,
        taps: &[f32],
        finish: Finish,
        out: &mut [OutRow<'_>; BLOCK],
        b_out: &mut [OutRow<'_>; BLOCK],
        c_out: &mut [OutRow<'_>; BLOCK],
    ) {
        finish_rows(rows, taps, finish, out, b_out, c_out);
    }
}

/// Output rows finished together, chunk by chunk: the `taps + BLOCK − 1` product rows
/// they read are loaded from L2 once per chunk and then from L1, where one row at a time
/// loaded each of its `taps` rows from L2.
pub(crate) const BLOCK: usize = 4;

#[cfg(test)]
thread_local! {
    /// Tests set it to finish one row at a time, so that blocks of [`BLOCK`] rows can be
    /// compared with it bit for bit.
    pub(crate) static FORCE_ONE_ROW: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// The vertical window pass over the product ring and the response, fused, for `N`
/// consecutive output rows, row `i` over the window's rows `i .. i + taps.len()`: for
/// each pixel `A = Σ_a w[a]·∇h²[a]` (fused multiply-adds from 0, taps in order),
/// likewise `B` and `C`, then the response; the tensor never leaves registers unless
/// asked for (`b_out` and `c_out` are written for [`Finish::Tensor`] only, and may be
/// empty rows otherwise).
#[inline(always)]
fn finish_rows<const N: usize>(
    rows: RowsView<'_>,
    taps: &[f32],
    finish: Finish,
    out: &mut [OutRow<'_>; N],
    b_out: &mut [OutRow<'_>; N],
    c_out: &mut [OutRow<'_>; N],
) {
    let cols = out[0].len();
    let (chunks, tail) = (cols / L, cols % L);
    for ch in 0..chunks {
        let y = ch * L;
        for i in 0..N {
            let (mut a, mut b, mut c) = ([0.0f32; L], [0.0f32; L], [0.0f32; L]);
            for (t, &w) in taps.iter().enumerate() {
                let row = rows.row(i + t);
                let (pa, pb, pc) =
                    (&row[y..y + L], &row[cols + y..cols + y + L], &row[2 * cols + y..2 * cols + y + L]);
                for l in 0..L {
                    a[l] = w.mul_add(pa[l], a[l]);
                    b[l] = w.mul_add(pb[l], b[l]);
                    c[l] = w.mul_add(pc[l], c[l]);
                }
            }
            if finish == Finish::Tensor {
                out[i].put(y, &a);
                b_out[i].put(y, &b);
                c_out[i].put(y, &c);
                continue;
            }
            let mut r = [0.0f32; L];
            match finish {
                Finish::Harris(_) => (0..L).for_each(|l| r[l] = finish_px(a[l], b[l], c[l], finish)),
                _ => (0..L).for_each(|l| r[l] = finish_px(a[l], b[l], c[l], Finish::ShiTomasi)),
            }
            out[i].put(y, &r);
        }
    }
    for y in cols - tail..cols {
        for i in 0..N {
            let (mut a, mut b, mut c) = (0.0f32, 0.0f32, 0.0f32);
            for (t, &w) in taps.iter().enumerate() {
                let row = rows.row(i + t);
                a = w.mul_add(row[y], a);
                b = w.mul_add(row[cols + y], b);
                c = w.mul_add(row[2 * cols + y], c);
            }
            out[i].set(y, finish_px(a, b, c, finish));
            if finish == Finish::Tensor {
                b_out[i].set(y, b);
                c_out[i].set(y, c);
            }
        }
    }
}

/// A block of output rows to finish: `n` rows ([`BLOCK`], or 1 for the last rows of a
/// band) over a window of `taps + n − 1` product rows.
struct Rows<'w> {
    window: RowsView<'w>,
    n: usize,
}

impl Rows<'_> {
    /// Finishes the block's rows into `N` rows of each output (`N` = `self.n`).
    #[inline]
    fn finish<const N: usize>(
        &self,
        taps: &[f32],
        finish: Finish,
        out: &mut [OutRow<'_>; N],
        b_out: &mut [OutRow<'_>; N],
        c_out: &mut [OutRow<'_>; N],
    ) {
        debug_assert_eq!(N, self.n, "one output row per row of the block");
        let window = self.window.rows(0, taps.len() + N - 1);
        // N is BLOCK or 1: a cast between equal array types
        if let (Ok(o), Ok(b), Ok(c)) = (
            <&mut [OutRow<'_>; BLOCK]>::try_from(&mut out[..]),
            <&mut [OutRow<'_>; BLOCK]>::try_from(&mut b_out[..]),
            <&mut [OutRow<'_>; BLOCK]>::try_from(&mut c_out[..]),
        ) {
            tensor_finish_block(window, taps, finish, o, b, c);
        } else {
            for i in 0..N {
                tensor_finish_row(
                    self.window.rows(i, taps.len()),
                    taps,
                    finish,
                    std::array::from_mut(&mut out[i]),
                    std::array::from_mut(&mut b_out[i]),
                    std::array::from_mut(&mut c_out[i]),
                );
            }
        }
    }

    /// The block's rows of a one-channel response, stored into `N` rows.
    #[inline]
    fn respond<const N: usize>(&self, taps: &[f32], finish: Finish, out: &mut [OutRow<'_>; N]) {
        let empty = || std::array::from_fn(|_| OutRow::new(&mut []));
        self.finish(taps, finish, out, &mut empty(), &mut empty());
    }
}

/// Streams the structure tensor of `image` over the output rows `band` in order, handing
/// `emit` blocks of rows with their window of product rows (to finish with
/// [`Rows::finish`]).
/// Each output row is computed from the product rows of its window alone, and each
/// product row from the three input rows around it, so bands streamed apart (on threads)
/// give the bits of one pass.
fn tensor_rows<P: Pixel>(
    image: ImageView<'_, P>,
    taps: &[f32],
    border: Border,
    band: std::ops::Range<usize>,
    mut emit: impl FnMut(Rows<'_>),
) -> Result<()> {
    let cols = image.cols();
    let r = taps.len() / 2;
    // input rows extended by r + 1 columns: Sobel needs one, the window r more
    let mut input = BorderedRows::new(image, border, r + 1, 3)?;
    let ext = cols + 2 * r;
    let mut prod = vec![0.0f32; 3 * ext];
    // ring of horizontally window-filtered product rows, the three channels side by side
    vesta_conv::check_kernel_fits(image, taps.len() + 2, taps.len() + 2)?;
    let width = cols.checked_mul(3).ok_or(ConvError::TooLarge {
        what: "image width",
        requested: cols,
        max: usize::MAX / 3,
    })?;
    // blocks of BLOCK rows need BLOCK − 1 more product rows; on images so wide that the
    // ring would then exceed its bound, rows one at a time (as before blocks)
    #[cfg(test)]
    let one = FORCE_ONE_ROW.with(std::cell::Cell::get);
    #[cfg(not(test))]
    let one = false;
    let (mut ring, most) = match RowRing::new(taps.len() + BLOCK - 1, width) {
        Ok(ring) if !one => (ring, BLOCK),
        _ => (RowRing::new(taps.len(), width)?, 1),
    };
    let mut x = band.start;
    while x < band.end {
        let n = if band.end - x >= most { most } else { 1 };
        let window = ring.advance(x as isize - r as isize, |p, slot| {
            let w = input.window(p - 1);
            sobel_products_row(w.row(0), w.row(1), w.row(2), &mut prod);
            for ch in 0..3 {
                filter_row(&prod[ch * ext..(ch + 1) * ext], taps, &mut slot[ch * cols..(ch + 1) * cols])
                    .expect("taps validated, lengths by construction");
            }
        });
        emit(Rows { window, n });
        x += n;
    }
    Ok(())
}

/// The next `N` rows of a caller's image, to store into.
fn next_rows<'o, const N: usize>(rows: &mut std::slice::ChunksExactMut<'o, f32>) -> [OutRow<'o>; N] {
    std::array::from_fn(|_| OutRow::new(rows.next().expect("a row of `out` per row of the image")))
}

/// A block of one-channel response rows (Harris, Shi–Tomasi) pushed into `out`.
#[inline]
fn push_response(out: &mut impl PushRow, rows: &Rows<'_>, taps: &[f32], finish: Finish) {
    if rows.n == BLOCK {
        out.push_rows::<BLOCK>(|o| rows.respond(taps, finish, o));
    } else {
        out.push_row(|o| rows.respond(taps, finish, std::array::from_mut(o)));
    }
}

/// A block of one-channel response rows stored into the next rows of a caller's image.
#[inline]
fn store_response(
    out: &mut std::slice::ChunksExactMut<'_, f32>,
    rows: &Rows<'_>,
    taps: &[f32],
    finish: Finish,
) {
    if rows.n == BLOCK {
        rows.respond(taps, finish, &mut next_rows::<BLOCK>(out));
    } else {
        rows.respond(taps, finish, &mut next_rows::<1>(out));
    }
}

/// The structure tensor `M` at every pixel (its three distinct entries), with the
/// window and border described in the module docs.
///
/// In a loop over frames, dropping the three images leaves their buffers to the next call
/// on the same thread (`vesta_conv::Image`, "Memory"), so that it costs about what
/// [`structure_tensor_into`] does (1.01x at 1080p and 0.97x at 4K, against 4.7x and 4.2x
/// when the freed memory went back to the system; `benches/README.md`, session 17).
///
/// # Errors
/// The errors of [`Window::taps`]; empty image or non-finite border constant.
pub fn structure_tensor<'a, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    window: Window,
    border: Border,
) -> Result<StructureTensor> {
    let image = image.into();
    let taps = window.taps()?;
    let (rows, cols) = (image.rows(), image.cols());
    let (mut a, mut b, mut c) =
        (ImageBuilder::new(rows, cols)?, ImageBuilder::new(rows, cols)?, ImageBuilder::new(rows, cols)?);
    tensor_rows(image, &taps, border, 0..rows, |w| {
        if w.n == BLOCK {
            a.push_rows::<BLOCK>(|ra| {
                b.push_rows(|rb| c.push_rows(|rc| w.finish(&taps, Finish::Tensor, ra, rb, rc)));
            });
        } else {
            a.push_rows::<1>(|ra| {
                b.push_rows(|rb| c.push_rows(|rc| w.finish(&taps, Finish::Tensor, ra, rb, rc)));
            });
        }
    })?;
    Ok(StructureTensor { a: a.finish(), b: b.finish(), c: c.finish() })
}

/// [`structure_tensor`] into a caller's [`StructureTensor`] (a previous result, say),
/// whose three images have the input's shape.
///
/// ```
/// use vesta_features::{structure_tensor, structure_tensor_into, Border, Image, Window};
/// let frame = Image::from_fn(20, 30, |row, col| ((row * col) % 7) as f32);
/// let mut m = structure_tensor(&frame, Window::default(), Border::Reflect101).unwrap();
/// let next = Image::from_fn(20, 30, |row, col| ((row + 2 * col) % 5) as f32);
/// structure_tensor_into(&next, Window::default(), Border::Reflect101, &mut m).unwrap();
/// assert_eq!(m, structure_tensor(&next, Window::default(), Border::Reflect101).unwrap());
/// ```
///
/// # Errors
/// As [`structure_tensor`], and [`FeaturesError::Conv`] with [`ConvError::ShapeMismatch`]
/// if an image of `out` is not the input's shape.
pub fn structure_tensor_into<'a, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    window: Window,
    border: Border,
    out: &mut StructureTensor,
) -> Result<()> {
    let image = image.into();
    let taps = window.taps()?;
    let (rows, cols) = (image.rows(), image.cols());
    for m in [&mut out.a, &mut out.b, &mut out.c] {
        m.view_mut().check_shape(rows, cols)?;
    }
    let n = cols.max(1);
    let (mut ra, mut rb, mut rc) = (
        out.a.data_mut().chunks_exact_mut(n),
        out.b.data_mut().chunks_exact_mut(n),
        out.c.data_mut().chunks_exact_mut(n),
    );
    tensor_rows(image, &taps, border, 0..rows, |w| {
        if w.n == BLOCK {
            let (mut a, mut b, mut c) = (next_rows(&mut ra), next_rows(&mut rb), next_rows(&mut rc));
            w.finish::<BLOCK>(&taps, Finish::Tensor, &mut a, &mut b, &mut c);
        } else {
            let (mut a, mut b, mut c) = (next_rows(&mut ra), next_rows(&mut rb), next_rows(&mut rc));
            w.finish::<1>(&taps, Finish::Tensor, &mut a, &mut b, &mut c);
        }
    })
}

/// Runs the pipeline to a one-channel response, each output pixel stored once straight
/// into the new image ([`ImageBuilder`]: never zero-filled first).
fn response<P: Pixel>(
    image: ImageView<'_, P>,
    taps: &[f32],
    border: Border,
    finish: Finish,
) -> Result<Image> {
    let mut out = ImageBuilder::new(image.rows(), image.cols())?;
    tensor_rows(image, taps, border, 0..image.rows(), |w| push_response(&mut out, &w, taps, finish))?;
    Ok(out.finish())
}

/// [`response`] into a caller's image of the input's shape.
fn response_into<P: Pixel>(
    image: ImageView<'_, P>,
    taps: &[f32],
    border: Border,
    finish: Finish,
    mut out: ImageViewMut<'_>,
) -> Result<()> {
    out.check_shape(image.rows(), image.cols())?;
    let cols = image.cols();
    let mut rows = out.data_mut().chunks_exact_mut(cols.max(1));
    tensor_rows(image, taps, border, 0..image.rows(), |w| store_response(&mut rows, &w, taps, finish))
}

/// Rows per band of the threaded responses: a band's ring re-computes the window's reach
/// of product rows above it, and bands of at least 8 windows keep that below an eighth.
#[cfg(feature = "rayon")]
fn par_band_rows(rows: usize, taps: &[f32]) -> usize {
    // whole blocks, so that only the last band ends in rows finished one by one
    rows.div_ceil(4 * rayon::current_num_threads().max(1)).max(8 * taps.len()).max(16).next_multiple_of(BLOCK)
}

/// [`response`] over bands of rows on rayon's threads: the same bits, each band stored
/// once into its rows of the new image.
#[cfg(feature = "rayon")]
fn response_par<P: Pixel>(
    image: ImageView<'_, P>,
    taps: &[f32],
    border: Border,
    finish: Finish,
) -> Result<Image> {
    if image.is_empty() {
        // the single-threaded path reports it
        return response(image, taps, border, finish);
    }
    ImageBuilder::new(image.rows(), image.cols())?
        .par_bands(par_band_rows(image.rows(), taps), |range, band| {
            tensor_rows(image, taps, border, range, |w| push_response(band, &w, taps, finish))
        })
}

/// [`response_into`] over bands of rows on rayon's threads: the same bits.
#[cfg(feature = "rayon")]
fn response_par_into<P: Pixel>(
    image: ImageView<'_, P>,
    taps: &[f32],
    border: Border,
    finish: Finish,
    mut out: ImageViewMut<'_>,
) -> Result<()> {
    use rayon::prelude::*;
    out.check_shape(image.rows(), image.cols())?;
    if image.is_empty() {
        return response_into(image, taps, border, finish, out);
    }
    let (rows, cols) = (image.rows(), image.cols());
    let band = par_band_rows(rows, taps);
    out.data_mut().par_chunks_mut(band * cols).enumerate().try_for_each(|(b, chunk)| {
        let range = b * band..b * band + chunk.len() / cols;
        let mut rows = chunk.chunks_exact_mut(cols);
        tensor_rows(image, taps, border, range, |w| store_response(&mut rows, &w, taps, finish))
    })
}

/// Harris and Shi–Tomasi responses on rayon's threads (re-exported in [`crate::par`]).
#[cfg(feature = "rayon")]
pub(crate) mod par {
    use super::{Finish, HarrisParams, Window, response_par, response_par_into};
    use crate::Result;
    use vesta_conv::{Border, Image, ImageView, ImageViewMut, Pixel};

    /// [`crate::harris_response`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::harris_response`].
    pub fn harris_response<'a, P: Pixel>(
        image: impl Into<ImageView<'a, P>>,
        params: &HarrisParams,
        border: Border,
    ) -> Result<Image> {
        let taps = params.validate()?;
        response_par(image.into(), &taps, border, Finish::Harris(params.k as f32))
    }

    /// [`crate::shi_tomasi_response`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::shi_tomasi_response`].
    pub fn shi_tomasi_response<'a, P: Pixel>(
        image: impl Into<ImageView<'a, P>>,
        window: Window,
        border: Border,
    ) -> Result<Image> {
        let taps = window.taps()?;
        response_par(image.into(), &taps, border, Finish::ShiTomasi)
    }

    /// [`crate::harris_response_into`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::harris_response_into`].
    pub fn harris_response_into<'a, 'b, P: Pixel>(
        image: impl Into<ImageView<'a, P>>,
        params: &HarrisParams,
        border: Border,
        out: impl Into<ImageViewMut<'b>>,
    ) -> Result<()> {
        let taps = params.validate()?;
        response_par_into(image.into(), &taps, border, Finish::Harris(params.k as f32), out.into())
    }

    /// [`crate::shi_tomasi_response_into`] on rayon's threads; bitwise identical results.
    ///
    /// # Errors
    /// As [`crate::shi_tomasi_response_into`].
    pub fn shi_tomasi_response_into<'a, 'b, P: Pixel>(
        image: impl Into<ImageView<'a, P>>,
        window: Window,
        border: Border,
        out: impl Into<ImageViewMut<'b>>,
    ) -> Result<()> {
        let taps = window.taps()?;
        response_par_into(image.into(), &taps, border, Finish::ShiTomasi, out.into())
    }
}

/// The Harris response `R = det M − k (tr M)²` at every pixel, in one fused pass.
///
/// ```
/// use vesta_features::{Border, Image};
/// use vesta_features::{harris_response, HarrisParams};
/// // a bright square on black: positive at its corners, negative along its edges
/// let img = Image::from_fn(40, 40, |row, col| if (10..30).contains(&row) && (10..30).contains(&col) { 1.0 } else { 0.0 });
/// let r = harris_response(&img, &HarrisParams::default(), Border::Replicate).unwrap();
/// assert!(r[(10, 10)] > 0.0); // corner
/// assert!(r[(10, 20)] < 0.0); // edge
/// assert!(r[(2, 2)].abs() < 1e-6); // flat
/// ```
///
/// Intensities in any photometric range are fine; since the response grows as the fourth
/// power of the contrast, a contrast beyond about `10⁹` overflows `f32` to `±∞` here,
/// which [`crate::select_corners`] and [`crate::detect_corners`] report
/// ([`FeaturesError::NonFiniteResponse`]).
///
/// # Errors
/// [`FeaturesError::InvalidK`], [`FeaturesError::InvalidWindow`], and
/// [`FeaturesError::Conv`] for an invalid σ, an empty image or a non-finite border
/// constant.
pub fn harris_response<'a, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    params: &HarrisParams,
    border: Border,
) -> Result<Image> {
    let taps = params.validate()?;
    response(image.into(), &taps, border, Finish::Harris(params.k as f32))
}

/// The Shi–Tomasi response `λ_min(M)` at every pixel, in one fused pass.
///
/// # Errors
/// As [`structure_tensor`].
pub fn shi_tomasi_response<'a, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    window: Window,
    border: Border,
) -> Result<Image> {
    let taps = window.taps()?;
    response(image.into(), &taps, border, Finish::ShiTomasi)
}

/// [`harris_response`] into a caller's image of the input's shape.
///
/// # Errors
/// As [`harris_response`], and [`FeaturesError::Conv`] with
/// [`ConvError::ShapeMismatch`] if `out` is not the input's shape.
pub fn harris_response_into<'a, 'b, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    params: &HarrisParams,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    let taps = params.validate()?;
    response_into(image.into(), &taps, border, Finish::Harris(params.k as f32), out.into())
}

/// [`shi_tomasi_response`] into a caller's image of the input's shape.
///
/// # Errors
/// As [`harris_response_into`].
pub fn shi_tomasi_response_into<'a, 'b, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    window: Window,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    let taps = window.taps()?;
    response_into(image.into(), &taps, border, Finish::ShiTomasi, out.into())
}
