//! Grey `f32` images, odd-sized kernels, border rules, and exact 2-D convolution and
//! correlation: the filtering layer of vesta (the homework's Problem 1, Q1).
//!
//! # Conventions
//! One coordinate convention holds in every vesta crate:
//!
//! | where | a position is | so the pixel at row `r`, column `c` is |
//! |---|---|---|
//! | vesta images, kernels, corners (`Image::get`, `img[(row, col)]`, `Corner { row, col }`) | `(row, col)`: `row` down from 0 at the top, `col` right from 0 at the left, pixel centres at integers | `(r, c)` |
//! | the homework's `I(x, y)` and `F(i, j)` | `x` (and `i`) the row, `y` (and `j`) the column | `I(r, c)` |
//! | geometry (`glam` points, from `vesta_features::Corner::to_point` and `edge_points`) | `DVec2 { x: col, y: row }`: `x` right, `y` down | `(c, r)` |
//! | OpenCV (`cv::Point`, `cols × rows`) and the `image` crate (`get_pixel(x, y)`, `width × height`) | `x` the column, `y` the row | `(c, r)` |
//!
//! So the homework's `(x, y)` is our `(row, col)`, and OpenCV's `(x, y)` is our point
//! `(x, y)`. Images are row-major `f32` ([`Image`], [`ImageView`], [`ImageViewMut`]); the
//! filters also read 8-bit views (`ImageView<'_, u8>`, or an `image::GrayImage` directly),
//! each pixel as `v / 255` as its row streams in ([`Pixel`]), with the bits of converting
//! first with [`Image::from_luma8`]. Allocating calls store each output pixel once, into
//! memory never zero-filled first ([`ImageBuilder`]), and cost about what their `_into`
//! twins cost in a loop on one thread: a dropped image leaves its buffer to the next
//! allocating call on its thread ([`Image`], "Memory"), so that the loop does not fault
//! fresh memory in each time round.
//! - [`convolve`] is a true convolution, the homework's equation (3) (with `x` the row
//!   and `y` the column):
//!   $$ (F * I)(x, y) = \sum_{i=-M}^{M} \sum_{j=-N}^{N} F(i, j)\, I(x - i,\, y - j), $$
//!   the kernel flipped. [`correlate`] is the same sum with `I(x + i, y + j)`: what
//!   `cv2.filter2D` computes.
//! - Outside the image, `I` is read by a [`Border`] rule; the default, [`Border::Zero`],
//!   is the homework's zero padding.
//! - [`Kernel`]s have odd sizes, any size; a rank-1 kernel factors into a
//!   [`SeparableKernel`] ([`Kernel::separate`]) and runs as two 1-D passes.
//!
//! # Speed and reproducibility
//! Rows stream through a ring of border-padded lines, so the input is read once and the
//! output written once; row kernels are compiled for several SIMD levels and chosen at
//! run time ([`simd`]: x86-64-v4 with AVX-512, v3 with AVX2 and FMA, v2, and the
//! baseline; [`simd::set_max_simd_level`] or `VESTA_SIMD` pins one). Each output pixel is summed in one
//! fixed order on every path, with fused multiply-adds (`f32::mul_add`, exactly rounded
//! on every platform), so results are bitwise identical across SIMD levels and, with the
//! `rayon` feature (`vesta_conv::par`), across thread counts. (On x86-64 CPUs without
//! FMA, from before 2013, the fused operation is emulated and filtering is much slower.)
//!
//! # Pixel values
//! Pixels are `f32` and the filters are linear: a NaN or infinite pixel reaches exactly
//! the outputs whose kernel covers it, as in OpenCV (check an image with
//! [`Image::check_finite`] when that matters). Finite pixels of magnitude beyond about
//! `1.7·10³⁸` (half of `f32::MAX`) can overflow to `±∞`: symmetric kernels add mirrored
//! pixel pairs before weighting them. Any photometric range (`[0, 1]`, `[0, 65535]`) is
//! far inside these limits.
//!
//! # Errors and panics
//! Every filter returns a typed [`ConvError`] for input it cannot serve: empty images, bad
//! border constants, kernels far larger than the image ([`check_kernel_fits`]), sizes
//! beyond [`MAX_KERNEL_SIDE`] or [`MAX_RING_VALUES`]. What panics is what panics in the
//! standard library too, programmer errors documented under `# Panics` on each item:
//! indexing a pixel, a row, a kernel tap or a window row out of range
//! (`img[(row, col)]`, [`Image::row`], [`Kernel::at`], [`RowsView::row`]),
//! [`Border::map_index`] on an axis of no pixels, converting to an `image` buffer an image
//! with more than `u32::MAX` rows or columns, and asking for an image larger than memory
//! ([`Image::zeros`], [`Image::filled`], [`Image::from_fn`] allocate as `vec!` does; build
//! from a buffer with [`Image::new`] to check the size first).
//!
//! # Example
//! ```
//! use vesta_conv::{convolve, kernels, Border, Image};
//! // a single bright pixel: a convolution lays the kernel down around it, as its matrix
//! // is written (a correlation would lay it down rotated by 180°)
//! let mut img = Image::zeros(5, 5);
//! img[(2, 2)] = 16.0;
//! let out = convolve(&img, &kernels::gaussian3(), Border::Zero).unwrap();
//! assert_eq!(out[(2, 2)], 4.0);
//! assert_eq!(out[(1, 2)], 2.0);
//! assert_eq!(out[(1, 1)], 1.0);
//! assert_eq!(out[(0, 0)], 0.0);
//! ```

mod border;
mod cache;
mod engine;
mod error;
mod filter;
mod images;
mod kernel;
pub mod kernels;
mod out;
#[cfg(feature = "rayon")]
pub mod par;
mod pyramid;
mod ring;
mod rows;

/// The `image` crate, re-exported: [`Image::from_luma8`] and friends take its buffers,
/// so this crate is the only dependency a user needs.
pub use ::image;
/// Which SIMD level the row kernels run on, and [`simd::set_max_simd_level`] to pin it.
pub use vesta_linalg::simd;

pub use border::Border;
pub use error::{ConvError, Result};
pub use filter::{Filter, convolve, convolve_into, correlate, correlate_into};
pub use images::{Gray16Image, Gray32FImage, Image, ImageView, ImageViewMut, Pixel};
pub use images::{MAX_KERNEL_SIDE, check_kernel_fits};
pub use kernel::{Kernel, SEPARABLE_TOL, SeparableKernel};
pub use out::{Band, ImageBuilder, OutRow, PushRow};
pub use pyramid::{MAX_PYRAMID_LEVELS, Pyramid, pyr_down, pyr_down_size, sample_bilinear};
pub use ring::{MAX_RING_VALUES, ROW_CHUNK, RowRing, RowsView};
pub use rows::{BorderedRows, combine_rows, filter_row};

#[cfg(test)]
mod tests;
