//! Smoothing with the homework's 3x3 kernels (its equation 4) or a Gaussian of any σ.

use crate::Result;
use vesta_conv::{
    Border, Image, ImageView, ImageViewMut, Kernel, Pixel, SeparableKernel, convolve, convolve_into, kernels,
};

/// A smoothing kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Smoothing {
    /// The homework's `[1 2 1; 2 4 2; 1 2 1] / 16` (equation 4).
    Gaussian3,
    /// The homework's `ones(3, 3) / 9` (equation 4).
    Average3,
    /// A sampled Gaussian of standard deviation `sigma` pixels, truncated at
    /// `⌊4σ + ½⌋` (see [`vesta_conv::kernels::gaussian`]), normalised to sum 1.
    Gaussian {
        /// Standard deviation in pixels; must be finite and positive.
        sigma: f64,
    },
}

impl Smoothing {
    /// Radius of the kernel: 1 for the 3x3 kernels, `⌊4σ + ½⌋` for a Gaussian.
    ///
    /// # Errors
    /// [`crate::FeaturesError::Conv`] with `InvalidSigma` for a σ out of range.
    pub fn radius(self) -> Result<usize> {
        match self {
            Smoothing::Gaussian3 | Smoothing::Average3 => Ok(1),
            Smoothing::Gaussian { sigma } => Ok(kernels::gaussian_radius(sigma)?),
        }
    }
}

/// The filter a smoothing applies: the homework's 3x3 matrices as they are (one 2-D
/// pass of 9 taps beats two 1-D passes at this size), a Gaussian as two 1-D passes.
enum Taps {
    Full(Kernel),
    Separable(SeparableKernel),
}

fn taps(smoothing: Smoothing) -> Result<Taps> {
    Ok(match smoothing {
        Smoothing::Gaussian3 => Taps::Full(kernels::gaussian3()),
        Smoothing::Average3 => Taps::Full(kernels::average3()),
        Smoothing::Gaussian { sigma } => Taps::Separable(kernels::gaussian(sigma)?),
    })
}

/// Smooths `image`: a true convolution (homework equation 3) with the chosen kernel,
/// outside pixels read by `border`.
///
/// ```
/// use vesta_features::{Border, Image};
/// use vesta_features::{smooth, Smoothing};
/// // a flat image stays flat (the kernels sum to 1)
/// let flat = Image::filled(6, 6, 0.3);
/// let out = smooth(&flat, Smoothing::Gaussian3, Border::Replicate).unwrap();
/// assert!(out.data().iter().all(|&v| (v - 0.3).abs() < 1e-7));
/// ```
///
/// # Errors
/// The filtering errors as [`crate::FeaturesError::Conv`]: an invalid σ, an empty
/// image, a non-finite border constant.
pub fn smooth<'a, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    smoothing: Smoothing,
    border: Border,
) -> Result<Image> {
    Ok(match taps(smoothing)? {
        Taps::Full(k) => convolve(image, &k, border)?,
        Taps::Separable(k) => convolve(image, &k, border)?,
    })
}

/// [`smooth`] into a caller's buffer of the input's shape.
///
/// # Errors
/// As [`smooth`], and a shape mismatch of `out`.
pub fn smooth_into<'a, 'b, P: Pixel>(
    image: impl Into<ImageView<'a, P>>,
    smoothing: Smoothing,
    border: Border,
    out: impl Into<ImageViewMut<'b>>,
) -> Result<()> {
    match taps(smoothing)? {
        Taps::Full(k) => convolve_into(image, &k, border, out)?,
        Taps::Separable(k) => convolve_into(image, &k, border, out)?,
    }
    Ok(())
}
