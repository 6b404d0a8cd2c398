//! Kernels: a full odd-sized [`Kernel`] matrix, and a rank-1 [`SeparableKernel`] held as two vectors.

use crate::{ConvError, Result};
use vesta_linalg::faer::Mat;

/// Default relative tolerance of [`Kernel::separate`]: the kernel is taken as rank 1 when
/// `sqrt(σ₂² + σ₃² + …) ≤ SEPARABLE_TOL · σ₁` (σ the singular values). Default: `1e-6`,
/// about eight `f32` epsilons, so that kernels written in `f32` from exact rank-1
/// products are recognised and genuinely rank-2 kernels are not.
pub const SEPARABLE_TOL: f64 = 1e-6;

fn check_shape(rows: usize, cols: usize) -> Result<()> {
    if rows == 0 || cols == 0 {
        Err(ConvError::EmptyKernel { rows, cols })
    } else if rows.is_multiple_of(2) || cols.is_multiple_of(2) {
        Err(ConvError::EvenKernel { rows, cols })
    } else {
        Ok(())
    }
}

fn check_finite(cols: usize, data: &[f32]) -> Result<()> {
    match data.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(ConvError::NonFiniteKernel { row: i / cols, col: i % cols }),
        None => Ok(()),
    }
}

/// A convolution kernel `F` of odd size `(2M+1) × (2N+1)`, stored as the homework's
/// matrix (its equation 2): entry `(a, b)` of the matrix, counted from the top left,
/// is `F(i, j)` with `i = a − M` and `j = b − N`, so the centre tap `F(0, 0)` sits in
/// the middle and the top-left entry is `F(−M, −N)`.
///
/// ```
/// use vesta_conv::Kernel;
/// let k = Kernel::new(3, 3, vec![1., 2., 3., 4., 5., 6., 7., 8., 9.]).unwrap();
/// assert_eq!(k.at(-1, -1), 1.0); // top left
/// assert_eq!(k.at(0, 0), 5.0); // centre
/// assert_eq!(k.at(1, 0), 8.0); // one row down
/// assert_eq!(k.flipped().at(-1, -1), 9.0);
/// ```
///
/// # Automatic separation
/// A kernel larger than 3x3 with at least three rows and three columns whose matrix is
/// rank 1 (within [`SEPARABLE_TOL`], found by [`Kernel::separate`]'s SVD when it is built)
/// is filtered as its two 1-D factors, `rows + cols` multiply-adds per pixel instead of
/// `rows · cols`. Those are the sizes where the two passes are faster on this engine:
/// measured at 1080p, a 3x5 kernel takes 1.41 ms separated against 2.11 ms whole and a
/// 5x5 one 1.68 ms against 2.63 ms, while a 3x3 kernel takes 1.15 ms whole against
/// 1.26 ms separated, so it stays one 2-D pass (`benches/README.md`). The result
/// is then bit for bit that of [`crate::convolve`] with [`Kernel::separable`], and
/// differs from the full 2-D sum by rounding only: by at most about
/// `(SEPARABLE_TOL · ‖F‖_F + (rows + cols) · ε · Σ|F|) · max|I|`, with ε the `f32`
/// epsilon. [`Kernel::never_separate`] keeps the 2-D sum.
///
/// ```
/// use vesta_conv::{convolve, kernels, Border, Image, Kernel};
/// let g = kernels::gaussian_with_radius(1.0, 2).unwrap().to_kernel(); // 5x5, rank 1
/// assert!(g.separable().is_some());
/// let img = Image::from_fn(8, 9, |row, col| ((row * 5 + col * 3) % 7) as f32);
/// let auto = convolve(&img, &g, Border::Reflect).unwrap();
/// assert_eq!(auto, convolve(&img, g.separable().unwrap(), Border::Reflect).unwrap());
/// let full = convolve(&img, &g.clone().never_separate(), Border::Reflect).unwrap();
/// assert!(auto.data().iter().zip(full.data()).all(|(a, b)| (a - b).abs() < 1e-5));
/// assert!(kernels::gaussian3().separable().is_none()); // 3x3: one 2-D pass is faster
/// ```
#[derive(Clone, Debug)]
pub struct Kernel {
    rows: usize,
    cols: usize,
    data: Vec<f32>,
    /// The factors the filters use instead of the matrix (see "Automatic separation").
    separable: Option<SeparableKernel>,
}

impl PartialEq for Kernel {
    /// Two kernels are equal when their matrices are (whether either separates or not).
    fn eq(&self, other: &Self) -> bool {
        (self.rows, self.cols) == (other.rows, other.cols) && self.data == other.data
    }
}

/// `true` for the sizes where two 1-D passes beat one 2-D pass (measured): larger than
/// 3x3, with at least three taps both ways (a 1-D kernel is one pass either way).
fn worth_separating(rows: usize, cols: usize) -> bool {
    rows >= 3 && cols >= 3 && rows.saturating_mul(cols) > 9
}

impl Kernel {
    /// A kernel from its matrix, row-major.
    ///
    /// # Errors
    /// [`ConvError::EmptyKernel`], [`ConvError::EvenKernel`], [`ConvError::BufferLength`]
    /// if `data.len() != rows · cols`, [`ConvError::NonFiniteKernel`].
    pub fn new(rows: usize, cols: usize, data: Vec<f32>) -> Result<Self> {
        check_shape(rows, cols)?;
        let Some(expected) = rows.checked_mul(cols) else {
            return Err(ConvError::TooLarge { what: "kernel", requested: usize::MAX, max: usize::MAX });
        };
        if data.len() != expected {
            return Err(ConvError::BufferLength { rows, cols, expected, got: data.len() });
        }
        check_finite(cols, &data)?;
        let mut kernel = Self { rows, cols, data, separable: None };
        if worth_separating(rows, cols) {
            kernel.separable = kernel.separate();
        }
        Ok(kernel)
    }

    /// The factors the filters run instead of the matrix, if it separates automatically
    /// (see "Automatic separation" above).
    pub fn separable(&self) -> Option<&SeparableKernel> {
        self.separable.as_ref()
    }

    /// The same kernel, always filtered as the full 2-D sum.
    #[must_use]
    pub fn never_separate(mut self) -> Self {
        self.separable = None;
        self
    }

    /// A kernel from a fixed-size matrix literal.
    ///
    /// # Errors
    /// As [`Kernel::new`].
    pub fn from_rows<const R: usize, const C: usize>(m: [[f32; C]; R]) -> Result<Self> {
        Self::new(R, C, m.iter().flatten().copied().collect())
    }

    /// Number of rows, `2M + 1`.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns, `2N + 1`.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The half-sizes `(M, N)`: taps run over `i ∈ [−M, M]`, `j ∈ [−N, N]`.
    pub fn radius(&self) -> (usize, usize) {
        (self.rows / 2, self.cols / 2)
    }

    /// The matrix, row-major.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// The tap `F(i, j)`, centred indexing (`F(0, 0)` is the middle entry): `i` the row
    /// offset (down), `j` the column offset (right), as in the homework's equation 3.
    ///
    /// # Panics
    /// If `|i| > M` or `|j| > N`.
    pub fn at(&self, i: isize, j: isize) -> f32 {
        let (m, n) = self.radius();
        let (a, b) = (i + m as isize, j + n as isize);
        assert!(
            (0..self.rows as isize).contains(&a) && (0..self.cols as isize).contains(&b),
            "tap ({i}, {j}) outside a {}x{} kernel",
            self.rows,
            self.cols
        );
        self.data[a as usize * self.cols + b as usize]
    }

    /// The kernel rotated by 180°, `F'(i, j) = F(−i, −j)`: convolving with `F` is
    /// correlating with `F'`.
    pub fn flipped(&self) -> Self {
        let mut data = self.data.clone();
        data.reverse();
        Self {
            rows: self.rows,
            cols: self.cols,
            data,
            separable: self.separable.as_ref().map(SeparableKernel::flipped),
        }
    }

    /// Sum of all taps (1 for smoothing kernels, 0 for derivative kernels).
    pub fn sum(&self) -> f64 {
        self.data.iter().map(|&v| f64::from(v)).sum()
    }

    /// Factors the kernel as an outer product `F(i, j) = c(i) · r(j)` if it is rank 1
    /// within [`SEPARABLE_TOL`]; see [`Kernel::separate_with`].
    ///
    /// ```
    /// use vesta_conv::kernels;
    /// let s = kernels::gaussian3().separate().unwrap();
    /// assert_eq!(s.col(), &[0.25, 0.5, 0.25]);
    /// assert_eq!(s.row(), &[0.25, 0.5, 0.25]);
    /// // the Sobel kernel G_h = [1 2 1]ᵀ [−1 0 1]
    /// let g = kernels::sobel_h().separate().unwrap();
    /// let k = g.to_kernel();
    /// assert!((k.at(-1, 1) - 1.0).abs() < 1e-6 && (k.at(0, -1) + 2.0).abs() < 1e-6);
    /// // a kernel of rank 2 does not separate
    /// let r2 = vesta_conv::Kernel::from_rows([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
    /// assert!(r2.separate().is_none());
    /// ```
    pub fn separate(&self) -> Option<SeparableKernel> {
        self.separate_with(SEPARABLE_TOL).expect("the default tolerance is valid")
    }

    /// Factors the kernel through its singular value decomposition (faer, in `f64`):
    /// with `F = Σₖ σₖ uₖ vₖᵀ`, the kernel is rank 1 when
    ///
    /// $$ \sqrt{\textstyle\sum_{k \ge 2} \sigma_k^2} \le \mathrm{rel\_tol} \cdot \sigma_1 , $$
    ///
    /// that is, when the best rank-1 approximation `σ₁ u₁ v₁ᵀ` is within `rel_tol` of `F`
    /// in the Frobenius norm, relatively. The factors are then `c = √σ₁ u₁` and
    /// `r = √σ₁ v₁`, signed so that the largest entry of `c` in magnitude is positive.
    /// An all-zero kernel separates into zero vectors.
    ///
    /// # Errors
    /// [`ConvError::InvalidTolerance`] for a negative or non-finite `rel_tol`.
    pub fn separate_with(&self, rel_tol: f64) -> Result<Option<SeparableKernel>> {
        if !(rel_tol.is_finite() && rel_tol >= 0.0) {
            return Err(ConvError::InvalidTolerance { tolerance: rel_tol });
        }
        let a = Mat::<f64>::from_fn(self.rows, self.cols, |i, j| f64::from(self.data[i * self.cols + j]));
        if a.norm_max() == 0.0 {
            return Ok(Some(SeparableKernel { col: vec![0.0; self.rows], row: vec![0.0; self.cols] }));
        }
        // faer's SVD of a finite matrix of this size converges; treat failure as "not rank 1"
        let Ok(svd) = a.svd() else { return Ok(None) };
        let s = svd.S().column_vector();
        let rest: f64 = (1..s.nrows()).map(|k| s[k] * s[k]).sum::<f64>().sqrt();
        if rest > rel_tol * s[0] {
            return Ok(None);
        }
        let scale = s[0].sqrt();
        let u = svd.U().col(0);
        let v = svd.V().col(0);
        let pivot = (0..u.nrows()).max_by(|&p, &q| u[p].abs().total_cmp(&u[q].abs())).unwrap_or(0);
        let sign = if u[pivot] < 0.0 { -1.0 } else { 1.0 };
        let col = (0..self.rows).map(|i| (sign * scale * u[i]) as f32).collect();
        let row = (0..self.cols).map(|j| (sign * scale * v[j]) as f32).collect();
        Ok(Some(SeparableKernel { col, row }))
    }
}

/// A rank-1 kernel `F(i, j) = c(i) · r(j)`, held as its column factor `c` (length
/// `2M + 1`, along rows `i`) and row factor `r` (length `2N + 1`, along columns `j`).
///
/// Filtering with it runs as two 1-D passes, `2M + 2N + 2` multiply-adds per pixel
/// instead of `(2M + 1)(2N + 1)`. The result equals the full 2-D sum up to rounding
/// (about `ε · taps` relative).
#[derive(Clone, Debug, PartialEq)]
pub struct SeparableKernel {
    col: Vec<f32>,
    row: Vec<f32>,
}

impl SeparableKernel {
    /// A separable kernel from its column factor `c` and row factor `r`.
    ///
    /// # Errors
    /// [`ConvError::EmptyKernel`], [`ConvError::EvenKernel`], [`ConvError::NonFiniteKernel`]
    /// (row 0 for an entry of `r`, column 0 for an entry of `c`, as in the matrix `c rᵀ`).
    pub fn new(col: Vec<f32>, row: Vec<f32>) -> Result<Self> {
        check_shape(col.len(), row.len())?;
        if let Some(i) = col.iter().position(|v| !v.is_finite()) {
            return Err(ConvError::NonFiniteKernel { row: i, col: 0 });
        }
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return Err(ConvError::NonFiniteKernel { row: 0, col: j });
        }
        Ok(Self { col, row })
    }

    /// The same 1-D kernel along both axes, `F(i, j) = k(i) k(j)`.
    ///
    /// # Errors
    /// As [`SeparableKernel::new`].
    pub fn symmetric(k: Vec<f32>) -> Result<Self> {
        Self::new(k.clone(), k)
    }

    /// The column factor `c`, applied along rows (the `i` of `F(i, j)`).
    pub fn col(&self) -> &[f32] {
        &self.col
    }

    /// The row factor `r`, applied along columns (the `j` of `F(i, j)`).
    pub fn row(&self) -> &[f32] {
        &self.row
    }

    /// Number of rows of the equivalent matrix.
    pub fn rows(&self) -> usize {
        self.col.len()
    }

    /// Number of columns of the equivalent matrix.
    pub fn cols(&self) -> usize {
        self.row.len()
    }

    /// The full matrix `c rᵀ` (products rounded to `f32`).
    pub fn to_kernel(&self) -> Kernel {
        let data = self.col.iter().flat_map(|&c| self.row.iter().map(move |&r| c * r)).collect();
        // rank 1 by construction: its own factors, exactly, where separation pays
        let separable = worth_separating(self.rows(), self.cols()).then(|| self.clone());
        Kernel { rows: self.rows(), cols: self.cols(), data, separable }
    }

    /// The kernel rotated by 180°: both factors reversed.
    pub fn flipped(&self) -> Self {
        let mut col = self.col.clone();
        let mut row = self.row.clone();
        col.reverse();
        row.reverse();
        Self { col, row }
    }
}

impl From<&SeparableKernel> for Kernel {
    fn from(k: &SeparableKernel) -> Self {
        k.to_kernel()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_errors() {
        assert_eq!(Kernel::new(2, 3, vec![0.0; 6]).unwrap_err(), ConvError::EvenKernel { rows: 2, cols: 3 });
        assert_eq!(Kernel::new(0, 3, vec![]).unwrap_err(), ConvError::EmptyKernel { rows: 0, cols: 3 });
        assert!(matches!(Kernel::new(3, 3, vec![0.0; 8]).unwrap_err(), ConvError::BufferLength { .. }));
        let mut d = vec![0.0; 9];
        d[5] = f32::NAN;
        assert_eq!(Kernel::new(3, 3, d).unwrap_err(), ConvError::NonFiniteKernel { row: 1, col: 2 });
        assert_eq!(
            SeparableKernel::new(vec![1.0; 3], vec![1.0; 4]).unwrap_err(),
            ConvError::EvenKernel { rows: 3, cols: 4 }
        );
        assert_eq!(
            SeparableKernel::new(vec![1.0, f32::INFINITY, 1.0], vec![1.0]).unwrap_err(),
            ConvError::NonFiniteKernel { row: 1, col: 0 }
        );
        assert!(Kernel::from_rows([[1.0]]).unwrap().separate_with(-1.0).is_err());
        assert!(Kernel::from_rows([[1.0]]).unwrap().separate_with(f64::NAN).is_err());
    }

    #[test]
    fn zero_kernel_separates() {
        let z = Kernel::new(3, 5, vec![0.0; 15]).unwrap().separate().unwrap();
        assert_eq!((z.col(), z.row()), (&[0.0; 3][..], &[0.0; 5][..]));
    }

    #[test]
    fn flip_is_rotation() {
        let k = Kernel::new(3, 5, (0..15).map(|v| v as f32).collect()).unwrap();
        let f = k.flipped();
        for i in -1..=1 {
            for j in -2..=2 {
                assert_eq!(f.at(i, j), k.at(-i, -j));
            }
        }
        let s = SeparableKernel::new(vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0, 7.0, 8.0]).unwrap();
        assert_eq!(s.flipped().to_kernel(), s.to_kernel().flipped());
    }
}
