//! Problem 1 of the homework as a library: smooth a photograph, take its gradient, find
//! its corners. Built on [`vesta_conv`], with one border rule honoured all the way through.
//!
//! - [`smooth`] with the homework's 3x3 Gaussian and averaging kernels (its equation 4)
//!   or a Gaussian of any σ.
//! - [`gradients`] `∇h = G_h * I`, `∇v = G_v * I` (equation 5) as true convolutions, and
//!   [`gradient_magnitude`] (equation 6) and [`gradient_orientation`] in one fused pass.
//! - [`structure_tensor`], [`harris_response`], [`shi_tomasi_response`] in one fused pass.
//! - [`select_corners`] and [`detect_corners`]: OpenCV's `goodFeaturesToTrack` selection
//!   (non-maximum suppression, quality level, minimum distance, maximum count) with
//!   sub-pixel refinement ([`refine_corners`]).
//! - [`edge_points`] and [`Corner::to_point`]: image results as points for `vesta-ransac`.
//! - Beyond the homework, [`track_features`]: pyramidal Lucas–Kanade (Bouguet's
//!   algorithm, as OpenCV's `calcOpticalFlowPyrLK`) over [`Pyramid`]s, the corners of
//!   [`detect_corners`] tracked into the next image, each with a [`TrackStatus`].
//! - `par` (feature `rayon`): gradients, responses and corner detection on all of
//!   rayon's threads, bit for bit the single-threaded results.
//!
//! # Why the smoothing kernels sum to 1 (the homework's Problem 1, Q2)
//! Smoothing should remove noise, not change brightness. A kernel that sums to `s` maps
//! a flat image of intensity `c` to `s·c` (away from the border), so only `s = 1` keeps
//! flat regions, and the mean brightness of any image, where they were. (A sum above 1
//! would brighten and eventually saturate the image; below 1, darken it.)
//!
//! # Why weigh the centre most
//! A pixel's nearest neighbours are the best evidence of its true value: farther pixels
//! are more likely to lie across an edge, on another surface. The averaging kernel trusts
//! all nine pixels alike and so mixes the two sides of an edge as much as it mixes noise;
//! the Gaussian lets the weights fall off with distance, which for a comparable
//! reduction of noise blurs edges less. (The Gaussian is also the only kernel that is
//! both separable and rotation-invariant, and it has no ringing.) Both claims are
//! checked numerically by the tests of this crate.
//!
//! # Conventions
//! Images are addressed `(row, col)`, as in every vesta crate; the homework's `I(x, y)`
//! has `x` the row. Corners are `Corner { row, col }`; as geometry
//! ([`Corner::to_point`], [`edge_points`]) a pixel is the point `DVec2 { x: col, y: row }`,
//! OpenCV's `(x, y)`. The table in `vesta_conv`'s crate docs has the whole mapping.
//!
//! ```
//! use vesta_features::{smooth, Border, Image, Smoothing};
//! // a flat image stays flat under both kernels, away from the border and, with a
//! // replicating border, everywhere
//! let flat = Image::filled(8, 8, 0.5);
//! for s in [Smoothing::Gaussian3, Smoothing::Average3] {
//!     let out = smooth(&flat, s, Border::Replicate).unwrap();
//!     assert!(out.data().iter().all(|&v| (v - 0.5).abs() < 1e-6));
//! }
//! ```

mod corners;
mod error;
mod gradient;
/// Gradients, Harris and Shi–Tomasi responses and corner detection on all of rayon's
/// threads (feature `rayon`). The image's rows are split into bands and each band runs
/// the single-threaded code (each output row depends only on input rows around it), so
/// the results are **bitwise identical** to the functions of the crate root, whatever the
/// number of threads; `tests/par.rs` checks it on random images under every border.
#[cfg(feature = "rayon")]
pub mod par {
    pub use crate::corners::par::detect_corners;
    pub use crate::gradient::par::{
        gradient_magnitude, gradient_magnitude_into, gradient_orientation, gradient_orientation_into,
        gradients, gradients_into,
    };
    pub use crate::harris::par::{
        harris_response, harris_response_into, shi_tomasi_response, shi_tomasi_response_into,
    };
}
mod harris;
mod points;
mod smooth;
mod track;

pub use corners::{
    Corner, CornerParams, Refinement, Selection, detect_corners, refine_corners, select_corners,
};
pub use error::{FeaturesError, Result};
pub use gradient::{
    Gradients, gradient_magnitude, gradient_magnitude_into, gradient_orientation, gradient_orientation_into,
    gradients, gradients_into,
};
pub use harris::{
    HarrisParams, StructureTensor, Window, harris_response, harris_response_into, shi_tomasi_response,
    shi_tomasi_response_into, structure_tensor, structure_tensor_into,
};
pub use points::{EdgeThreshold, edge_points};
pub use smooth::{Smoothing, smooth, smooth_into};
pub use track::{Track, TrackParams, TrackStatus, track_features};

// What the public signatures use, so that this crate is the only dependency a user needs.
pub use glam;
pub use vesta_conv;
pub use vesta_conv::{Border, ConvError, Image, ImageView, ImageViewMut, Pyramid, image, simd};

#[cfg(test)]
mod tests;
