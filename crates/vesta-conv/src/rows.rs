//! Streaming access to rows, for pipelines that fuse several stages in one pass over an
//! image (gradients, structure tensors) and so cannot be written as one convolution:
//! a [`RowRing`] of computed rows, [`BorderedRows`] of border-extended input rows, and
//! the engine's SIMD 1-D passes over them, [`filter_row`] and [`combine_rows`].

use crate::engine::{extend_row, horizontal_1d, symmetric, vertical_1d};
use crate::images::validate;
use crate::ring::{RowRing, RowsView};
use crate::{Border, ConvError, ImageView, MAX_KERNEL_SIDE, Pixel, Result};

/// A sliding window over the rows of an image extended by a [`Border`] rule, to any
/// virtual row index and to `pad` columns on each side.
///
/// Row `v` of the window is input row `v` (any integer; outside rows are read by the
/// rule), extended to columns `−pad .. cols + pad`: element `k` of the slice is column
/// `k − pad`. Each row is extended once and kept in a [`RowRing`] of `window` slots as the
/// window slides down; this is the machinery of [`crate::convolve`], exposed.
///
/// ```
/// use vesta_conv::{Border, BorderedRows, Image};
/// let img = Image::from_fn(3, 4, |row, col| (10 * row + col) as f32);
/// let mut rows = BorderedRows::new(img.view(), Border::Reflect101, 1, 3).unwrap();
/// let w = rows.window(-1); // virtual rows -1, 0, 1
/// assert_eq!(w.row(0), &[11.0, 10.0, 11.0, 12.0, 13.0, 12.0]); // row -1 reads row 1
/// assert_eq!(w.row(1), &[1.0, 0.0, 1.0, 2.0, 3.0, 2.0]);
/// ```
#[derive(Debug)]
pub struct BorderedRows<'a, P = f32> {
    src: ImageView<'a, P>,
    border: Border,
    pad: usize,
    ring: RowRing,
}

impl<'a, P: Pixel> BorderedRows<'a, P> {
    /// A window of `window` rows over `image` extended by `border`, `pad` columns each side.
    ///
    /// # Errors
    /// [`ConvError::EmptyImage`], [`ConvError::NonFiniteBorder`],
    /// [`ConvError::EmptyWindow`] for a zero-row window, and
    /// [`ConvError::KernelTooLarge`] or [`ConvError::TooLarge`] for a window or a
    /// padding far larger than the image ([`crate::check_kernel_fits`]).
    pub fn new(image: ImageView<'a, P>, border: Border, pad: usize, window: usize) -> Result<Self> {
        validate(image, border)?;
        if window == 0 {
            return Err(ConvError::EmptyWindow);
        }
        let side = pad.checked_mul(2).and_then(|p| p.checked_add(1)).ok_or(ConvError::TooLarge {
            what: "padding",
            requested: pad,
            max: MAX_KERNEL_SIDE / 2,
        })?;
        crate::check_kernel_fits(image, window, side)?;
        Ok(Self { src: image, border, pad, ring: RowRing::new(window, image.cols() + 2 * pad)? })
    }

    /// Length of each extended row, `cols + 2·pad`.
    pub fn width(&self) -> usize {
        self.ring.width()
    }

    /// Slides the window to virtual rows `first .. first + window` and returns them (a
    /// window reaching past `isize::MAX` is moved back to end there, as
    /// [`RowRing::advance`](crate::RowRing::advance) does).
    #[inline]
    pub fn window(&mut self, first: isize) -> RowsView<'_> {
        let (src, border, start) = (self.src, self.border, -(self.pad as isize));
        self.ring.advance(first, |v, buf| extend_row(src, border, v, start, buf))
    }
}

fn check_taps(taps: &[f32]) -> Result<()> {
    if taps.is_empty() {
        return Err(ConvError::EmptyKernel { rows: 1, cols: 0 });
    }
    if let Some(j) = taps.iter().position(|v| !v.is_finite()) {
        return Err(ConvError::NonFiniteKernel { row: 0, col: j });
    }
    Ok(())
}

/// One row of a 1-D correlation along a row, with the engine's SIMD kernels:
///
/// $$ \mathrm{out}\[y\] = \sum_{b=0}^{n-1} \mathrm{taps}\[b\] \cdot \mathrm{src}\[y + b\] $$
///
/// `src` must hold `out.len() + taps.len() − 1` values (the row with its margins).
///
/// # Errors
/// [`ConvError::EmptyKernel`], [`ConvError::NonFiniteKernel`], [`ConvError::BufferLength`].
pub fn filter_row(src: &[f32], taps: &[f32], out: &mut [f32]) -> Result<()> {
    check_taps(taps)?;
    let need = out.len() + taps.len() - 1;
    if src.len() != need {
        return Err(ConvError::BufferLength { rows: 1, cols: need, expected: need, got: src.len() });
    }
    horizontal_1d(src, taps, symmetric(taps), out);
    Ok(())
}

/// One row of a 1-D correlation across the rows of a window, with the engine's SIMD
/// kernels:
///
/// $$ \mathrm{out}\[y\] = \sum_{a=0}^{n-1} \mathrm{taps}\[a\] \cdot \mathrm{rows}_a\[y\] $$
///
/// # Errors
/// [`ConvError::EmptyKernel`], [`ConvError::NonFiniteKernel`],
/// [`ConvError::WindowSize`] if the window does not have `taps.len()` rows, and
/// [`ConvError::BufferLength`] if its rows are shorter than `out`.
pub fn combine_rows(rows: RowsView<'_>, taps: &[f32], out: &mut [f32]) -> Result<()> {
    check_taps(taps)?;
    if rows.len() != taps.len() {
        return Err(ConvError::WindowSize { expected: taps.len(), got: rows.len() });
    }
    if rows.width() < out.len() {
        return Err(ConvError::BufferLength {
            rows: 1,
            cols: out.len(),
            expected: out.len(),
            got: rows.width(),
        });
    }
    vertical_1d(rows, taps, symmetric(taps), &mut crate::OutRow::new(out));
    Ok(())
}
