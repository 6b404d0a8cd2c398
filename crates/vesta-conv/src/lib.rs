//! Grey `f32` images, odd-sized kernels, border rules, and exact 2-D convolution and
//! correlation: the filtering layer of vesta (the homework's Problem 1, Q1).
//!
//! # Conventions
//! - A pixel is `(x, y)` with `x` the **row** and `y` the **column**, as in the
//!   homework; images are row-major `f32` ([`Image`], [`ImageView`], [`ImageViewMut`]).
//! - [`convolve`] is a true convolution, the homework's equation (3):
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
//! run time (AVX-512, AVX2, SSE4.1, NEON, scalar). Each output pixel is summed in one
//! fixed order on every path, with fused multiply-adds (`f32::mul_add`, exactly rounded
//! on every platform), so results are bitwise identical across SIMD levels and, with the
//! `rayon` feature (`vesta_conv::par`), across thread counts. (On x86-64 CPUs without
//! FMA, from before 2013, the fused operation is emulated and filtering is much slower.)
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
mod engine;
mod error;
mod filter;
mod image;
mod kernel;
pub mod kernels;
#[cfg(feature = "rayon")]
pub mod par;
mod rows;

pub use border::Border;
pub use error::{ConvError, Result};
pub use filter::{Filter, convolve, convolve_into, correlate, correlate_into};
pub use image::{Gray16Image, Gray32FImage, Image, ImageView, ImageViewMut};
pub use kernel::{Kernel, SEPARABLE_TOL, SeparableKernel};
pub use rows::{BorderedRows, RowRing, RowsView, combine_rows, filter_row};

#[cfg(test)]
mod tests;
