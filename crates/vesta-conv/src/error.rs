//! The error type of `vesta-conv`.

/// What can go wrong when building images and kernels or filtering.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConvError {
    /// A kernel with no taps.
    #[error("kernel is empty ({rows}x{cols})")]
    EmptyKernel {
        /// Rows asked for.
        rows: usize,
        /// Columns asked for.
        cols: usize,
    },
    /// A kernel with an even number of rows or columns has no centre tap.
    #[error("kernel must have odd rows and columns, got {rows}x{cols}")]
    EvenKernel {
        /// Rows asked for.
        rows: usize,
        /// Columns asked for.
        cols: usize,
    },
    /// A kernel entry is NaN or infinite.
    #[error("kernel entry ({row}, {col}) is not finite")]
    NonFiniteKernel {
        /// Row of the first non-finite entry.
        row: usize,
        /// Column of that entry.
        col: usize,
    },
    /// An image with no pixels.
    #[error("image is empty ({rows}x{cols})")]
    EmptyImage {
        /// Rows of the image.
        rows: usize,
        /// Columns of the image.
        cols: usize,
    },
    /// An image pixel is NaN or infinite (reported by the checks that look for it).
    #[error("pixel ({row}, {col}) is not finite")]
    NonFinitePixel {
        /// Row of the first non-finite pixel.
        row: usize,
        /// Column of that pixel.
        col: usize,
    },
    /// A buffer does not hold `rows · cols` values.
    #[error("buffer holds {got} values, but {rows}x{cols} needs {expected}")]
    BufferLength {
        /// Rows of the image.
        rows: usize,
        /// Columns of the image.
        cols: usize,
        /// `rows · cols`.
        expected: usize,
        /// The buffer's length.
        got: usize,
    },
    /// An output image does not have the shape of the input.
    #[error("output is {got_rows}x{got_cols}, but the input is {rows}x{cols}")]
    ShapeMismatch {
        /// Rows of the input.
        rows: usize,
        /// Columns of the input.
        cols: usize,
        /// Rows of the output.
        got_rows: usize,
        /// Columns of the output.
        got_cols: usize,
    },
    /// A size that would need more memory than this crate will ask for: a kernel side
    /// above [`crate::MAX_KERNEL_SIDE`], a row ring of more than
    /// [`crate::MAX_RING_VALUES`] values, a product of sizes that overflows.
    #[error("{what} of {requested} is larger than the limit {max}")]
    TooLarge {
        /// What was asked for.
        what: &'static str,
        /// Its size (saturated at `usize::MAX` when the product overflows).
        requested: usize,
        /// The limit.
        max: usize,
    },
    /// A kernel (or window) far larger than the image it filters: more than
    /// `max(2·n + 1, 1025)` taps along an axis of `n` pixels (see [`crate::check_kernel_fits`]).
    #[error("a {kernel_rows}x{kernel_cols} kernel is too large for a {rows}x{cols} image")]
    KernelTooLarge {
        /// Rows of the kernel.
        kernel_rows: usize,
        /// Columns of the kernel.
        kernel_cols: usize,
        /// Rows of the image.
        rows: usize,
        /// Columns of the image.
        cols: usize,
    },
    /// A window of rows does not have one row per tap ([`crate::combine_rows`]).
    #[error("the window holds {got} rows, but the taps need {expected}")]
    WindowSize {
        /// The number of taps.
        expected: usize,
        /// The rows in the window.
        got: usize,
    },
    /// A sliding window ([`crate::BorderedRows`]) of no rows.
    #[error("a window must hold at least one row")]
    EmptyWindow,
    /// The value of [`crate::Border::Constant`] is NaN or infinite.
    #[error("border constant {value} is not finite")]
    NonFiniteBorder {
        /// The value given.
        value: f32,
    },
    /// A Gaussian's standard deviation must be finite and positive.
    #[error("gaussian sigma must be finite and positive, got {sigma}")]
    InvalidSigma {
        /// The value given.
        sigma: f64,
    },
    /// A rank-1 tolerance must be finite and non-negative.
    #[error("tolerance must be finite and non-negative, got {tolerance}")]
    InvalidTolerance {
        /// The value given.
        tolerance: f64,
    },
}

/// `Result` with [`ConvError`].
pub type Result<T, E = ConvError> = core::result::Result<T, E>;
