//! Multi-threaded filtering over bands of rows, on rayon's global pool (feature `rayon`).
//!
//! The output rows are split into bands and each band runs the single-threaded engine;
//! every pixel is computed by the same operations in the same order as in
//! [`crate::convolve`], so the results are **bitwise identical** whatever the number of
//! threads.

use crate::engine::Mode;
use crate::filter::{Exec, filter_alloc, filter_into};
use crate::{Border, Filter, Image, ImageView, ImageViewMut, Pixel, Result};

/// Frees the buffers of dropped images that rayon's threads and the calling thread keep
/// for their next allocating calls ([`Image`], "Memory"), and returns how many bytes
/// they held. Each thread keeps its own (images dropped inside a parallel loop stay with
/// the worker that dropped them), and [`Image::release_cache`] reaches only the calling
/// thread.
///
/// ```
/// vesta_conv::par::release_cache();
/// rayon::broadcast(|_| drop(vesta_conv::Image::zeros(512, 1024))); // 2 MiB on each thread
/// assert!(vesta_conv::par::release_cache() >= rayon::current_num_threads() * (2 << 20));
/// ```
pub fn release_cache() -> usize {
    rayon::broadcast(|_| crate::cache::release()).into_iter().sum::<usize>() + crate::cache::release()
}

/// [`crate::convolve`] on all of rayon's threads; bitwise identical results.
///
/// # Errors
/// As [`crate::convolve`].
pub fn convolve<'a, P: Pixel, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a, P>>,
    kernel: &F,
    border: Border,
) -> Result<Image> {
    filter_alloc(image.into(), kernel, border, Mode::Convolve, Exec::Par)
}

/// [`crate::convolve_into`] on all of rayon's threads; bitwise identical results.
///
/// # Errors
/// As [`crate::convolve_into`].
pub fn convolve_into<'a, 'b, P: Pixel, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a, P>>,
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
pub fn correlate<'a, P: Pixel, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a, P>>,
    kernel: &F,
    border: Border,
) -> Result<Image> {
    filter_alloc(image.into(), kernel, border, Mode::Correlate, Exec::Par)
}

/// [`crate::correlate_into`] on all of rayon's threads; bitwise identical results.
///
/// # Errors
/// As [`crate::correlate_into`].
pub fn correlate_into<'a, 'b, P: Pixel, F: Filter + ?Sized>(
    image: impl Into<ImageView<'a, P>>,
    kernel: &F,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    filter_into(image.into(), kernel, border, out.into(), Mode::Correlate, Exec::Par)
}
