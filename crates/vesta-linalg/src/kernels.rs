//! Vectorised slice kernels: dot products and finiteness scans.
//!
//! Each runs [`LANES`] interleaved partial sums, added in a fixed order at the end, so that
//! the result does not depend on the SIMD level chosen at run time (plain multiplies and
//! adds, never contracted into fused ones).

/// Partial sums per kernel: four 512-bit (or eight 256-bit) registers, enough to hide
/// the latency of the additions.
const LANES: usize = 32;

/// `Σ_i u_i v_i`.
///
/// ```
/// assert_eq!(vesta_linalg::dot(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]).unwrap(), 32.0);
/// assert!(vesta_linalg::dot(&[1.0, 2.0], &[1.0]).is_err());
/// ```
///
/// # Errors
/// [`crate::LinalgError::DimensionMismatch`] unless the two have one length (they are
/// never silently truncated); [`crate::LinalgError::NonFinite`] naming `"u"` or `"v"`
/// when one holds a NaN or an infinity; [`crate::LinalgError::Overflow`] when the sum of
/// finite products overflows.
pub fn dot(u: &[f64], v: &[f64]) -> crate::Result<f64> {
    crate::check_dim("length of v", u.len(), v.len())?;
    finite_or_blame(dot_kernel(u, v), "dot product", &[("u", u), ("v", v)])
}

/// `value` if it is finite, else the reason it is not, by [`crate::check::blame`] on the
/// inputs as columns.
fn finite_or_blame(value: f64, what: &'static str, inputs: &[(&'static str, &[f64])]) -> crate::Result<f64> {
    if value.is_finite() {
        return Ok(value);
    }
    let cols: Vec<_> = inputs
        .iter()
        .map(|&(name, x)| (name, faer::MatRef::from_column_major_slice(x, x.len(), 1)))
        .collect();
    Err(crate::check::blame(what, &cols))
}

crate::simd_fn! {
    fn dot_kernel(u: &[f64], v: &[f64]) -> f64 {
        let n = u.len().min(v.len());
        let (u, v) = (&u[..n], &v[..n]);
        let mut acc = [0.0f64; LANES];
        let (uc, vc) = (u.chunks_exact(LANES), v.chunks_exact(LANES));
        let (ut, vt) = (uc.remainder(), vc.remainder());
        for (a, b) in uc.zip(vc) {
            for l in 0..LANES {
                acc[l] += a[l] * b[l];
            }
        }
        ut.iter().zip(vt).fold(lane_sum(acc), |s, (a, b)| s + a * b)
    }
}

/// `Σ_i w_i u_i v_i`: a weighted dot product.
///
/// ```
/// assert_eq!(vesta_linalg::weighted_dot(&[1.0, 1.0], &[1.0, 2.0], &[3.0, 4.0]).unwrap(), 11.0);
/// ```
///
/// # Errors
/// [`crate::LinalgError::DimensionMismatch`] unless the three have one length;
/// [`crate::LinalgError::NonFinite`] naming `"w"`, `"u"` or `"v"`, or
/// [`crate::LinalgError::Overflow`], as for [`dot`].
pub fn weighted_dot(w: &[f64], u: &[f64], v: &[f64]) -> crate::Result<f64> {
    crate::check_dim("length of u", w.len(), u.len())?;
    crate::check_dim("length of v", w.len(), v.len())?;
    finite_or_blame(weighted_dot_kernel(w, u, v), "weighted dot product", &[("w", w), ("u", u), ("v", v)])
}

crate::simd_fn! {
    fn weighted_dot_kernel(w: &[f64], u: &[f64], v: &[f64]) -> f64 {
        let n = w.len().min(u.len()).min(v.len());
        let (w, u, v) = (&w[..n], &u[..n], &v[..n]);
        let mut acc = [0.0f64; LANES];
        let (wc, uc, vc) = (w.chunks_exact(LANES), u.chunks_exact(LANES), v.chunks_exact(LANES));
        let (wt, ut, vt) = (wc.remainder(), uc.remainder(), vc.remainder());
        for ((c, a), b) in wc.zip(uc).zip(vc) {
            for l in 0..LANES {
                acc[l] += c[l] * a[l] * b[l];
            }
        }
        wt.iter().zip(ut).zip(vt).fold(lane_sum(acc), |s, ((c, a), b)| s + c * a * b)
    }
}

crate::simd_fn! {
    /// Index of the first entry of `x` that is NaN or infinite, if any. The common case (all
    /// finite) is one branch-free pass: `x·0` is 0 for a finite `x` and NaN otherwise, and NaN
    /// survives the sum.
    ///
    /// ```
    /// assert_eq!(vesta_linalg::first_non_finite(&[1.0, f64::INFINITY, f64::NAN]), Some(1));
    /// assert_eq!(vesta_linalg::first_non_finite(&[1.0, 2.0]), None);
    /// ```
    pub fn first_non_finite(x: &[f64]) -> Option<usize> {
        let mut acc = [0.0f64; LANES];
        let chunks = x.chunks_exact(LANES);
        let tail = chunks.remainder();
        for c in chunks {
            for l in 0..LANES {
                acc[l] += c[l] * 0.0;
            }
        }
        let probe = tail.iter().fold(lane_sum(acc), |s, v| s + v * 0.0);
        if probe == 0.0 { None } else { x.iter().position(|v| !v.is_finite()) }
    }
}

/// Pairwise sum of the partial sums, in a fixed order.
#[inline(always)]
fn lane_sum(mut acc: [f64; LANES]) -> f64 {
    let mut width = LANES;
    while width > 1 {
        width /= 2;
        for l in 0..width {
            acc[l] += acc[l + width];
        }
    }
    acc[0]
}
