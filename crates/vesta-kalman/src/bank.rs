//! Many independent filters of the same sizes stepped together: a bank whose filters lie
//! across SIMD lanes.
//!
//! ([`KalmanBank`] documents the layout, what each lane computes and how a step fails.)

use crate::error::{FilterFailure, check_len};
use crate::fixed::{FixedInnovation, FixedKalman, FixedSystem};
use crate::{KalmanError, Result};
use pulp::{Simd, WithSimd};
use vesta_estimate::CovarianceForm;
use vesta_linalg::LinalgError;
use vesta_linalg::simd::SimdLevel;
use vesta_linalg::small::{SMat, SVec};

/// Filters per block (two AVX2 vectors of four `f64`): the unit of storage; a bank's
/// length is rounded up to a multiple of it, the empty lanes holding a filter that never
/// changes.
pub const BANK_LANES: usize = 8;

const L: usize = BANK_LANES;
/// One row of a block: a value per lane.
type V = [f64; L];
const ZERO: V = [0.0; L];
/// Each lane's index.
const LANE_INDEX: V = {
    let mut v = [0.0; L];
    let mut l = 0;
    while l < L {
        v[l] = l as f64;
        l += 1;
    }
    v
};
/// The state a group of blocks keeps in L1 while it runs many steps (half of a 32 KiB L1).
const L1_STATE_BYTES: usize = 16 * 1024;

/// Rows of state per block: the mean, then the covariance's upper triangle by rows.
const fn state_rows(n: usize) -> usize {
    n + n * (n + 1) / 2
}

/// Row of covariance entry `(i, j)`, `i ≤ j`, within a block's state.
#[inline(always)]
const fn cov_row(n: usize, i: usize, j: usize) -> usize {
    n + i * n - i * (i + 1) / 2 + j
}

/// Rows of innovation statistics per block: the residual (`M`), the NIS, the diagonal of
/// `D` in `S = L D Lᵀ` (`M`; the Cholesky pivots are their square roots).
const fn innov_rows(m: usize) -> usize {
    2 * m + 1
}

/// The system of a block, a value per lane (the same in every lane when shared).
#[derive(Clone, Copy, Debug)]
struct SysLanes<const N: usize, const M: usize, const P: usize> {
    a: [[V; N]; N],
    b: [[V; P]; N],
    c: [[V; N]; M],
    sw: [[V; N]; N],
    sv: [[V; M]; M],
}

impl<const N: usize, const M: usize, const P: usize> SysLanes<N, M, P> {
    /// What the empty lanes of a per-filter bank hold: `A = I`, `C = 0`, `Σw = 0`,
    /// `Σv = I`, under which an estimate of mean 0 and covariance `I` never changes and
    /// never fails (in a shared bank they hold the shared system; either way they are
    /// never written back).
    fn benign() -> Self {
        let eye = |i: usize, j: usize| if i == j { [1.0; L] } else { ZERO };
        Self {
            a: std::array::from_fn(|i| std::array::from_fn(|j| eye(i, j))),
            b: [[ZERO; P]; N],
            c: [[ZERO; N]; M],
            sw: [[ZERO; N]; N],
            sv: std::array::from_fn(|i| std::array::from_fn(|j| eye(i, j))),
        }
    }

    fn set_lane(&mut self, l: usize, s: &FixedSystem<N, M, P>) {
        fn put<const R: usize, const C: usize>(dst: &mut [[V; C]; R], src: &SMat<R, C>, l: usize) {
            for (d, s) in dst.iter_mut().zip(src) {
                for (d, s) in d.iter_mut().zip(s) {
                    d[l] = *s;
                }
            }
        }
        put(&mut self.a, s.a(), l);
        put(&mut self.b, s.b(), l);
        put(&mut self.c, s.c(), l);
        put(&mut self.sw, s.process_cov(), l);
        put(&mut self.sv, s.measurement_cov(), l);
    }

    /// Whether every lane's system is kinematic ([`BankStructure::Kinematic`]): `A`'s
    /// entries off its diagonal and off `(i, i + M)` and `C`'s off `(a, a)` exactly 0.
    fn is_kinematic(&self) -> bool {
        let zero = |v: &V| v.iter().all(|&x| x == 0.0);
        let a_ok = (0..N).all(|i| (0..N).all(|k| k == i || k == i + M || zero(&self.a[i][k])));
        let c_ok = (0..M).all(|a| (0..N).all(|k| k == a || zero(&self.c[a][k])));
        a_ok && c_ok
    }

    fn broadcast(s: &FixedSystem<N, M, P>) -> Self {
        let mut out = Self::benign();
        for l in 0..L {
            out.set_lane(l, s);
        }
        out
    }

    fn lane(&self, l: usize) -> FixedSystem<N, M, P> {
        fn get<const R: usize, const C: usize>(src: &[[V; C]; R], l: usize) -> SMat<R, C> {
            std::array::from_fn(|i| std::array::from_fn(|j| src[i][j][l]))
        }
        FixedSystem::from_parts(
            get(&self.a, l),
            get(&self.b, l),
            get(&self.c, l),
            get(&self.sw, l),
            get(&self.sv, l),
        )
    }
}

/// How a [`KalmanBank`]'s kernel treats its system's matrices ([`KalmanBank::structure`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum BankStructure {
    /// Every product of `A` and `C` is computed.
    Dense,
    /// A shared kinematic system, whose first `M` states are measured and whose next ones
    /// are their rates: `A`'s only nonzero entries are on its diagonal and at
    /// `(i, i + M)`, and `C`'s only nonzero entries are `C_aa` (`C = [D 0]`, `D`
    /// diagonal). The kernel skips the products with the other entries, which are exactly
    /// 0: about half the arithmetic of a step of the constant-velocity model. The
    /// constant-velocity model of any number of axes
    /// ([`LinearSystem::constant_velocity`](crate::LinearSystem::constant_velocity)) and
    /// SORT's 7-state box model are kinematic (an interleaved layout such as
    /// `[x, vx, y, vy]` is not: it runs dense). Each value is the one the dense kernel
    /// gives (`x + 0·y = x` for finite `y`), up to the sign of a zero. One case differs: an
    /// intermediate product that only the skipped terms read (one that the dense kernel
    /// multiplies by 0) is not computed, so where it would overflow (possible only from a
    /// covariance far from positive semidefinite, such as extreme values can leave in the
    /// conditioning form), the dense kernel and `FixedKalman` report an overflow and this
    /// kernel gives the finite value of the same formula; probing those products instead
    /// cost 8 % of a step, measured. A block in which any filter has a
    /// partial measurement computes `C`'s products densely (its rows are gathered per
    /// lane), so the sign of a zero in one filter can depend on its neighbours' masks.
    Kinematic,
}

/// A bank of `len` independent Kalman filters with `N` states, `M` measurement components
/// and `P` inputs, stepped together across SIMD lanes: each filter is what [`FixedKalman`]
/// gives for it alone, to rounding (the sections below give the layout and what
/// differs).
///
/// The filters share one [`FixedSystem`] ([`KalmanBank::shared`]) or each has its own
/// ([`KalmanBank::per_filter`]). Filters are added with [`push`](KalmanBank::push) (or
/// [`push_with_system`](KalmanBank::push_with_system)) and removed with
/// [`swap_remove`](KalmanBank::swap_remove), as tracks are born and die; storage grows a
/// block at a time and is kept when filters leave. Each step takes one measurement per
/// filter, with an optional mask of the components present, and leaves each filter's
/// innovation (residual, NIS, log-likelihood) to be read back.
///
/// ```
/// use vesta_kalman::{FixedKalman, FixedSystem, KalmanBank};
/// // a random walk measured directly, shared by 20 filters
/// let sys = FixedSystem::<1, 1, 0>::new([[1.0]], [[]], [[1.0]], [[1.0]], [[1.0]]).unwrap();
/// let mut bank = KalmanBank::shared(&sys);
/// for i in 0..20 {
///     bank.push(&FixedKalman::new([f64::from(i)], [[1.0]]).unwrap()).unwrap();
/// }
/// // filter 3 has no measurement this step
/// let ys: Vec<[f64; 1]> = (0..20).map(|i| [f64::from(i) + 2.0]).collect();
/// let present: Vec<[bool; 1]> = (0..20).map(|i| [i != 3]).collect();
/// bank.update(&ys, Some(&present)).unwrap();
/// // each filter is what FixedKalman gives for it alone, to rounding:
/// // μ = 0 + ½ (2 − 0), NIS = 2² / 2
/// let mut one = FixedKalman::new([0.0], [[1.0]]).unwrap();
/// let inn = one.update(&sys, &[2.0]).unwrap();
/// let near = |a: f64, b: f64| (a - b).abs() < 1e-15;
/// assert!(near(bank.mean(0).unwrap()[0], one.mean()[0]) && near(one.mean()[0], 1.0));
/// assert!(near(bank.innovation(0).unwrap().unwrap().nis, inn.nis) && near(inn.nis, 2.0));
/// assert_eq!(bank.innovation(3).unwrap(), None);
/// assert_eq!(bank.mean(3).unwrap(), [3.0]);
/// ```
///
/// # Layout
/// The filters are stored as a structure of arrays in blocks of [`BANK_LANES`]: for each
/// block, every entry of the mean and of the upper triangle of the covariance is a row of
/// `BANK_LANES` values, one per filter (the covariance is exactly symmetric, so its lower
/// triangle is not stored: `N + N(N+1)/2` rows per block, 14 for four states). A step
/// loads a block, runs the equations on vectors of lanes, so that each arithmetic
/// instruction serves several filters, and stores it back.
///
/// The kernel is written on `pulp`'s explicit vector types (LLVM's auto-vectoriser, given
/// the loops over lanes, vectorised across matrix columns instead). The level is
/// `vesta`'s own ([`simd_level`](vesta_linalg::simd::simd_level), which
/// [`set_max_simd_level`](vesta_linalg::simd::set_max_simd_level) and `VESTA_SIMD` cap):
/// from [`SimdLevel::X86V3`] up, AVX2 vectors of four `f64` (x86-64-v4 machines run them
/// too); below, one `f64` at a time, with the same bits.
///
/// A shared system of the kinematic structure ([`BankStructure::Kinematic`]: the first
/// `M` states measured, the next ones their rates, as in the constant-velocity model) is
/// stepped by a kernel that skips the products with the entries of `A` and `C` that are
/// exactly 0, compiled apart with that structure as a constant so that no term costs a
/// branch ([`KalmanBank::structure`] says which kernel a bank uses).
///
/// A call for many steps ([`KalmanBank::run`]) takes the blocks in groups that fit in L1
/// and runs the steps one after the other over each group: the blocks of a group are
/// independent, so the processor overlaps one block's step with the next block's, which
/// it cannot do between two steps of one block.
///
/// # What each lane computes
/// Each lane runs the equations of [`FixedKalman`](crate::FixedKalman) for its filter
/// (26–29, the Joseph form by default), and takes a partial measurement as
/// [`FixedKalman::update_partial`](crate::FixedKalman::update_partial) does: the present
/// components gathered to the front, the factorisation and the solves stopped at their
/// count, which differs between lanes. Four things differ, all in rounding only:
/// - products are summed with fused multiply-adds (one rounding per term instead of two);
/// - sums are grouped otherwise: `S` starts from `Σv` and the predicted covariance from
///   `Σw` (`FixedKalman` adds them last), `B u` is accumulated onto `A μ` term by term, and
///   `Σ − K Σxyᵀ` subtracts one product at a time;
/// - `S` is factored as `L D Lᵀ` with `L` unit lower triangular rather than as the
///   Cholesky `L Lᵀ`: the test of positive definiteness is the same in exact arithmetic
///   (every `d_a = l_aa² > 0`), the pivots too (`l_aa = √d_a`, taken when an innovation
///   is read), and there is no square root in a step, whose chain of dependent operations
///   is what it waits on;
/// - the Joseph form `(I − KC) Σ (I − KC)ᵀ + K Σv Kᵀ` keeps `FixedKalman`'s left factor
///   `(I − KC) Σ = Σ − K Σxyᵀ` (`Σxy = Σ Cᵀ`) and is regrouped as
///   $$ \Sigma^+ = L\Sigma + (K \Sigma_v - L\Sigma\,C^\top) K^\top, \qquad L\Sigma = \Sigma - K \Sigma_{xy}^\top, $$
///   the same product (`LΣ (I − KC)ᵀ = LΣ − LΣ Cᵀ Kᵀ`) with fewer multiplications, the
///   rounding of `LΣ` cancelling as in the product; the upper triangle is computed and
///   mirrored, so the result is exactly symmetric. (Expanding it further, into
///   `Σ − K Σxyᵀ + (K S − Σxy) Kᵀ`, loses that cancellation: see the ill-conditioned case
///   in `tests/bank.rs`.)
///
/// So a filter of the bank agrees with `FixedKalman` to rounding, not to the bit: one
/// step from the same estimate, within a few 1e-14 of each quantity's scale on the
/// well-conditioned systems of `tests/bank.rs`, which measures it. The gap grows with the
/// condition of `S` and the spread of the prior, as both paths' errors do: for a prior
/// variance of 1.4e17 (the last test of `tests/bank.rs`, against the exact values) the two
/// means are a fraction of a standard deviation apart, and each is that far from exact. **The bits do not depend on the SIMD level, the number of threads
/// or how the steps are split into calls**: the fused multiply-add is correctly rounded on
/// every level (an FMA instruction, or the correctly rounded `fma` on the baseline), and
/// the order of every sum is fixed. The tests compare those bits.
///
/// # Failures
/// Bad input is found before anything changes: slices of the wrong length
/// ([`KalmanError::Linalg`] with `DimensionMismatch`, or [`KalmanError::Sequence`] for a
/// run), and a NaN or infinite measurement or input, named with the filter and the step
/// ([`KalmanError::InFilter`]). A lane whose step the vector path cannot complete (a pivot
/// of `S` that is not positive, a value out of range, or a `1/d` that overflows though
/// `FixedKalman`'s `1/√d` would not) is stepped again by `FixedKalman` itself, from the
/// estimate it had, and that step's result or error is the filter's. So every failure
/// reported is `FixedKalman`'s own for that filter (in the borderline case of an `S` that
/// rounding leaves positive definite for one factorisation and not for the other, the
/// bank may step a filter that `FixedKalman` would refuse; with a kinematic system, also one
/// whose dense step would overflow in a product multiplied by 0: [`BankStructure::Kinematic`]).
/// A failure is one filter's:
/// that filter keeps its estimate, every other filter steps, and the call returns
/// [`KalmanError::FiltersFailed`] listing each failure.
///
/// Masks are given apart from the measurements (`present[i][a]`, rather than the
/// `[Option<f64>; M]` of [`FixedKalman::update_partial`]) so that a bank's measurements
/// are one plain slice; a masked-out component's value is not read.
#[derive(Clone, Debug)]
pub struct KalmanBank<const N: usize, const M: usize, const P: usize> {
    len: usize,
    form: CovarianceForm,
    shared: bool,
    /// The dense kernel even for a kinematic system ([`KalmanBank::with_dense_kernel`]).
    dense: bool,
    /// The shared system's structure, found when it is set ([`KalmanBank::structure`]).
    kinematic: bool,
    /// One entry when shared, else one per block.
    systems: Vec<SysLanes<N, M, P>>,
    /// `state_rows(N)` rows per block.
    state: Vec<V>,
    /// `innov_rows(M)` rows per block.
    innov: Vec<V>,
    /// Per lane slot (`BANK_LANES` per block): the components present at the last update.
    present: Vec<[bool; M]>,
}

/// What a call runs on each filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Op {
    Predict,
    Update,
    /// Update with the step's measurement, then predict with its input.
    Step,
}

impl Op {
    fn updates(self) -> bool {
        matches!(self, Op::Update | Op::Step)
    }
    fn predicts(self) -> bool {
        matches!(self, Op::Predict | Op::Step)
    }
}

/// A call's inputs, validated: `steps × len` of each, step-major.
#[derive(Clone, Copy, Debug)]
struct Job<'a, const M: usize, const P: usize> {
    op: Op,
    form: CovarianceForm,
    shared: bool,
    kinematic: bool,
    len: usize,
    steps: usize,
    ys: &'a [SVec<M>],
    present: Option<&'a [[bool; M]]>,
    u: Option<&'a [SVec<P>]>,
}

/// A run of consecutive blocks, the unit of work of a thread.
struct Chunk<'a, const M: usize> {
    first_block: usize,
    state: &'a mut [V],
    innov: &'a mut [V],
    present: &'a mut [[bool; M]],
}

impl<const N: usize, const M: usize, const P: usize> KalmanBank<N, M, P> {
    /// How the kernel treats the system's matrices: [`BankStructure::Kinematic`] for a
    /// shared system of that structure (found on the values whenever the shared system is
    /// set) unless [`KalmanBank::with_dense_kernel`] was asked for,
    /// [`BankStructure::Dense`] otherwise. It holds for every call and both covariance
    /// forms.
    pub fn structure(&self) -> BankStructure {
        if self.kinematic && !self.dense { BankStructure::Kinematic } else { BankStructure::Dense }
    }

    /// The same bank, stepped by the dense kernel whatever its system's structure (to
    /// compare the two, or to time them; the values are the same up to the sign of a
    /// zero).
    #[must_use]
    pub fn with_dense_kernel(mut self) -> Self {
        self.dense = true;
        self
    }

    /// An empty bank whose filters all share `system`, with the Joseph form.
    pub fn shared(system: &FixedSystem<N, M, P>) -> Self {
        Self::empty(true, vec![SysLanes::broadcast(system)])
    }

    /// An empty bank whose filters each bring their own system
    /// ([`push_with_system`](KalmanBank::push_with_system)), with the Joseph form.
    pub fn per_filter() -> Self {
        Self::empty(false, Vec::new())
    }

    fn empty(shared: bool, systems: Vec<SysLanes<N, M, P>>) -> Self {
        Self {
            len: 0,
            form: CovarianceForm::default(),
            shared,
            dense: false,
            kinematic: shared && systems.first().is_some_and(SysLanes::is_kinematic),
            systems,
            state: Vec::new(),
            innov: Vec::new(),
            present: Vec::new(),
        }
    }

    /// The same bank with another covariance form for every filter, as
    /// [`FixedKalman::with_form`] (filters pushed afterwards must have that form).
    #[must_use]
    pub fn with_form(mut self, form: CovarianceForm) -> Self {
        self.form = form;
        self
    }

    /// Sets the covariance form of every filter, from the next step on.
    pub fn set_form(&mut self, form: CovarianceForm) {
        self.form = form;
    }

    /// The covariance form of every filter.
    pub fn form(&self) -> CovarianceForm {
        self.form
    }

    /// Number of filters.
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` with no filters.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// `true` when the filters share one system.
    pub fn is_shared(&self) -> bool {
        self.shared
    }

    fn blocks(&self) -> usize {
        self.len.div_ceil(L)
    }

    fn check_index(&self, index: usize) -> Result<(usize, usize)> {
        if index >= self.len {
            return Err(KalmanError::NoSuchFilter { index, len: self.len });
        }
        Ok((index / L, index % L))
    }

    fn check_form(&self, filter: &FixedKalman<N, M, P>) -> Result<()> {
        if filter.form() != self.form {
            return Err(KalmanError::Bank { what: "the filter's covariance form is not the bank's" });
        }
        Ok(())
    }

    /// Adds a filter (its current estimate) to a bank that shares one system; returns its
    /// index, which is the number of filters before.
    ///
    /// # Errors
    /// [`KalmanError::Bank`] for a per-filter bank or a filter of another covariance
    /// form.
    pub fn push(&mut self, filter: &FixedKalman<N, M, P>) -> Result<usize> {
        if !self.shared {
            return Err(KalmanError::Bank {
                what: "each filter of this bank needs its system: push_with_system",
            });
        }
        self.check_form(filter)?;
        Ok(self.push_unchecked(filter, None))
    }

    /// Adds a filter with its own system to a per-filter bank; returns its index.
    ///
    /// # Errors
    /// [`KalmanError::Bank`] for a bank that shares one system or a filter of another
    /// covariance form.
    pub fn push_with_system(
        &mut self,
        filter: &FixedKalman<N, M, P>,
        system: &FixedSystem<N, M, P>,
    ) -> Result<usize> {
        if self.shared {
            return Err(KalmanError::Bank { what: "this bank's filters share one system: push" });
        }
        self.check_form(filter)?;
        Ok(self.push_unchecked(filter, Some(system)))
    }

    fn push_unchecked(
        &mut self,
        filter: &FixedKalman<N, M, P>,
        system: Option<&FixedSystem<N, M, P>>,
    ) -> usize {
        let index = self.len;
        let (b, l) = (index / L, index % L);
        if l == 0 {
            // a new block of benign lanes
            self.state.extend(benign_state::<N>());
            self.innov.extend(std::iter::repeat_n(ZERO, innov_rows(M)));
            self.present.extend(std::iter::repeat_n([false; M], L));
            if !self.shared {
                self.systems.push(SysLanes::benign());
            }
        }
        self.len += 1;
        self.write_lane(b, l, filter.mean(), filter.cov());
        self.present[index] = [false; M];
        if let Some(s) = system {
            self.systems[b].set_lane(l, s);
        }
        index
    }

    fn write_lane(&mut self, b: usize, l: usize, mean: &SVec<N>, cov: &SMat<N, N>) {
        let st = &mut self.state[b * state_rows(N)..(b + 1) * state_rows(N)];
        for i in 0..N {
            st[i][l] = mean[i];
            for j in i..N {
                st[cov_row(N, i, j)][l] = cov[i][j];
            }
        }
    }

    /// Removes filter `index` and returns it; the last filter takes its index (as
    /// [`Vec::swap_remove`]), so removal costs one filter's copy whatever the size.
    ///
    /// # Errors
    /// [`KalmanError::NoSuchFilter`] for an index past the last filter.
    pub fn swap_remove(&mut self, index: usize) -> Result<FixedKalman<N, M, P>> {
        let out = self.filter(index)?;
        let last = self.len - 1;
        let (b, l) = (index / L, index % L);
        let (lb, ll) = (last / L, last % L);
        if index != last {
            let (mean, cov) = (self.mean(last)?, self.cov(last)?);
            self.write_lane(b, l, &mean, &cov);
            let (rows, sb, slb) = (innov_rows(M), b * innov_rows(M), lb * innov_rows(M));
            for r in 0..rows {
                self.innov[sb + r][l] = self.innov[slb + r][ll];
            }
            self.present[index] = self.present[last];
            if !self.shared {
                let s = self.systems[lb].lane(ll);
                self.systems[b].set_lane(l, &s);
            }
        }
        // the last slot becomes benign again; an emptied block is dropped (capacity kept)
        let eye: SMat<N, N> = vesta_linalg::small::identity();
        self.write_lane(lb, ll, &[0.0; N], &eye);
        self.present[last] = [false; M];
        if !self.shared {
            self.systems[lb] = {
                let mut s = self.systems[lb];
                let benign = SysLanes::<N, M, P>::benign();
                s.set_lane(ll, &benign.lane(0));
                s
            };
        }
        self.len = last;
        if ll == 0 {
            self.state.truncate(lb * state_rows(N));
            self.innov.truncate(lb * innov_rows(M));
            self.present.truncate(lb * L);
            if !self.shared {
                self.systems.truncate(lb);
            }
        }
        Ok(out)
    }

    /// Removes every filter (storage is kept).
    pub fn clear(&mut self) {
        self.len = 0;
        self.state.clear();
        self.innov.clear();
        self.present.clear();
        if !self.shared {
            self.systems.clear();
        }
    }

    /// Filter `index`'s mean.
    ///
    /// # Errors
    /// [`KalmanError::NoSuchFilter`].
    pub fn mean(&self, index: usize) -> Result<SVec<N>> {
        let (b, l) = self.check_index(index)?;
        let st = &self.state[b * state_rows(N)..];
        Ok(std::array::from_fn(|i| st[i][l]))
    }

    /// Filter `index`'s covariance (exactly symmetric).
    ///
    /// # Errors
    /// [`KalmanError::NoSuchFilter`].
    pub fn cov(&self, index: usize) -> Result<SMat<N, N>> {
        let (b, l) = self.check_index(index)?;
        let st = &self.state[b * state_rows(N)..];
        Ok(std::array::from_fn(|i| std::array::from_fn(|j| st[cov_row(N, i.min(j), i.max(j))][l])))
    }

    /// Filter `index` as a [`FixedKalman`] (a copy: stepping it does not change the bank).
    ///
    /// # Errors
    /// [`KalmanError::NoSuchFilter`].
    pub fn filter(&self, index: usize) -> Result<FixedKalman<N, M, P>> {
        Ok(FixedKalman::from_parts(self.mean(index)?, self.cov(index)?, self.form))
    }

    /// Replaces filter `index`'s estimate (its system stays).
    ///
    /// # Errors
    /// [`KalmanError::NoSuchFilter`]; [`KalmanError::Bank`] for a filter of another
    /// covariance form.
    pub fn set_filter(&mut self, index: usize, filter: &FixedKalman<N, M, P>) -> Result<()> {
        let (b, l) = self.check_index(index)?;
        self.check_form(filter)?;
        self.write_lane(b, l, filter.mean(), filter.cov());
        self.present[index] = [false; M];
        Ok(())
    }

    /// Filter `index`'s system.
    ///
    /// # Errors
    /// [`KalmanError::NoSuchFilter`].
    pub fn system(&self, index: usize) -> Result<FixedSystem<N, M, P>> {
        let (b, l) = self.check_index(index)?;
        Ok(if self.shared { self.systems[0].lane(0) } else { self.systems[b].lane(l) })
    }

    /// Replaces the system every filter shares (for a model that varies over time).
    ///
    /// # Errors
    /// [`KalmanError::Bank`] for a per-filter bank.
    pub fn set_shared_system(&mut self, system: &FixedSystem<N, M, P>) -> Result<()> {
        if !self.shared {
            return Err(KalmanError::Bank { what: "this bank has a system per filter: set_system" });
        }
        self.systems[0] = SysLanes::broadcast(system);
        self.kinematic = self.systems[0].is_kinematic();
        Ok(())
    }

    /// Replaces filter `index`'s own system.
    ///
    /// # Errors
    /// [`KalmanError::NoSuchFilter`]; [`KalmanError::Bank`] for a bank that shares one
    /// system.
    pub fn set_system(&mut self, index: usize, system: &FixedSystem<N, M, P>) -> Result<()> {
        let (b, l) = self.check_index(index)?;
        if self.shared {
            return Err(KalmanError::Bank {
                what: "this bank's filters share one system: set_shared_system",
            });
        }
        self.systems[b].set_lane(l, system);
        Ok(())
    }

    /// What filter `index` learnt at its last update: `None` before any, or when the last
    /// update had none of its components present (or the filter failed that step).
    ///
    /// # Errors
    /// [`KalmanError::NoSuchFilter`].
    pub fn innovation(&self, index: usize) -> Result<Option<FixedInnovation<M>>> {
        let (b, l) = self.check_index(index)?;
        Ok(self.innovation_at(b, l, index))
    }

    fn innovation_at(&self, b: usize, l: usize, index: usize) -> Option<FixedInnovation<M>> {
        let present = self.present[index];
        if !present.contains(&true) {
            return None;
        }
        let r = &self.innov[b * innov_rows(M)..];
        Some(FixedInnovation {
            present,
            residual: std::array::from_fn(|a| r[a][l]),
            nis: r[M][l],
            // the Cholesky pivots l_aa = √d_a, taken here rather than at every step
            pivots: std::array::from_fn(|a| r[M + 1 + a][l].sqrt()),
        })
    }

    /// Every filter's last innovation, in order (see [`innovation`](KalmanBank::innovation)).
    pub fn innovations(&self) -> impl ExactSizeIterator<Item = Option<FixedInnovation<M>>> + '_ {
        (0..self.len).map(|i| self.innovation_at(i / L, i % L, i))
    }

    /// Prediction (equations 26 and 27) of every filter, with per-filter inputs `u` (one
    /// per filter; `None` for no input, which is the same as zeros).
    ///
    /// # Errors
    /// [`KalmanError::Linalg`] with `DimensionMismatch` for the wrong number of inputs,
    /// [`KalmanError::InFilter`] for a non-finite input (nothing is changed);
    /// [`KalmanError::FiltersFailed`] for filters whose prediction overflows (they keep
    /// their estimate, the others are predicted).
    pub fn predict(&mut self, u: Option<&[SVec<P>]>) -> Result<()> {
        let job = self.job(Op::Predict, &[], None, u, false)?;
        self.exec(&job, false)
    }

    /// Update of every filter with its measurement `ys[i]` (equations 28 and 29, or the
    /// Joseph form, the default); `present[i][a]` says whether component `a` of filter `i`'s
    /// measurement is there (`None`: all are). A filter with no component present is left
    /// as it was, as [`FixedKalman::update_partial`] leaves it.
    ///
    /// # Errors
    /// [`KalmanError::Linalg`] with `DimensionMismatch` for slices of the wrong length,
    /// [`KalmanError::InFilter`] for a NaN or an infinity in a present component (nothing
    /// is changed);
    /// [`KalmanError::FiltersFailed`] for filters whose innovation covariance is not
    /// positive definite or whose posterior overflows (they keep their estimate, the
    /// others are updated).
    pub fn update(&mut self, ys: &[SVec<M>], present: Option<&[[bool; M]]>) -> Result<()> {
        let job = self.job(Op::Update, ys, present, None, false)?;
        self.exec(&job, false)
    }

    /// One step of every filter: [`update`](KalmanBank::update) with `ys` (and `present`),
    /// then [`predict`](KalmanBank::predict) with `u`, in one pass over the bank (a filter
    /// that fails either half keeps the estimate it had before the step).
    ///
    /// # Errors
    /// As [`update`](KalmanBank::update) and [`predict`](KalmanBank::predict).
    pub fn step(
        &mut self,
        ys: &[SVec<M>],
        present: Option<&[[bool; M]]>,
        u: Option<&[SVec<P>]>,
    ) -> Result<()> {
        let job = self.job(Op::Step, ys, present, u, false)?;
        self.exec(&job, false)
    }

    /// `T` steps of every filter in one call, for offline runs (only the last step's
    /// innovations are kept: for each step's NIS or likelihood, call
    /// [`step`](KalmanBank::step) per step): `ys` holds `T × len`
    /// measurements step by step (`ys[t * len + i]` is filter `i`'s at step `t`), and
    /// `present` and `u`, when given, are laid out the same way. Groups of blocks that fit
    /// in L1 run all `T` steps, step by step over the group, while they are in cache. The
    /// innovations left are those of step `T − 1`.
    ///
    /// # Errors
    /// [`KalmanError::Sequence`] when `ys` is not a whole number of steps (or is empty
    /// for a non-empty bank, or not empty for an empty one); otherwise as
    /// [`step`](KalmanBank::step), with the step named. A filter that fails a step keeps its estimate of before that step and takes
    /// the next ones.
    pub fn run(
        &mut self,
        ys: &[SVec<M>],
        present: Option<&[[bool; M]]>,
        u: Option<&[SVec<P>]>,
    ) -> Result<()> {
        let job = self.job(Op::Step, ys, present, u, true)?;
        self.exec(&job, false)
    }

    /// Validates a call's inputs (lengths, finiteness) before anything changes.
    fn job<'a>(
        &self,
        op: Op,
        ys: &'a [SVec<M>],
        present: Option<&'a [[bool; M]]>,
        u: Option<&'a [SVec<P>]>,
        many: bool,
    ) -> Result<Job<'a, M, P>> {
        let len = self.len;
        let steps = if many {
            if len == 0 {
                if !ys.is_empty() {
                    return Err(KalmanError::Sequence { what: "measurements for a bank with no filters" });
                }
                0
            } else {
                if ys.is_empty() || !ys.len().is_multiple_of(len) {
                    return Err(KalmanError::Sequence {
                        what: "the measurements are not a whole number of steps of one per filter",
                    });
                }
                ys.len() / len
            }
        } else {
            if op.updates() {
                check_len("measurements (one per filter)", len, ys.len())?;
            }
            1
        };
        let n_in = steps * len;
        if let Some(p) = present {
            check_len("measurement masks (one per measurement)", ys.len(), p.len())?;
        }
        if let Some(u) = u {
            check_len("control inputs (one per filter and step)", n_in, u.len())?;
        }
        let at = |k: usize, row: usize, what: &'static str| KalmanError::InFilter {
            filter: k % len,
            step: k / len,
            error: Box::new(LinalgError::NonFinite { what, row, col: 0 }.into()),
        };
        if op.updates() {
            for (k, y) in ys.iter().enumerate() {
                let mask = present.map_or([true; M], |p| p[k]);
                if let Some(a) = (0..M).find(|&a| mask[a] && !y[a].is_finite()) {
                    return Err(at(k, a, "measurement y"));
                }
            }
        }
        if op.predicts()
            && let Some(u) = u
        {
            for (k, u) in u.iter().enumerate() {
                if let Some(a) = u.iter().position(|v| !v.is_finite()) {
                    return Err(at(k, a, "control input u"));
                }
            }
        }
        let kinematic = self.structure() == BankStructure::Kinematic;
        Ok(Job { op, form: self.form, shared: self.shared, kinematic, len, steps, ys, present, u })
    }

    /// Splits the bank into chunks of whole blocks.
    fn chunks(&mut self, blocks_per_chunk: usize) -> Vec<Chunk<'_, M>> {
        let per = blocks_per_chunk.max(1);
        let mut out = Vec::with_capacity(self.blocks().div_ceil(per));
        let (mut state, mut innov, mut present) =
            (self.state.as_mut_slice(), self.innov.as_mut_slice(), self.present.as_mut_slice());
        let mut first_block = 0;
        while !present.is_empty() {
            let n = per.min(present.len() / L);
            let (s, s_rest) = state.split_at_mut(n * state_rows(N));
            let (i, i_rest) = innov.split_at_mut(n * innov_rows(M));
            let (p, p_rest) = present.split_at_mut(n * L);
            out.push(Chunk { first_block, state: s, innov: i, present: p });
            (state, innov, present) = (s_rest, i_rest, p_rest);
            first_block += n;
        }
        out
    }

    fn exec(&mut self, job: &Job<'_, M, P>, threads: bool) -> Result<()> {
        if self.len == 0 || job.steps == 0 {
            return Ok(());
        }
        let systems = std::mem::take(&mut self.systems);
        let failures = if threads { self.exec_par(job, &systems) } else { self.exec_serial(job, &systems) };
        self.systems = systems;
        if failures.is_empty() { Ok(()) } else { Err(KalmanError::FiltersFailed { failures }) }
    }

    fn exec_serial(&mut self, job: &Job<'_, M, P>, systems: &[SysLanes<N, M, P>]) -> Vec<FilterFailure> {
        let blocks = self.blocks();
        let mut failures = Vec::new();
        for mut chunk in self.chunks(blocks) {
            run_blocks::<N, M, P>(job, &mut chunk, systems, &mut failures);
        }
        failures
    }

    #[cfg(feature = "rayon")]
    fn exec_par(&mut self, job: &Job<'_, M, P>, systems: &[SysLanes<N, M, P>]) -> Vec<FilterFailure> {
        use rayon::prelude::*;
        // one step: a few chunks per thread, so that a thread held up does not hold up the
        // call; many steps: one chunk per thread, as even as whole blocks allow (each
        // chunk's blocks interleave their steps, and the steps are the long part). The bits
        // do not depend on the split (the filters are independent).
        let threads = rayon::current_num_threads();
        let per =
            if job.steps > 1 { self.blocks().div_ceil(threads) } else { self.blocks().div_ceil(4 * threads) };
        let mut failures: Vec<FilterFailure> = self
            .chunks(per)
            .into_par_iter()
            .map(|mut chunk| {
                let mut f = Vec::new();
                run_blocks::<N, M, P>(job, &mut chunk, systems, &mut f);
                f
            })
            .flatten()
            .collect();
        failures.sort_by_key(|f| (f.step, f.filter));
        failures
    }

    #[cfg(not(feature = "rayon"))]
    fn exec_par(&mut self, job: &Job<'_, M, P>, systems: &[SysLanes<N, M, P>]) -> Vec<FilterFailure> {
        self.exec_serial(job, systems)
    }
}

#[cfg(feature = "rayon")]
impl<const N: usize, const M: usize, const P: usize> KalmanBank<N, M, P> {
    /// [`predict`](KalmanBank::predict) with the bank split across rayon's threads:
    /// the same bits as one thread.
    ///
    /// # Errors
    /// As [`predict`](KalmanBank::predict).
    pub fn par_predict(&mut self, u: Option<&[SVec<P>]>) -> Result<()> {
        let job = self.job(Op::Predict, &[], None, u, false)?;
        self.exec(&job, true)
    }

    /// [`update`](KalmanBank::update) across rayon's threads: the same bits as one thread.
    ///
    /// # Errors
    /// As [`update`](KalmanBank::update).
    pub fn par_update(&mut self, ys: &[SVec<M>], present: Option<&[[bool; M]]>) -> Result<()> {
        let job = self.job(Op::Update, ys, present, None, false)?;
        self.exec(&job, true)
    }

    /// [`step`](KalmanBank::step) across rayon's threads: the same bits as one thread.
    ///
    /// # Errors
    /// As [`step`](KalmanBank::step).
    pub fn par_step(
        &mut self,
        ys: &[SVec<M>],
        present: Option<&[[bool; M]]>,
        u: Option<&[SVec<P>]>,
    ) -> Result<()> {
        let job = self.job(Op::Step, ys, present, u, false)?;
        self.exec(&job, true)
    }

    /// [`run`](KalmanBank::run) across rayon's threads, each thread running all the steps
    /// of its blocks: the same bits as one thread.
    ///
    /// # Errors
    /// As [`run`](KalmanBank::run).
    pub fn par_run(
        &mut self,
        ys: &[SVec<M>],
        present: Option<&[[bool; M]]>,
        u: Option<&[SVec<P>]>,
    ) -> Result<()> {
        let job = self.job(Op::Step, ys, present, u, true)?;
        self.exec(&job, true)
    }
}

/// A block's state for empty lanes: mean 0, covariance `I`.
fn benign_state<const N: usize>() -> impl Iterator<Item = V> {
    (0..state_rows(N)).map(|r| {
        let diagonal = (0..N).any(|i| r == cov_row(N, i, i));
        if diagonal { [1.0; L] } else { ZERO }
    })
}

/// Runs a job's steps on a chunk of blocks (one step per call but for
/// [`KalmanBank::run`]), on explicit vectors of the active SIMD level:
/// `pulp`'s AVX2 vectors of four `f64` from [`SimdLevel::X86V3`] up (the level `vesta`
/// detects and caps, through `pulp`'s own check of the CPU), one `f64` at a time below.
fn run_blocks<const N: usize, const M: usize, const P: usize>(
    job: &Job<'_, M, P>,
    chunk: &mut Chunk<'_, M>,
    systems: &[SysLanes<N, M, P>],
    failures: &mut Vec<FilterFailure>,
) {
    let kernel = Kernel { job, chunk, systems, failures };
    #[cfg(target_arch = "x86_64")]
    if vesta_linalg::simd::simd_level() >= SimdLevel::X86V3
        && let Some(v3) = pulp::x86::V3::try_new()
    {
        return Simd::vectorize(v3, kernel);
    }
    Simd::vectorize(pulp::Scalar::new(), kernel);
}

/// The vector type of a SIMD level, and its masks.
type F<S> = <S as Simd>::f64s;
type Mask<S> = <S as Simd>::m64s;

struct Kernel<'a, 'j, 'c, const N: usize, const M: usize, const P: usize> {
    job: &'a Job<'j, M, P>,
    chunk: &'a mut Chunk<'c, M>,
    systems: &'a [SysLanes<N, M, P>],
    failures: &'a mut Vec<FilterFailure>,
}

impl<const N: usize, const M: usize, const P: usize> WithSimd for Kernel<'_, '_, '_, N, M, P> {
    type Output = ();

    #[inline(always)]
    #[allow(clippy::semicolon_if_nothing_returned)] // rustfmt's blocks around the arms
    fn with_simd<S: Simd>(self, simd: S) {
        let Kernel { job, chunk, systems, failures } = self;
        let joseph = job.form == CovarianceForm::Joseph;
        // called, not taken as function pointers: each is inlined here, where the level's
        // features are enabled
        match (job.op, joseph) {
            (Op::Predict, _) => {
                run_with_structure::<S, N, M, P, false, true, true>(simd, job, chunk, systems, failures)
            }
            (Op::Update, true) => {
                run_with_structure::<S, N, M, P, true, false, true>(simd, job, chunk, systems, failures)
            }
            (Op::Update, false) => {
                run_with_structure::<S, N, M, P, true, false, false>(simd, job, chunk, systems, failures)
            }
            (Op::Step, true) => {
                run_with_structure::<S, N, M, P, true, true, true>(simd, job, chunk, systems, failures)
            }
            (Op::Step, false) => {
                run_with_structure::<S, N, M, P, true, true, false>(simd, job, chunk, systems, failures)
            }
        };
    }
}

/// [`run_with`] compiled for the job's structure: the kinematic kernel or the dense one.
#[inline(always)]
fn run_with_structure<
    S: Simd,
    const N: usize,
    const M: usize,
    const P: usize,
    const UPDATE: bool,
    const PREDICT: bool,
    const JOSEPH: bool,
>(
    simd: S,
    job: &Job<'_, M, P>,
    chunk: &mut Chunk<'_, M>,
    systems: &[SysLanes<N, M, P>],
    failures: &mut Vec<FilterFailure>,
) {
    if job.kinematic {
        run_with::<S, N, M, P, UPDATE, PREDICT, JOSEPH, true>(simd, job, chunk, systems, failures);
    } else {
        run_with::<S, N, M, P, UPDATE, PREDICT, JOSEPH, false>(simd, job, chunk, systems, failures);
    }
}

/// Steps lane `l` of a block with `FixedKalman` itself, for a lane the vector path could
/// not step: its update with `y` (and the mask) if given, then its prediction with `u`
/// if `PREDICT`; on success the lane, its innovation and its mask are written.
#[allow(clippy::too_many_arguments)]
fn step_by_fixed<const N: usize, const M: usize, const P: usize, const PREDICT: bool>(
    form: CovarianceForm,
    sys: &FixedSystem<N, M, P>,
    state: &mut [V],
    innov: &mut [V],
    present: &mut [bool; M],
    l: usize,
    y: Option<(&SVec<M>, [bool; M])>,
    u: &SVec<P>,
) -> Result<()> {
    let mean: SVec<N> = std::array::from_fn(|i| state[i][l]);
    let cov: SMat<N, N> =
        std::array::from_fn(|i| std::array::from_fn(|j| state[cov_row(N, i.min(j), i.max(j))][l]));
    let mut kf = FixedKalman::from_parts(mean, cov, form);
    let mut inn = None;
    if let Some((y, mask)) = y {
        inn = if mask.iter().all(|&p| p) {
            Some(kf.update(sys, y)?)
        } else {
            kf.update_partial(sys, &std::array::from_fn(|a| mask[a].then_some(y[a])))?
        };
    }
    if PREDICT {
        kf.predict(sys, u)?;
    }
    for i in 0..N {
        state[i][l] = kf.mean()[i];
        for j in i..N {
            state[cov_row(N, i, j)][l] = kf.cov()[i][j];
        }
    }
    if y.is_some() {
        *present = inn.map_or([false; M], |i| i.present);
        if let Some(i) = inn {
            for a in 0..M {
                innov[a][l] = i.residual[a];
                // stored squared, as the vector path stores d_a = l_aa²
                innov[M + 1 + a][l] = i.pivots[a] * i.pivots[a];
            }
            innov[M][l] = i.nis;
        }
    }
    Ok(())
}

/// The rows a step reads for its measurement: `C`, `Σv` and `y` by lanes, gathered per
/// lane for a masked block.
struct Gathered<const N: usize, const M: usize> {
    y: [V; M],
    c: [[V; N]; M],
    r: [[V; M]; M],
    yk: [V; M],
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run_with<
    S: Simd,
    const N: usize,
    const M: usize,
    const P: usize,
    const UPDATE: bool,
    const PREDICT: bool,
    const JOSEPH: bool,
    const KIN: bool,
>(
    simd: S,
    job: &Job<'_, M, P>,
    chunk: &mut Chunk<'_, M>,
    systems: &[SysLanes<N, M, P>],
    failures: &mut Vec<FilterFailure>,
) {
    let blocks = chunk.present.len() / L;
    let width = S::F64_LANES;
    let mut g = Gathered::<N, M> { y: [ZERO; M], c: [[ZERO; N]; M], r: [[ZERO; M]; M], yk: [ZERO; M] };
    let mut mine = Vec::new();
    // Groups of blocks small enough to stay in L1 run all the steps, step by step, each
    // step over the group's blocks: consecutive blocks are independent, so the processor
    // overlaps one block's step with the next one's, which it cannot do between the steps
    // of one block (each needs the last).
    let group = (L1_STATE_BYTES / (8 * L * (state_rows(N) + innov_rows(M)))).max(1);
    for g0 in (0..blocks).step_by(group) {
        for t in 0..job.steps {
            for bi in g0..blocks.min(g0 + group) {
                let b = chunk.first_block + bi;
                let sys = &systems[if job.shared { 0 } else { b }];
                let state = &mut chunk.state[bi * state_rows(N)..(bi + 1) * state_rows(N)];
                let innov = &mut chunk.innov[bi * innov_rows(M)..(bi + 1) * innov_rows(M)];
                let present = &mut chunk.present[bi * L..(bi + 1) * L];
                let f0 = b * L;
                let active = L.min(job.len - f0);
                let base = t * job.len + f0;
                // the step's measurements and inputs by lanes (empty lanes: zeros, all present)
                let mut u = [ZERO; P];
                let mut masks = [[true; M]; L];
                if UPDATE {
                    g.y = [ZERO; M];
                    for (l, yl) in job.ys[base..base + active].iter().enumerate() {
                        for a in 0..M {
                            g.y[a][l] = yl[a];
                        }
                    }
                    if let Some(p) = job.present {
                        masks[..active].copy_from_slice(&p[base..base + active]);
                    }
                }
                if PREDICT && let Some(us) = job.u {
                    for (l, ul) in us[base..base + active].iter().enumerate() {
                        for a in 0..P {
                            u[a][l] = ul[a];
                        }
                    }
                }
                // the lanes the vector path could not step (FixedKalman says why, below)
                let mut failed = [false; L];
                let mut e = [ZERO; M];
                let mut k = [M; L];
                let mut idx = [[0usize; M]; L];
                let masked = UPDATE && !masks.iter().flatten().all(|&v| v);
                if masked {
                    // per lane, the present components gathered to the front, as
                    // `FixedKalman::update_partial` does; rows past k repeat the last
                    for l in 0..L {
                        k[l] = 0;
                        for a in 0..M {
                            if masks[l][a] {
                                idx[l][k[l]] = a;
                                k[l] += 1;
                            }
                        }
                        let at = |a: usize| if k[l] == 0 { a } else { idx[l][a.min(k[l] - 1)] };
                        for a in 0..M {
                            for j in 0..N {
                                g.c[a][j][l] = sys.c[at(a)][j][l];
                            }
                            for bb in 0..M {
                                g.r[a][bb][l] = sys.sv[at(a)][at(bb)][l];
                            }
                            g.yk[a][l] = g.y[at(a)][l];
                        }
                    }
                    let kf: V = std::array::from_fn(|l| k[l] as f64);
                    for c in 0..L / width {
                        chunk_step::<S, N, M, P, UPDATE, PREDICT, JOSEPH, true, KIN>(
                            simd,
                            c,
                            state,
                            innov,
                            sys,
                            &g.c,
                            &g.r,
                            &g.yk,
                            &u,
                            &kf,
                            active,
                            &mut failed,
                            &mut e,
                        );
                    }
                    // the residual in the components' own places
                    for a in 0..M {
                        innov[a] = ZERO;
                    }
                    for l in 0..L {
                        for a in 0..k[l] {
                            innov[idx[l][a]][l] = e[a][l];
                        }
                    }
                } else {
                    let kf = [M as f64; L];
                    for c in 0..L / width {
                        chunk_step::<S, N, M, P, UPDATE, PREDICT, JOSEPH, false, KIN>(
                            simd,
                            c,
                            state,
                            innov,
                            sys,
                            &sys.c,
                            &sys.sv,
                            &g.y,
                            &u,
                            &kf,
                            active,
                            &mut failed,
                            &mut e,
                        );
                    }
                    if UPDATE {
                        innov[..M].copy_from_slice(&e);
                    }
                }
                if UPDATE {
                    for l in 0..active {
                        present[l] = if failed[l] || k[l] == 0 { [false; M] } else { masks[l] };
                    }
                }
                for l in 0..active {
                    if failed[l] {
                        // the vector path could not step this filter (a pivot or a value out
                        // of range): FixedKalman steps it, and its result, or its error, is
                        // the filter's (the lane still holds the estimate before the step)
                        let y = UPDATE.then(|| (&job.ys[base + l], masks[l]));
                        let u = job.u.map_or([0.0; P], |u| u[base + l]);
                        let lane_sys = sys.lane(l);
                        if let Err(error) = step_by_fixed::<N, M, P, PREDICT>(
                            job.form,
                            &lane_sys,
                            state,
                            innov,
                            &mut present[l],
                            l,
                            y,
                            &u,
                        ) {
                            mine.push(FilterFailure { filter: f0 + l, step: t, error });
                        }
                    }
                }
            }
        }
    }
    // groups run all their steps in turn: order the failures by step, then filter
    mine.sort_by_key(|f: &FilterFailure| (f.step, f.filter));
    failures.append(&mut mine);
}

/// Vector `c` of a row of lanes.
#[inline(always)]
fn ld<S: Simd>(row: &V, c: usize) -> F<S> {
    pulp::bytemuck::cast_slice::<f64, F<S>>(row)[c]
}

#[inline(always)]
fn st<S: Simd>(row: &mut V, c: usize, x: F<S>) {
    pulp::bytemuck::cast_slice_mut::<f64, F<S>>(row)[c] = x;
}

/// The lanes of a vector.
#[inline(always)]
fn lanes_of<S: Simd>(x: &F<S>) -> &[f64] {
    pulp::bytemuck::cast_slice::<F<S>, f64>(std::slice::from_ref(x))
}

/// Adds `0 · x` to a probe (one fused multiply-add): 0 for finite `x`, NaN for an
/// infinity or a NaN, so that a probe stays 0 exactly when everything added is finite (no
/// branch per value).
#[inline(always)]
fn probe<S: Simd>(simd: S, p: F<S>, x: F<S>) -> F<S> {
    simd.mul_add_f64s(x, simd.splat_f64s(0.0), p)
}

/// One step of vector `c` of a block's lanes: `FixedKalman`'s step for each of its
/// filters, operation for operation, each vector instruction doing one operation for
/// every lane of the vector. `cm`, `rm` and `ym` are the rows of `C`, `Σv` and `y` the
/// lanes use (gathered per lane when `MASKED`, with `kf` the number present per lane).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn chunk_step<
    S: Simd,
    const N: usize,
    const M: usize,
    const P: usize,
    const UPDATE: bool,
    const PREDICT: bool,
    const JOSEPH: bool,
    const MASKED: bool,
    const KIN: bool,
>(
    simd: S,
    c: usize,
    state: &mut [V],
    innov: &mut [V],
    sys: &SysLanes<N, M, P>,
    cm: &[[V; N]; M],
    rm: &[[V; M]; M],
    ym: &[V; M],
    um: &[V; P],
    kf: &V,
    active: usize,
    failed: &mut [bool; L],
    e_out: &mut [V; M],
) {
    let width = S::F64_LANES;
    let zero = simd.splat_f64s(0.0);
    // the entries of A and C a kinematic system may have (BankStructure::Kinematic); C's rows
    // are gathered per lane when MASKED, so its structure holds only unmasked
    let a_nz = |i: usize, k: usize| !KIN || k == i || k == i + M;
    let c_nz = |a: usize, k: usize| !KIN || MASKED || k == a;
    let state = &mut state[..state_rows(N)];
    let innov = &mut innov[..innov_rows(M)];
    // no `array::from_fn` here: its closures are not compiled with the level's features,
    // and every vector operation in them would be a call
    let mut mean = [zero; N];
    let mut cov = [[zero; N]; N];
    for i in 0..N {
        mean[i] = ld::<S>(&state[i], c);
        for j in i..N {
            let v = ld::<S>(&state[cov_row(N, i, j)], c);
            cov[i][j] = v;
            cov[j][i] = v;
        }
    }
    // the estimate before the step is not kept in registers: it is still in `state`, which
    // is only written at the end, and read back where a lane keeps it
    let kv = ld::<S>(kf, c);
    // the lanes where component `a` takes part
    let on = |a: usize| simd.less_than_f64s(simd.splat_f64s(a as f64), kv);
    let pick = |m: Mask<S>, yes: F<S>, no: F<S>| if MASKED { simd.select_f64s(m, yes, no) } else { yes };
    // NaN in a lane where something failed: a pivot, or a value that is not finite
    let mut probe_update = zero;
    if UPDATE {
        let mut cv = [[zero; N]; M];
        let mut rv = [[zero; M]; M];
        for a in 0..M {
            for j in 0..N {
                cv[a][j] = ld::<S>(&cm[a][j], c);
            }
            for j in 0..M {
                rv[a][j] = ld::<S>(&rm[a][j], c);
            }
        }
        // Σxy = Σ Cᵀ and S = C Σ Cᵀ + Σv
        let pct = mul_t(simd, &cov, &cv, c_nz);
        let cx = mul_vec(simd, &cv, &mean, c_nz);
        let mut e = [zero; M];
        for a in 0..M {
            e[a] = pick(on(a), simd.sub_f64s(ld::<S>(&ym[a], c), cx[a]), zero);
        }
        let s = mul_add(simd, &rv, &cv, &pct, c_nz);
        // S = L D Lᵀ, L unit lower triangular: no square root on the way to the gain (the
        // Cholesky pivots l_aa = √d_a are taken when an innovation is read); r = 1/d,
        // 0 for the components a lane does not have, which then drop out of every solve
        let (l, d, r) = ldl::<S, M, MASKED>(simd, &s, kv, &mut probe_update);
        // α = S⁻¹ e and NIS = eᵀ S⁻¹ e = Σ z_a² / d_a with z = L⁻¹ e
        let mut alpha = e;
        let mut nis = zero;
        solve_ldl::<S, M>(simd, &l, &r, &mut alpha, Some(&mut nis));
        // K = Σxy S⁻¹, row by row
        let mut gain = pct;
        for row in &mut gain {
            solve_ldl::<S, M>(simd, &l, &r, row, None);
        }
        for i in 0..N {
            for a in 0..M {
                mean[i] = simd.mul_add_f64s(pct[i][a], alpha[a], mean[i]);
            }
        }
        cov = if JOSEPH {
            // (I − K C) Σ (I − K C)ᵀ + K Σv Kᵀ, with the left factor (I − K C) Σ = Σ − K Σxyᵀ
            // as FixedKalman has it, then regrouped: left (I − K C)ᵀ = left − (left Cᵀ) Kᵀ, so
            // the whole is left + W Kᵀ with W = K Σv − left Cᵀ, the upper triangle computed
            // and mirrored. The rounding of `left` (of the size of Σ's) reaches W through
            // left Cᵀ and cancels as it does in the product, damped in the directions the
            // measurement pins down. (Expanded instead into Σ − K Σxyᵀ + (K S − Σxy) Kᵀ it
            // does not cancel: a prior variance of 1e17 then came out 35 where it should be
            // 0.03, found by fuzzing; `tests/bank.rs` keeps the case.)
            let mut left = cov;
            for i in 0..N {
                for j in 0..N {
                    for a in 0..M {
                        left[i][j] = simd.negate_mul_add_f64s(gain[i][a], pct[j][a], left[i][j]);
                    }
                }
            }
            let lct = mul_t(simd, &left, &cv, c_nz);
            let mut w = [[zero; M]; N];
            for i in 0..N {
                for a in 0..M {
                    let mut acc = simd.neg_f64s(lct[i][a]);
                    for b in 0..M {
                        acc = simd.mul_add_f64s(gain[i][b], rv[b][a], acc);
                    }
                    w[i][a] = acc;
                }
            }
            let mut p = left;
            for i in 0..N {
                for j in i..N {
                    let mut acc = left[i][j];
                    for a in 0..M {
                        acc = simd.mul_add_f64s(w[i][a], gain[j][a], acc);
                    }
                    p[i][j] = acc;
                    p[j][i] = acc;
                }
            }
            p
        } else {
            // Σ − K Σyx, made exactly symmetric
            let mut p = cov;
            for i in 0..N {
                for j in 0..N {
                    for a in 0..M {
                        p[i][j] = simd.negate_mul_add_f64s(gain[i][a], pct[j][a], p[i][j]);
                    }
                }
            }
            let half = simd.splat_f64s(0.5);
            for i in 0..N {
                for j in 0..i {
                    let v = simd.mul_f64s(half, simd.add_f64s(p[i][j], p[j][i]));
                    p[i][j] = v;
                    p[j][i] = v;
                }
            }
            p
        };
        for a in 0..M {
            st::<S>(&mut e_out[a], c, e[a]);
            // d_a, whose square root is the Cholesky pivot (taken when it is read)
            st::<S>(&mut innov[M + 1 + a], c, d[a]);
            probe_update = probe(simd, probe_update, pick(on(a), d[a], zero));
        }
        st::<S>(&mut innov[M], c, nis);
        probe_update = probe(simd, probe_update, nis);
        // a posterior that is not finite makes a predicted entry non-finite, so a step
        // checks the prediction only; which failure it was is then FixedKalman's to say
        // (`step_by_fixed`). Densely, each predicted entry is a sum over all of them (and
        // 0 · ∞ is NaN); in the kinematic kernel, posterior entry (k, l) reaches predicted
        // entry (min, max) through the diagonal terms A_kk and A_ll, which `a_nz` keeps
        // whatever their value (so a zero diagonal still gives 0 · ∞ = NaN)
        if !PREDICT {
            for i in 0..N {
                probe_update = probe(simd, probe_update, mean[i]);
                for j in i..N {
                    probe_update = probe(simd, probe_update, cov[i][j]);
                }
            }
        }
        if MASKED {
            // lanes with nothing present are left as they were
            let none = simd.less_than_f64s(kv, simd.splat_f64s(0.5));
            for i in 0..N {
                mean[i] = simd.select_f64s(none, ld::<S>(&state[i], c), mean[i]);
                for j in 0..N {
                    let old = ld::<S>(&state[cov_row(N, i.min(j), i.max(j))], c);
                    cov[i][j] = simd.select_f64s(none, old, cov[i][j]);
                }
            }
        }
    }
    let mut probe_predict = zero;
    if PREDICT {
        // `FixedKalman`'s predict_in_place
        let mut a = [[zero; N]; N];
        let mut sw = [[zero; N]; N];
        let mut b = [[zero; P]; N];
        let mut u = [zero; P];
        for i in 0..N {
            for j in 0..N {
                a[i][j] = ld::<S>(&sys.a[i][j], c);
                sw[i][j] = ld::<S>(&sys.sw[i][j], c);
            }
            for j in 0..P {
                b[i][j] = ld::<S>(&sys.b[i][j], c);
            }
        }
        for j in 0..P {
            u[j] = ld::<S>(&um[j], c);
        }
        // A μ + B u, B u accumulated onto A μ
        let mut next = mul_vec(simd, &a, &mean, a_nz);
        for i in 0..N {
            for j in 0..P {
                next[i] = simd.mul_add_f64s(b[i][j], u[j], next[i]);
            }
        }
        mean = next;
        // (with a kinematic A, the entries (AΣ)_ik for k < i are read by no entry of the
        // upper triangle, so they are never computed: see `BankStructure::Kinematic` on
        // what that changes when one of them would overflow)
        cov = mul_t_symmetric_add(simd, &sw, &mul(simd, &a, &cov, a_nz), &a, a_nz);
        for i in 0..N {
            probe_predict = probe(simd, probe_predict, mean[i]);
            for j in i..N {
                probe_predict = probe(simd, probe_predict, cov[i][j]);
            }
        }
    }
    // the lanes that stepped, as a mask computed on vectors (no lane is read unless one
    // failed): the factorisation, and everything finite
    let mut good = simd.equal_f64s(zero, zero);
    if UPDATE {
        good = simd.equal_f64s(probe_update, zero);
        if MASKED {
            // a lane with nothing present did not update, so it did not fail to
            good = simd.or_m64s(good, simd.less_than_f64s(kv, simd.splat_f64s(0.5)));
        }
    }
    if PREDICT {
        good = simd.and_m64s(good, simd.equal_f64s(probe_predict, zero));
    }
    let in_use = simd.less_than_f64s(ld::<S>(&LANE_INDEX, c), simd.splat_f64s(active as f64));
    let lost = simd.and_m64s(simd.not_m64s(good), in_use);
    if simd.first_true_m64s(lost) < width {
        let flags = simd.select_f64s(lost, simd.splat_f64s(1.0), zero);
        for (w, &f) in lanes_of::<S>(&flags).iter().enumerate() {
            failed[c * width + w] = f != 0.0;
        }
    }
    let keep = simd.not_m64s(simd.and_m64s(good, in_use));
    if simd.first_true_m64s(keep) == width {
        // every lane stepped (the common case): no blend
        for i in 0..N {
            st::<S>(&mut state[i], c, mean[i]);
            for j in i..N {
                st::<S>(&mut state[cov_row(N, i, j)], c, cov[i][j]);
            }
        }
    } else {
        for i in 0..N {
            let old = ld::<S>(&state[i], c);
            st::<S>(&mut state[i], c, simd.select_f64s(keep, old, mean[i]));
            for j in i..N {
                let row = cov_row(N, i, j);
                let old = ld::<S>(&state[row], c);
                st::<S>(&mut state[row], c, simd.select_f64s(keep, old, cov[i][j]));
            }
        }
    }
}

// Products on vectors of lanes, with fused multiply-adds (`pulp`'s `mul_add_f64s`, fused on
// every level: FMA instructions from x86-64-v3, the correctly rounded `fma` below), each
// sum in a fixed order (`k` ascending), so that every level gives the same bits.

//
// Each takes `nz(i, k)`, false for an entry of a system matrix that is exactly 0 in every
// lane (a [`BankStructure::Kinematic`] system; always true for a dense one): its term is
// skipped. `x + 0 · y` is `x` for finite `y`, so a skipped term changes no value (at most
// the sign of a zero sum); the callers pass closures of the loop indices only, which fold
// to constants once the loops are unrolled, so a skipped term costs nothing.

/// `Σ_k a_k b_k` over the terms `nz` keeps, started from the first product kept (0 when
/// none is).
#[inline(always)]
fn dot_kept<S: Simd, const K: usize>(
    simd: S,
    init: Option<F<S>>,
    nz: impl Fn(usize) -> bool,
    a: impl Fn(usize) -> F<S>,
    b: impl Fn(usize) -> F<S>,
) -> F<S> {
    let mut acc = init;
    for k in 0..K {
        if nz(k) {
            acc = Some(match acc {
                None => simd.mul_f64s(a(k), b(k)),
                Some(s) => simd.mul_add_f64s(a(k), b(k), s),
            });
        }
    }
    acc.unwrap_or(simd.splat_f64s(0.0))
}

/// `A B`, `nz` over `A`.
#[inline(always)]
fn mul<S: Simd, const R: usize, const K: usize, const C: usize>(
    simd: S,
    a: &[[F<S>; K]; R],
    b: &[[F<S>; C]; K],
    nz: impl Fn(usize, usize) -> bool + Copy,
) -> [[F<S>; C]; R] {
    let mut out = [[simd.splat_f64s(0.0); C]; R];
    for i in 0..R {
        for j in 0..C {
            out[i][j] = dot_kept::<S, K>(simd, None, |k| nz(i, k), |k| a[i][k], |k| b[k][j]);
        }
    }
    out
}

/// `Z + A B`, `nz` over `A`.
#[inline(always)]
fn mul_add<S: Simd, const R: usize, const K: usize, const C: usize>(
    simd: S,
    z: &[[F<S>; C]; R],
    a: &[[F<S>; K]; R],
    b: &[[F<S>; C]; K],
    nz: impl Fn(usize, usize) -> bool + Copy,
) -> [[F<S>; C]; R] {
    let mut out = *z;
    for i in 0..R {
        for j in 0..C {
            out[i][j] = dot_kept::<S, K>(simd, Some(z[i][j]), |k| nz(i, k), |k| a[i][k], |k| b[k][j]);
        }
    }
    out
}

/// `A Bᵀ`, `nz` over `B`.
#[inline(always)]
fn mul_t<S: Simd, const R: usize, const K: usize, const C: usize>(
    simd: S,
    a: &[[F<S>; K]; R],
    b: &[[F<S>; K]; C],
    nz: impl Fn(usize, usize) -> bool + Copy,
) -> [[F<S>; C]; R] {
    let mut out = [[simd.splat_f64s(0.0); C]; R];
    for i in 0..R {
        for j in 0..C {
            out[i][j] = dot_kept::<S, K>(simd, None, |k| nz(j, k), |k| a[i][k], |k| b[j][k]);
        }
    }
    out
}

/// `Z + A Bᵀ` for a result known to be symmetric: the upper triangle, mirrored; `nz` over
/// `B`.
#[inline(always)]
fn mul_t_symmetric_add<S: Simd, const N: usize, const K: usize>(
    simd: S,
    z: &[[F<S>; N]; N],
    a: &[[F<S>; K]; N],
    b: &[[F<S>; K]; N],
    nz: impl Fn(usize, usize) -> bool + Copy,
) -> [[F<S>; N]; N] {
    let mut out = *z;
    for i in 0..N {
        for j in i..N {
            let acc = dot_kept::<S, K>(simd, Some(z[i][j]), |k| nz(j, k), |k| a[i][k], |k| b[j][k]);
            out[i][j] = acc;
            out[j][i] = acc;
        }
    }
    out
}

/// `A x`, `nz` over `A`.
#[inline(always)]
fn mul_vec<S: Simd, const R: usize, const C: usize>(
    simd: S,
    a: &[[F<S>; C]; R],
    x: &[F<S>; C],
    nz: impl Fn(usize, usize) -> bool + Copy,
) -> [F<S>; R] {
    let mut out = [simd.splat_f64s(0.0); R];
    for i in 0..R {
        out[i] = dot_kept::<S, C>(simd, None, |k| nz(i, k), |k| a[i][k], |k| x[k]);
    }
    out
}

/// `L` (strict lower triangle), `D`'s diagonal and its reciprocals.
type Ldl<S, const M: usize> = ([[F<S>; M]; M], [F<S>; M], [F<S>; M]);

/// `S = L D Lᵀ` per lane on the leading `k` block (`kv`, per lane), `L` unit lower
/// triangular: returns `L` (its strict lower triangle), `D`'s diagonal and its
/// reciprocals (0 past a lane's `k`), and makes `probe` NaN in each lane with a pivot that
/// is not positive. `d_a = l_aa²` of the Cholesky factor; the recurrence needs one
/// division per pivot and no square root.
#[inline(always)]
fn ldl<S: Simd, const M: usize, const MASKED: bool>(
    simd: S,
    s: &[[F<S>; M]; M],
    kv: F<S>,
    probe: &mut F<S>,
) -> Ldl<S, M> {
    let zero = simd.splat_f64s(0.0);
    let on = |i: usize| simd.less_than_f64s(simd.splat_f64s(i as f64), kv);
    let (mut l, mut u) = ([[zero; M]; M], [[zero; M]; M]);
    let (mut d, mut r) = ([zero; M], [zero; M]);
    for j in 0..M {
        // d_j = s_jj − Σ_p l_jp u_jp, with u_jp = l_jp d_p
        let mut dj = s[j][j];
        for p in 0..j {
            dj = simd.negate_mul_add_f64s(l[j][p], u[j][p], dj);
        }
        // not `d > 0` (a NaN pivot fails too), in a lane that has the component
        let fails = simd.not_m64s(simd.greater_than_f64s(dj, zero));
        let fails = if MASKED { simd.and_m64s(fails, on(j)) } else { fails };
        *probe = simd.add_f64s(*probe, simd.select_f64s(fails, simd.splat_f64s(f64::NAN), zero));
        d[j] = dj;
        let rj = simd.div_f64s(simd.splat_f64s(1.0), dj);
        r[j] = if MASKED { simd.select_f64s(on(j), rj, zero) } else { rj };
        for i in j + 1..M {
            let mut t = s[i][j];
            for p in 0..j {
                t = simd.negate_mul_add_f64s(l[i][p], u[j][p], t);
            }
            u[i][j] = t;
            l[i][j] = simd.mul_f64s(t, r[j]);
        }
    }
    (l, d, r)
}

/// Solves `S x = b` in place from [`ldl`]: `z = L⁻¹ b`, `w = D⁻¹ z`, `x = L⁻ᵀ w`; adds
/// `Σ z_a² / d_a` (`bᵀ S⁻¹ b`) to `quad` when asked. A component with `r_a = 0` (absent)
/// comes out 0 and adds nothing.
#[inline(always)]
fn solve_ldl<S: Simd, const M: usize>(
    simd: S,
    l: &[[F<S>; M]; M],
    r: &[F<S>; M],
    b: &mut [F<S>; M],
    quad: Option<&mut F<S>>,
) {
    for i in 0..M {
        for p in 0..i {
            b[i] = simd.negate_mul_add_f64s(l[i][p], b[p], b[i]);
        }
    }
    let mut w = *b;
    for i in 0..M {
        w[i] = simd.mul_f64s(b[i], r[i]);
    }
    if let Some(q) = quad {
        for i in 0..M {
            *q = simd.mul_add_f64s(b[i], w[i], *q);
        }
    }
    for i in (0..M).rev() {
        let mut acc = w[i];
        for p in i + 1..M {
            acc = simd.negate_mul_add_f64s(l[p][i], b[p], acc);
        }
        b[i] = acc;
    }
}
