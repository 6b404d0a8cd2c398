//! The error type of `vesta-features`.

use vesta_conv::ConvError;

/// What can go wrong when smoothing, differentiating or detecting corners.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FeaturesError {
    /// An error of the filtering layer: an empty image, a bad border constant, or a
    /// Gaussian σ out of range (`ConvError::InvalidSigma`: σ is validated in one place,
    /// `vesta_conv::kernels::gaussian`, for smoothing and Harris windows alike).
    #[error(transparent)]
    Conv(#[from] ConvError),
    /// A window must have at least one pixel and an odd side.
    #[error("window side must be odd and at least 1, got {side}")]
    InvalidWindow {
        /// The side given.
        side: usize,
    },
    /// Harris' `k` must lie in `(0, 0.25)`: at 0.25 and beyond even an ideal corner
    /// (`λ₁ = λ₂`) scores `det − k·trace² ≤ 0`.
    #[error("harris k must be in (0, 0.25), got {k}")]
    InvalidK {
        /// The value given.
        k: f64,
    },
    /// Two images that must have one shape do not.
    #[error("{what} is {got_rows}x{got_cols}, but the image is {rows}x{cols}")]
    ShapeMismatch {
        /// Which argument (`"response"`).
        what: &'static str,
        /// Rows of the image.
        rows: usize,
        /// Columns of the image.
        cols: usize,
        /// Rows of the argument.
        got_rows: usize,
        /// Columns of the argument.
        got_cols: usize,
    },
    /// A corner response that is NaN or infinite. From [`crate::harris_response`] on a
    /// finite image this means the intensities were too large: the response grows as the
    /// fourth power of the contrast and overflows `f32` near a contrast of `1e9`; scale
    /// the image to a photometric range (`[0, 1]` or `[0, 255]`) first.
    #[error("the corner response at ({row}, {col}) is not finite (the image's contrast too large for f32?)")]
    NonFiniteResponse {
        /// Row of the first such pixel (row-major scan).
        row: usize,
        /// Its column.
        col: usize,
    },
    /// A parameter outside its documented range.
    #[error("parameter `{name}` must be {expected}, got {value}")]
    InvalidParameter {
        /// The field name.
        name: &'static str,
        /// The range it must lie in, in words.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
}

/// `Result` with [`FeaturesError`].
pub type Result<T, E = FeaturesError> = core::result::Result<T, E>;
