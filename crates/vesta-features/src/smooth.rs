//! Smoothing with the homework's 3x3 kernels (its equation 4) or a Gaussian of any σ.

use crate::{FeaturesError, Result};
use vesta_conv::{Border, Image, ImageView, ImageViewMut, SeparableKernel, convolve, convolve_into, kernels};

/// A smoothing kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Smoothing {
    /// The homework's `[1 2 1; 2 4 2; 1 2 1] / 16` (equation 4), as two passes `[1 2 1]/4`.
    Gaussian3,
    /// The homework's `ones(3, 3) / 9` (equation 4), as two passes `[1 1 1]/3`.
    Average3,
    /// A sampled Gaussian of standard deviation `sigma` pixels, truncated at
    /// `⌊4σ + ½⌋` (see [`vesta_conv::kernels::gaussian`]), normalised to sum 1.
    Gaussian {
        /// Standard deviation in pixels; must be finite and positive.
        sigma: f64,
    },
}

impl Smoothing {
    /// The separable kernel this smoothing applies.
    ///
    /// # Errors
    /// [`FeaturesError::InvalidSigma`] for a σ that is not finite and positive.
    pub fn kernel(self) -> Result<SeparableKernel> {
        Ok(match self {
            // [1 2 1]/4 ⊗ [1 2 1]/4 is exactly the homework's matrix (all products are
            // dyadic), so the two passes compute the same smoothing
            Smoothing::Gaussian3 => SeparableKernel::symmetric(vec![0.25, 0.5, 0.25])?,
            Smoothing::Average3 => kernels::box_filter(3)?,
            Smoothing::Gaussian { sigma } => {
                if !(sigma.is_finite() && sigma > 0.0) {
                    return Err(FeaturesError::InvalidSigma { sigma });
                }
                kernels::gaussian(sigma)?
            }
        })
    }
}

/// Smooths `image`: a true convolution (homework equation 3) with the chosen kernel,
/// outside pixels read by `border`.
///
/// ```
/// use vesta_conv::{Border, Image};
/// use vesta_features::{smooth, Smoothing};
/// // a flat image stays flat (the kernels sum to 1)
/// let flat = Image::filled(6, 6, 0.3);
/// let out = smooth(&flat, Smoothing::Gaussian3, Border::Replicate).unwrap();
/// assert!(out.data().iter().all(|&v| (v - 0.3).abs() < 1e-7));
/// ```
///
/// # Errors
/// [`FeaturesError::InvalidSigma`], and the filtering errors (empty image, non-finite
/// border constant) as [`FeaturesError::Conv`].
pub fn smooth<'a>(image: impl Into<ImageView<'a>>, smoothing: Smoothing, border: Border) -> Result<Image> {
    Ok(convolve(image, &smoothing.kernel()?, border)?)
}

/// [`smooth`] into a caller's buffer of the input's shape.
///
/// # Errors
/// As [`smooth`], and a shape mismatch of `out`.
pub fn smooth_into<'a, 'b>(
    image: impl Into<ImageView<'a>>,
    smoothing: Smoothing,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    Ok(convolve_into(image, &smoothing.kernel()?, border, out)?)
}
