//! The error type of `vesta-estimate`.

use vesta_linalg::LinalgError;

/// What can go wrong when building, transforming or conditioning Gaussians.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EstimateError {
    /// A matrix or vector argument is unusable: operands that disagree in size
    /// ([`LinalgError::DimensionMismatch`]), a covariance that is not positive definite
    /// (naming the failing pivot), not symmetric, not square, or not finite. Each names
    /// the argument at fault (`"Σxx"`, `"H"`, `"measurement y"`).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// A covariance has a clearly negative eigenvalue.
    #[error("{what} is not positive semi-definite: smallest eigenvalue {min_eigenvalue:e}")]
    NotPositiveSemiDefinite {
        /// Which covariance (`"covariance"`, or the caller's name for it, as `"Σw"`).
        what: &'static str,
        /// The smallest eigenvalue found.
        min_eigenvalue: f64,
    },
    /// The density (or Mahalanobis distance) of a Gaussian with a singular covariance
    /// does not exist.
    #[error("{what} is singular: no density")]
    Singular {
        /// Which Gaussian (`"covariance"`, `"prior"`).
        what: &'static str,
    },
    /// A diagonal entry of a covariance, a variance, is negative.
    #[error("{what} entry ({index}, {index}) is a variance and is negative: {value:e}")]
    NegativeVariance {
        /// Which covariance (`"R"`, `"covariance"`, `"Σv"`).
        what: &'static str,
        /// The index of the diagonal entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The eigendecomposition of a (symmetric, finite) covariance did not converge.
    #[error("the eigendecomposition of {what} did not converge")]
    Decomposition {
        /// Which covariance.
        what: &'static str,
    },
    /// A marginal asked for a component that does not exist, or twice.
    #[error("invalid component index {index} for a {dim}-dimensional Gaussian (or repeated)")]
    InvalidIndex {
        /// The index given.
        index: usize,
        /// The dimension.
        dim: usize,
    },
    /// An estimate from no data.
    #[error("no measurements")]
    Empty,
}

impl EstimateError {
    /// The same error, naming the argument `what` (as [`LinalgError::named`] does).
    #[must_use]
    pub fn named(self, name: &'static str) -> Self {
        match self {
            Self::Linalg(e) => Self::Linalg(e.named(name)),
            Self::NotPositiveSemiDefinite { min_eigenvalue, .. } => {
                Self::NotPositiveSemiDefinite { what: name, min_eigenvalue }
            }
            Self::Singular { .. } => Self::Singular { what: name },
            Self::Decomposition { .. } => Self::Decomposition { what: name },
            Self::NegativeVariance { index, value, .. } => {
                Self::NegativeVariance { what: name, index, value }
            }
            other => other,
        }
    }
}

/// `Result` with [`EstimateError`].
pub type Result<T, E = EstimateError> = core::result::Result<T, E>;

pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    Ok(vesta_linalg::check_dim(what, expected, got)?)
}
