//! The kernels of the homework (its equations 4 and 5) and the usual families.
//!
//! | function | kernel | sum | separable as |
//! |---|---|---|---|
//! | [`gaussian3`] | `[1 2 1; 2 4 2; 1 2 1] / 16` (eq. 4) | 1 | `[1 2 1]ᵀ/4 · [1 2 1]/4` |
//! | [`average3`] | `ones(3, 3) / 9` (eq. 4) | 1 | `[1 1 1]ᵀ/3 · [1 1 1]/3` |
//! | [`sobel_h`] | `G_h = [−1 0 1; −2 0 2; −1 0 1]` (eq. 5) | 0 | `[1 2 1]ᵀ · [−1 0 1]` |
//! | [`sobel_v`] | `G_v = [−1 −2 −1; 0 0 0; 1 2 1]` (eq. 5) | 0 | `[−1 0 1]ᵀ · [1 2 1]` |
//! | [`gaussian`] | sampled `exp(−(i² + j²) / 2σ²)`, radius `⌊4σ + ½⌋`, normalised | 1 | a [`SeparableKernel`] |
//! | [`box_filter`] | `ones(n, n) / n²` | 1 | a [`SeparableKernel`] |
//!
//! The fixed 3x3 kernels are returned as the [`Kernel`] matrices the homework writes;
//! call [`Kernel::separate`] for their factors. The families are returned separable.

use crate::{ConvError, Kernel, MAX_KERNEL_SIDE, Result, SeparableKernel};

fn k3(m: [[f32; 3]; 3]) -> Kernel {
    Kernel::from_rows(m).expect("a finite 3x3 literal is a valid kernel")
}

/// The homework's 3x3 Gaussian smoothing kernel (equation 4),
///
/// $$ F_{Gauss} = \frac1{16} \begin{bmatrix} 1 & 2 & 1 \\ 2 & 4 & 2 \\ 1 & 2 & 1 \end{bmatrix} $$
///
/// ```
/// let k = vesta_conv::kernels::gaussian3();
/// assert_eq!(k.sum(), 1.0);
/// assert_eq!(k.at(0, 0), 0.25);
/// ```
pub fn gaussian3() -> Kernel {
    k3([[1.0, 2.0, 1.0], [2.0, 4.0, 2.0], [1.0, 2.0, 1.0]].map(|r| r.map(|v| v / 16.0)))
}

/// The homework's 3x3 averaging kernel (equation 4), `ones(3, 3) / 9`.
///
/// ```
/// let k = vesta_conv::kernels::average3();
/// assert!((k.sum() - 1.0).abs() < 1e-6);
/// ```
pub fn average3() -> Kernel {
    k3([[1.0 / 9.0; 3]; 3])
}

/// The homework's horizontal Sobel kernel (equation 5),
///
/// $$ G_h = \begin{bmatrix} -1 & 0 & 1 \\ -2 & 0 & 2 \\ -1 & 0 & 1 \end{bmatrix} $$
///
/// As a true convolution, `(G_h * I)(x, y) = Σ_ij G_h(i, j) I(x − i, y − j)` weighs the
/// column `y − 1` by `+1, +2, +1` and the column `y + 1` by `−1, −2, −1`: it is
/// **positive where the intensity decreases** along `y` (to the right). `cv2.Sobel(dx=1)`
/// correlates, and returns its negative.
///
/// ```
/// use vesta_conv::{convolve, kernels, Border, Image};
/// // intensity rising to the right: I(x, y) = y
/// let ramp = Image::from_fn(5, 5, |_, y| y as f32);
/// let g = convolve(&ramp, &kernels::sobel_h(), Border::Replicate).unwrap();
/// assert_eq!(g[(2, 2)], -8.0);
/// ```
pub fn sobel_h() -> Kernel {
    k3([[-1.0, 0.0, 1.0], [-2.0, 0.0, 2.0], [-1.0, 0.0, 1.0]])
}

/// The homework's vertical Sobel kernel (equation 5),
///
/// $$ G_v = \begin{bmatrix} -1 & -2 & -1 \\ 0 & 0 & 0 \\ 1 & 2 & 1 \end{bmatrix} $$
///
/// As a true convolution it is positive where the intensity decreases along `x`
/// (downwards); see [`sobel_h`].
pub fn sobel_v() -> Kernel {
    k3([[-1.0, -2.0, -1.0], [0.0, 0.0, 0.0], [1.0, 2.0, 1.0]])
}

/// The truncation radius of [`gaussian`]: `⌊4σ + ½⌋` taps on each side of the centre,
/// as `scipy.ndimage.gaussian_filter` (`truncate = 4.0`) and as `cv2.GaussianBlur` for
/// `f32` images (kernel size `round(8σ + 1) | 1`). For σ = 2 that is 8, 17 taps; the tails
/// beyond hold less than `6·10⁻⁵` of the mass.
pub fn gaussian_radius(sigma: f64) -> Result<usize> {
    check_sigma(sigma)?;
    Ok((4.0 * sigma + 0.5).floor() as usize)
}

fn check_sigma(sigma: f64) -> Result<()> {
    // beyond 1e6 the kernel would not fit in memory; a typed error beats an abort
    if sigma.is_finite() && sigma > 0.0 && sigma <= 1e6 {
        Ok(())
    } else {
        Err(ConvError::InvalidSigma { sigma })
    }
}

/// The 1-D sampled Gaussian of standard deviation `sigma` over `[−radius, radius]`,
/// normalised to sum 1 (in `f64`, then rounded to `f32`):
///
/// $$ g(k) = \frac{e^{-k^2 / 2\sigma^2}}{\sum_{l=-R}^{R} e^{-l^2 / 2\sigma^2}} $$
///
/// # Errors
/// [`ConvError::InvalidSigma`] unless `0 < sigma ≤ 10⁶`.
pub fn gaussian_1d(sigma: f64, radius: usize) -> Result<Vec<f32>> {
    check_sigma(sigma)?;
    if radius > MAX_KERNEL_SIDE / 2 {
        return Err(ConvError::TooLarge {
            what: "gaussian radius",
            requested: radius,
            max: MAX_KERNEL_SIDE / 2,
        });
    }
    let r = radius as f64;
    // (k/σ)² rather than k²/σ²: for a tiny σ, σ² underflows to 0 and 0/0 would be NaN
    let raw: Vec<f64> = (0..=2 * radius)
        .map(|k| {
            let z = (k as f64 - r) / sigma;
            (-0.5 * z * z).exp()
        })
        .collect();
    let total: f64 = raw.iter().sum();
    Ok(raw.iter().map(|v| (v / total) as f32).collect())
}

/// The Gaussian smoothing kernel of standard deviation `sigma` (pixels), separable as
/// `g ⊗ g` with `g` = [`gaussian_1d`]`(sigma, `[`gaussian_radius`]`(sigma))`.
///
/// ```
/// let g = vesta_conv::kernels::gaussian(2.0).unwrap();
/// assert_eq!(g.rows(), 17);
/// let s: f32 = g.row().iter().sum();
/// assert!((s - 1.0).abs() < 1e-6);
/// ```
///
/// # Errors
/// [`ConvError::InvalidSigma`] unless `0 < sigma ≤ 10⁶`.
pub fn gaussian(sigma: f64) -> Result<SeparableKernel> {
    gaussian_with_radius(sigma, gaussian_radius(sigma)?)
}

/// [`gaussian`] with a chosen truncation radius (`2·radius + 1` taps per axis).
///
/// # Errors
/// [`ConvError::InvalidSigma`] unless `0 < sigma ≤ 10⁶`.
pub fn gaussian_with_radius(sigma: f64, radius: usize) -> Result<SeparableKernel> {
    SeparableKernel::symmetric(gaussian_1d(sigma, radius)?)
}

/// The `n × n` box (moving-average) kernel `ones(n, n) / n²`, as two factors `1/n`.
/// (Named `box_filter` because `box` is a reserved word in Rust.)
///
/// # Errors
/// [`ConvError::EmptyKernel`] for `n = 0`, [`ConvError::EvenKernel`] for even `n`.
pub fn box_filter(n: usize) -> Result<SeparableKernel> {
    if n > MAX_KERNEL_SIDE {
        return Err(ConvError::TooLarge { what: "box side", requested: n, max: MAX_KERNEL_SIDE });
    }
    SeparableKernel::symmetric(vec![1.0 / n as f32; n])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn homework_kernels() {
        assert_eq!(
            gaussian3().data().iter().map(|v| v * 16.0).collect::<Vec<_>>(),
            [1., 2., 1., 2., 4., 2., 1., 2., 1.]
        );
        assert_eq!(sobel_h().sum(), 0.0);
        assert_eq!(sobel_v().sum(), 0.0);
        // G_v is G_h transposed
        for i in -1..=1 {
            for j in -1..=1 {
                assert_eq!(sobel_v().at(i, j), sobel_h().at(j, i));
            }
        }
        let s = average3().separate().unwrap();
        for v in s.col().iter().chain(s.row()) {
            assert!((v - 1.0 / 3.0).abs() < 1e-6);
        }
    }

    #[test]
    fn gaussian_shape_and_moments() {
        assert_eq!(gaussian_radius(2.0).unwrap(), 8);
        assert_eq!(gaussian_radius(1.0).unwrap(), 4);
        assert_eq!(gaussian_radius(0.1).unwrap(), 0);
        let g = gaussian_1d(1.5, 30).unwrap();
        let (s, m2) = g.iter().enumerate().fold((0.0f64, 0.0f64), |(s, m2), (k, &v)| {
            let d = k as f64 - 30.0;
            (s + f64::from(v), m2 + f64::from(v) * d * d)
        });
        assert!((s - 1.0).abs() < 1e-6);
        // the sampled Gaussian's variance is σ² up to a 1e-6 aliasing term for σ ≥ 1
        assert!((m2 - 2.25).abs() < 1e-5, "{m2}");
        // symmetric and peaked at the centre
        for k in 0..30 {
            assert_eq!(g[k], g[60 - k]);
            assert!(g[k] <= g[k + 1]);
        }
    }

    #[test]
    fn bad_parameters() {
        for s in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e7] {
            assert!(matches!(gaussian(s).unwrap_err(), ConvError::InvalidSigma { .. }), "{s}");
        }
        assert_eq!(box_filter(4).unwrap_err(), ConvError::EvenKernel { rows: 4, cols: 4 });
        assert_eq!(box_filter(0).unwrap_err(), ConvError::EmptyKernel { rows: 0, cols: 0 });
    }
}
