//! Multi-threaded filtering over bands of rows, on rayon's global pool (feature `rayon`).
//!
//! The output rows are split into bands and each band runs the single-threaded engine;
//! every pixel is computed by the same operations in the same order as in
//! [`crate::convolve`], so the results are **bitwise identical** whatever the number of
//! threads.

use crate::filter::private::{Mode, Taps};
use crate::filter::{Exec, filter_alloc, filter_into, run_band};
use crate::{Border, Filter, Image, ImageView, ImageViewMut, Result};
use rayon::prelude::*;

/// Rows per band: enough bands for load balance, each long enough to amortise the ring.
fn band_rows(rows: usize, kh: usize) -> usize {
    let threads = rayon::current_num_threads().max(1);
    (rows.div_ceil(4 * threads)).max(4 * kh).max(16)
}

/// Runs the engine over bands of output rows on rayon's threads.
pub(crate) fn run_bands(image: ImageView<'_>, taps: &Taps<'_>, border: Border, kh: usize, out: &mut [f32]) {
    let cols = image.cols();
    let band = band_rows(image.rows(), kh);
    out.par_chunks_mut(band * cols).enumerate().for_each(|(b, chunk)| {
        let start = b * band;
        run_band(image, taps, border, start..start + chunk.len() / cols, chunk);
    });
}

/// [`crate::convolve`] on all of rayon's threads; bitwise identical results.
///
/// # Errors
/// As [`crate::convolve`].
pub fn convolve<'a, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a>>,
    kernel: &F,
    border: Border,
) -> Result<Image> {
    filter_alloc(image.into(), kernel, border, Mode::Convolve, Exec::Par)
}

/// [`crate::convolve_into`] on all of rayon's threads; bitwise identical results.
///
/// # Errors
/// As [`crate::convolve_into`].
pub fn convolve_into<'a, 'b, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a>>,
    kernel: &F,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    filter_into(image.into(), kernel, border, out.into(), Mode::Convolve, Exec::Par)
}

/// [`crate::correlate`] on all of rayon's threads; bitwise identical results.
///
/// # Errors
/// As [`crate::correlate`].
pub fn correlate<'a, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a>>,
    kernel: &F,
    border: Border,
) -> Result<Image> {
    filter_alloc(image.into(), kernel, border, Mode::Correlate, Exec::Par)
}

/// [`crate::correlate_into`] on all of rayon's threads; bitwise identical results.
///
/// # Errors
/// As [`crate::correlate_into`].
pub fn correlate_into<'a, 'b, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a>>,
    kernel: &F,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    filter_into(image.into(), kernel, border, out.into(), Mode::Correlate, Exec::Par)
}
