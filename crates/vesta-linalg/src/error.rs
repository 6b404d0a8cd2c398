//! The error type of `vesta-linalg`.

/// What can go wrong in a `vesta-linalg` routine.
///
/// Every variant carries the data needed to find the offending entry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinalgError {
    /// A matrix that must be square is not.
    #[error("matrix must be square, got {rows}x{cols}")]
    NotSquare {
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
    },
    /// An entry is NaN or infinite.
    #[error("entry ({row}, {col}) is not finite")]
    NonFinite {
        /// Row of the first non-finite entry (row-major scan).
        row: usize,
        /// Column of that entry.
        col: usize,
    },
    /// A matrix that must be symmetric is not, within the stated tolerance.
    #[error(
        "matrix is not symmetric: |a[{row},{col}] - a[{col},{row}]| = {asymmetry:e} exceeds {tolerance:e}"
    )]
    NotSymmetric {
        /// Row of the worst asymmetric pair.
        row: usize,
        /// Column of the worst asymmetric pair.
        col: usize,
        /// The absolute difference found.
        asymmetry: f64,
        /// The tolerance it was held against.
        tolerance: f64,
    },
    /// The Cholesky factorisation met a pivot that is not strictly positive:
    /// the leading `index + 1` by `index + 1` block is not positive definite.
    #[error("matrix is not positive definite: pivot {index} is not positive")]
    NotPositiveDefinite {
        /// Zero-based index of the failing pivot.
        index: usize,
    },
    /// Two operands disagree in shape.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which operand is wrong.
        what: &'static str,
        /// The size the routine needed.
        expected: usize,
        /// The size it got.
        got: usize,
    },
    /// Not enough samples for the requested statistic.
    #[error("too few samples: need at least {needed}, got {got}")]
    TooFewSamples {
        /// Minimum number of samples.
        needed: usize,
        /// Number given.
        got: usize,
    },
}

/// `Result` with [`LinalgError`].
pub type Result<T, E = LinalgError> = core::result::Result<T, E>;
