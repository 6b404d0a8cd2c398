//! Multi-threaded filtering over bands of rows, on rayon's global pool (feature `rayon`).
//!
//! The output rows are split into bands and each band runs the single-threaded engine;
//! every pixel is computed by the same operations in the same order as in
//! [`crate::convolve`], so the results are **bitwise identical** whatever the number of
//! threads.

use crate::filter::private::Mode;
use crate::filter::{check_out, run_band, validate};
use crate::{Border, Filter, Image, ImageView, ImageViewMut, Result};
use rayon::prelude::*;

/// Rows per band: enough bands for load balance, each long enough to amortise the ring.
fn band_rows(rows: usize, kh: usize) -> usize {
    let threads = rayon::current_num_threads().max(1);
    (rows.div_ceil(4 * threads)).max(4 * kh).max(16)
}

fn filter_into<F: Filter + ?Sized>(
    image: ImageView<'_>,
    kernel: &F,
    border: Border,
    mut out: ImageViewMut<'_>,
    mode: Mode,
) -> Result<()> {
    let (rows, cols) = validate(image, border)?;
    check_out(image, &out)?;
    let taps = kernel.taps(mode);
    let band = band_rows(rows, kernel.shape().0);
    out.data_mut().par_chunks_mut(band * cols).enumerate().for_each(|(b, chunk)| {
        let start = b * band;
        run_band(image, &taps, border, start..start + chunk.len() / cols, chunk);
    });
    Ok(())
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
    let image = image.into();
    let mut out = Image::zeros(image.rows(), image.cols());
    filter_into(image, kernel, border, out.view_mut(), Mode::Convolve)?;
    Ok(out)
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
    filter_into(image.into(), kernel, border, out.into(), Mode::Convolve)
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
    let image = image.into();
    let mut out = Image::zeros(image.rows(), image.cols());
    filter_into(image, kernel, border, out.view_mut(), Mode::Correlate)?;
    Ok(out)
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
    filter_into(image.into(), kernel, border, out.into(), Mode::Correlate)
}
