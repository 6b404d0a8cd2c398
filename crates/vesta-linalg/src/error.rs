//! The error type of `vesta-linalg`, shared by every vesta crate that takes matrices.

/// What can go wrong in a `vesta-linalg` routine.
///
/// Every variant names the argument at fault (`what`: `"Σw"`, `"H"`, `"measurement y"`,
/// …) and carries the data needed to find the offending entry. Routines of this crate
/// name their own arguments generically (`"matrix"`); callers that know better rename
/// them with [`LinalgError::named`] or [`Named::named`]. [`LinalgError::DimensionMismatch`]
/// is the one shape error of the workspace: `vesta-estimate` and `vesta-kalman` report
/// their size mismatches with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinalgError {
    /// A matrix that must be square is not.
    #[error("{what} must be square, got {rows}x{cols}")]
    NotSquare {
        /// Which argument.
        what: &'static str,
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
    },
    /// An entry is NaN or infinite.
    #[error("{what} entry ({row}, {col}) is not finite")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Row of the first non-finite entry (row-major scan); for a column vector, the
        /// entry's index.
        row: usize,
        /// Column of that entry (0 for a column vector).
        col: usize,
    },
    /// A matrix that must be symmetric is not, within the stated tolerance.
    #[error(
        "{what} is not symmetric: |a[{row},{col}] - a[{col},{row}]| = {asymmetry:e} exceeds {tolerance:e}"
    )]
    NotSymmetric {
        /// Which argument.
        what: &'static str,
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
    #[error("{what} is not positive definite: pivot {index} is not positive")]
    NotPositiveDefinite {
        /// Which argument.
        what: &'static str,
        /// Zero-based index of the failing pivot.
        index: usize,
    },
    /// Two operands disagree in shape.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which operand is wrong, and along which axis (`"columns of H"`).
        what: &'static str,
        /// The size the routine needed.
        expected: usize,
        /// The size it got.
        got: usize,
    },
    /// A tolerance that is negative or not finite.
    #[error("tolerance must be finite and non-negative, got {value}")]
    InvalidTolerance {
        /// The value given.
        value: f64,
    },
    /// A result that overflowed to infinity from finite input (say the covariance of
    /// samples near `f64::MAX`).
    #[error("{what} overflowed")]
    Overflow {
        /// Which result.
        what: &'static str,
    },
    /// Not enough samples for the requested statistic.
    #[error("too few samples in {what}: need at least {needed}, got {got}")]
    TooFewSamples {
        /// Which argument.
        what: &'static str,
        /// Minimum number of samples.
        needed: usize,
        /// Number given.
        got: usize,
    },
}

impl LinalgError {
    /// The same error, naming the argument `what` (for a dimension mismatch, the
    /// operand and axis: `"columns of H"`).
    ///
    /// ```
    /// use vesta_linalg::{faer::mat, check_finite, LinalgError};
    /// let e = check_finite(mat![[1.0, f64::NAN]].as_ref()).unwrap_err().named("Σw");
    /// assert_eq!(e, LinalgError::NonFinite { what: "Σw", row: 0, col: 1 });
    /// assert_eq!(e.to_string(), "Σw entry (0, 1) is not finite");
    /// ```
    #[must_use]
    pub fn named(mut self, name: &'static str) -> Self {
        match &mut self {
            Self::NotSquare { what, .. }
            | Self::NonFinite { what, .. }
            | Self::NotSymmetric { what, .. }
            | Self::NotPositiveDefinite { what, .. }
            | Self::TooFewSamples { what, .. }
            | Self::DimensionMismatch { what, .. }
            | Self::Overflow { what } => *what = name,
            Self::InvalidTolerance { .. } => {}
        }
        self
    }
}

/// [`LinalgError::named`] on a `Result`: `check_finite(h)?` reports "matrix", while
/// `check_finite(h).named("H")?` reports "H".
pub trait Named<T> {
    /// Renames the argument of the error, if any.
    ///
    /// # Errors
    /// The error of `self`, renamed.
    fn named(self, what: &'static str) -> Result<T>;
}

impl<T> Named<T> for Result<T> {
    fn named(self, what: &'static str) -> Result<T> {
        self.map_err(|e| e.named(what))
    }
}

/// `Result` with [`LinalgError`].
pub type Result<T, E = LinalgError> = core::result::Result<T, E>;
