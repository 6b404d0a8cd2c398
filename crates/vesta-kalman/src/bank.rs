//! Many independent filters of the same sizes stepped together: a bank whose filters lie
//! across SIMD lanes.
//!
//! # Layout
//! The filters are stored as a structure of arrays in blocks of [`BANK_LANES`]: for each
//! block, every entry of the mean and of the upper triangle of the covariance is a row of
//! `BANK_LANES` values, one per filter (the covariance is exactly symmetric, so its lower
//! triangle is not stored: `N + N(N+1)/2` rows per block, 14 for four states). A step
//! loads a block, runs the equations on whole rows, so that each arithmetic instruction
//! serves `BANK_LANES` filters, and stores it back. The row kernels are compiled per
//! [`SimdLevel`](vesta_linalg::simd::SimdLevel) and chosen at run time, as in
//! `vesta-conv`.
//!
//! # The same bits as `FixedKalman`
//! Each lane runs the operations of [`FixedKalman`](crate::FixedKalman), in the same
//! order, on the same values: the same products and sums (no fused multiply-adds, as
//! there are none in `FixedKalman`), the same Cholesky factor of `S`, the same solves,
//! the Joseph form by default. IEEE arithmetic rounds each lane of a vector operation as
//! it rounds the scalar one, so **every filter of a bank gives exactly the bits that
//! `FixedKalman` gives for it alone** (means, covariances, residuals, NIS, pivots), on
//! every SIMD level and any number of threads; the tests compare the bits. A partial
//! measurement follows [`FixedKalman::update_partial`](crate::FixedKalman::update_partial)
//! lane by lane: the present components gathered to the front, the factorisation and the
//! solves stopped at their count, which differs between lanes.
//!
//! # Failures
//! Bad input (a NaN measurement or input, slices of the wrong length) is found before
//! anything changes, and named with the filter and the step. A numerical failure (an
//! innovation covariance that is not positive definite, an overflow) is one filter's
//! own: that filter keeps the estimate it had before the step, every other filter steps,
//! and the call returns [`KalmanError::FiltersFailed`] listing each failure with the
//! error `FixedKalman` gives for it.

use crate::error::{FilterFailure, check_len};
use crate::fixed::{FixedInnovation, FixedKalman, FixedSystem};
use crate::{KalmanError, Result};
use vesta_estimate::CovarianceForm;
use vesta_linalg::LinalgError;
use vesta_linalg::small::{SMat, SVec};

/// Filters per block: the lanes a step works on at once (two AVX2 registers of `f64`, one
/// AVX-512 register).
pub const BANK_LANES: usize = 8;

const L: usize = BANK_LANES;
/// One row of a block: a value per lane.
type V = [f64; L];
const ZERO: V = [0.0; L];

/// Rows of state per block: the mean, then the covariance's upper triangle by rows.
const fn state_rows(n: usize) -> usize {
    n + n * (n + 1) / 2
}

/// Row of covariance entry `(i, j)`, `i ≤ j`, within a block's state.
#[inline(always)]
const fn cov_row(n: usize, i: usize, j: usize) -> usize {
    n + i * n - i * (i + 1) / 2 + j
}

/// Rows of innovation statistics per block: the residual (`M`), the NIS, the pivots (`M`).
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
    /// What empty lanes hold: `A = I`, `C = 0`, `Σw = 0`, `Σv = I`, under which an estimate
    /// of mean 0 and covariance `I` never changes and never fails.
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

/// A bank of `len` independent Kalman filters with `N` states, `M` measurement components
/// and `P` inputs, stepped together across SIMD lanes (see the [module docs](self) for the
/// layout and why each filter gets exactly [`FixedKalman`]'s bits).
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
///     bank.push(&FixedKalman::new([i as f64], [[1.0]]).unwrap()).unwrap();
/// }
/// // filter 3 has no measurement this step
/// let ys: Vec<[f64; 1]> = (0..20).map(|i| [i as f64 + 2.0]).collect();
/// let present: Vec<[bool; 1]> = (0..20).map(|i| [i != 3]).collect();
/// bank.update(&ys, Some(&present)).unwrap();
/// // each filter is what FixedKalman gives for it alone
/// let mut one = FixedKalman::new([0.0], [[1.0]]).unwrap();
/// let inn = one.update(&sys, &[2.0]).unwrap();
/// assert_eq!(bank.mean(0).unwrap(), *one.mean());
/// assert_eq!(bank.innovation(0).unwrap(), Some(inn));
/// assert_eq!(bank.innovation(3).unwrap(), None);
/// assert_eq!(bank.mean(3).unwrap(), [3.0]);
/// ```
#[derive(Clone, Debug)]
pub struct KalmanBank<const N: usize, const M: usize, const P: usize> {
    len: usize,
    form: CovarianceForm,
    shared: bool,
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
            systems,
            state: Vec::new(),
            innov: Vec::new(),
            present: Vec::new(),
        }
    }

    /// The same bank with another covariance form for every filter (set it before
    /// pushing filters: each must have the bank's form).
    ///
    /// # Errors
    /// [`KalmanError::Bank`] when the bank already holds filters.
    pub fn with_form(mut self, form: CovarianceForm) -> Result<Self> {
        if self.len > 0 && form != self.form {
            return Err(KalmanError::Bank { what: "the covariance form is set before filters are added" });
        }
        self.form = form;
        Ok(self)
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
            pivots: std::array::from_fn(|a| r[M + 1 + a][l]),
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

    /// Update of every filter with its measurement `ys[i]` (equations 28 and 29, the
    /// Joseph form by default); `present[i][a]` says whether component `a` of filter `i`'s
    /// measurement is there (`None`: all are). A filter with no component present is left
    /// as it was, as [`FixedKalman::update_partial`] leaves it.
    ///
    /// # Errors
    /// [`KalmanError::Linalg`] with `DimensionMismatch` for slices of the wrong length,
    /// [`KalmanError::InFilter`] for a NaN in a present component (nothing is changed);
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

    /// `T` steps of every filter in one call, for offline runs: `ys` holds `T × len`
    /// measurements step by step (`ys[t * len + i]` is filter `i`'s at step `t`), and
    /// `present` and `u`, when given, are laid out the same way. Each block of filters
    /// runs all `T` steps while it is in cache. The innovations left are those of step
    /// `T − 1`.
    ///
    /// # Errors
    /// [`KalmanError::Sequence`] when `ys` is not a whole number of steps (or is empty
    /// for a non-empty bank); otherwise as [`step`](KalmanBank::step), with the step
    /// named. A filter that fails a step keeps its estimate of before that step and takes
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
            source: Box::new(LinalgError::NonFinite { what, row, col: 0 }.into()),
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
        Ok(Job { op, form: self.form, shared: self.shared, len, steps, ys, present, u })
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
        // a few chunks per thread, so that a thread held up does not hold up the call;
        // the bits do not depend on the split (the filters are independent)
        let per = self.blocks().div_ceil(4 * rayon::current_num_threads()).max(1);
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

/// Why a lane failed, to be turned into the error `FixedKalman` gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fail {
    None,
    /// The innovation covariance's pivot `j` is not positive.
    Pivot(usize),
    /// The posterior or the innovation statistics overflowed.
    Posterior,
    PredictedCov,
    PredictedMean,
}

impl Fail {
    fn error(self) -> KalmanError {
        match self {
            Fail::None => unreachable!("only failures are reported"),
            Fail::Pivot(j) => LinalgError::NotPositiveDefinite { what: "matrix", index: j }
                .named("innovation covariance S")
                .into(),
            Fail::Posterior => LinalgError::Overflow { what: "posterior or innovation statistics" }.into(),
            Fail::PredictedCov => LinalgError::Overflow { what: "predicted covariance" }.into(),
            Fail::PredictedMean => LinalgError::Overflow { what: "predicted mean" }.into(),
        }
    }
}

vesta_linalg::simd_fn! {
    /// Runs a job's steps on a chunk of blocks, each block all steps in turn (one step
    /// per call but for [`KalmanBank::run`]).
    fn run_blocks<const N: usize, const M: usize, const P: usize>(
        job: &Job<'_, M, P>,
        chunk: &mut Chunk<'_, M>,
        systems: &[SysLanes<N, M, P>],
        failures: &mut Vec<FilterFailure>,
    ) {
        let blocks = chunk.present.len() / L;
        let mut mine = Vec::new();
        for bi in 0..blocks {
            let b = chunk.first_block + bi;
            let sys = &systems[if job.shared { 0 } else { b }];
            let state = &mut chunk.state[bi * state_rows(N)..(bi + 1) * state_rows(N)];
            let innov = &mut chunk.innov[bi * innov_rows(M)..(bi + 1) * innov_rows(M)];
            let present = &mut chunk.present[bi * L..(bi + 1) * L];
            for t in 0..job.steps {
                block_step::<N, M, P>(job, t, b, sys, state, innov, present, &mut mine);
            }
        }
        // blocks run all their steps in turn: order the failures by step, then filter
        mine.sort_by_key(|f: &FilterFailure| (f.step, f.filter));
        failures.append(&mut mine);
    }
}

/// One step of one block.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn block_step<const N: usize, const M: usize, const P: usize>(
    job: &Job<'_, M, P>,
    t: usize,
    b: usize,
    sys: &SysLanes<N, M, P>,
    state: &mut [V],
    innov: &mut [V],
    present: &mut [[bool; M]],
    failures: &mut Vec<FilterFailure>,
) {
    let f0 = b * L;
    let active = L.min(job.len - f0);
    let base = t * job.len + f0;
    let old_mean: [V; N] = std::array::from_fn(|i| state[i]);
    let old_cov: [[V; N]; N] =
        std::array::from_fn(|i| std::array::from_fn(|j| state[cov_row(N, i.min(j), i.max(j))]));
    let (mut mean, mut cov) = (old_mean, old_cov);
    let mut fail = [Fail::None; L];
    // lanes whose update ran (some component present)
    let mut updated = [false; L];
    let mut out = None;
    let mut masks = [[true; M]; L];
    if job.op.updates() {
        let y: [V; M] = std::array::from_fn(|a| {
            std::array::from_fn(|l| if l < active { job.ys[base + l][a] } else { 0.0 })
        });
        if let Some(p) = job.present {
            for (l, m) in masks.iter_mut().enumerate().take(active) {
                *m = p[base + l];
            }
        }
        let whole = masks.iter().all(|m| m.iter().all(|&v| v));
        let o = if whole {
            updated = [true; L];
            update_lanes::<N, M, false>(
                &mut mean,
                &mut cov,
                job.form,
                &sys.c,
                &sys.sv,
                &y,
                &[M; L],
                &[[0; M]; L],
            )
        } else {
            // per lane, the present components gathered to the front (`FixedKalman::update_partial`)
            let mut idx = [[0usize; M]; L];
            let mut k = [0usize; L];
            for l in 0..L {
                for a in 0..M {
                    if masks[l][a] {
                        idx[l][k[l]] = a;
                        k[l] += 1;
                    }
                }
                updated[l] = k[l] > 0;
            }
            // row `a` of lane `l` is component idx[min(a, k − 1)]: rows past k repeat the last
            let at = |l: usize, a: usize| if k[l] == 0 { a } else { idx[l][a.min(k[l] - 1)] };
            let c: [[V; N]; M] = std::array::from_fn(|a| {
                std::array::from_fn(|j| std::array::from_fn(|l| sys.c[at(l, a)][j][l]))
            });
            let r: [[V; M]; M] = std::array::from_fn(|a| {
                std::array::from_fn(|bb| std::array::from_fn(|l| sys.sv[at(l, a)][at(l, bb)][l]))
            });
            let yk: [V; M] = std::array::from_fn(|a| std::array::from_fn(|l| y[at(l, a)][l]));
            let mut o = update_lanes::<N, M, true>(&mut mean, &mut cov, job.form, &c, &r, &yk, &k, &idx);
            // lanes with nothing present are left as they were
            for l in 0..L {
                if !updated[l] {
                    for i in 0..N {
                        mean[i][l] = old_mean[i][l];
                        for j in 0..N {
                            cov[i][j][l] = old_cov[i][j][l];
                        }
                    }
                    o.fail[l] = Fail::None;
                }
            }
            o
        };
        fail = o.fail;
        out = Some(o);
    }
    if job.op.predicts() {
        let u: [V; P] = std::array::from_fn(|a| {
            std::array::from_fn(|l| match job.u {
                Some(u) if l < active => u[base + l][a],
                _ => 0.0,
            })
        });
        let pf = predict_lanes::<N, M, P>(sys, &mut mean, &mut cov, &u);
        for l in 0..L {
            if fail[l] == Fail::None {
                fail[l] = pf[l];
            }
        }
    }
    // commit the lanes that stepped; the others (and the empty lanes) keep their values
    let keep: [bool; L] = std::array::from_fn(|l| l >= active || fail[l] != Fail::None);
    for i in 0..N {
        for l in 0..L {
            state[i][l] = if keep[l] { old_mean[i][l] } else { mean[i][l] };
        }
        for j in i..N {
            let row = &mut state[cov_row(N, i, j)];
            for l in 0..L {
                row[l] = if keep[l] { old_cov[i][j][l] } else { cov[i][j][l] };
            }
        }
    }
    if let Some(o) = out {
        for a in 0..M {
            innov[a] = o.residual[a];
            innov[M + 1 + a] = o.pivots[a];
        }
        innov[M] = o.nis;
        for l in 0..active {
            present[l] = if keep[l] || !updated[l] { [false; M] } else { masks[l] };
        }
    }
    for (l, f) in fail.iter().enumerate().take(active) {
        if *f != Fail::None {
            failures.push(FilterFailure { filter: f0 + l, step: t, error: f.error() });
        }
    }
}

/// What an update gives per lane.
struct UpdateOut<const M: usize> {
    residual: [V; M],
    nis: V,
    pivots: [V; M],
    fail: [Fail; L],
}

/// `true` when component `a` takes part in lane `l` (always, unmasked).
#[inline(always)]
fn on<const MASKED: bool>(k: &[usize; L], a: usize, l: usize) -> bool {
    !MASKED || a < k[l]
}

/// `FixedKalman`'s `update_in_place` on every lane: the leading `k[l]` rows of `c`, block of
/// `r` and entries of `y` in lane `l` (all `M` unmasked), and `idx[l]` the components they
/// are, for the residual.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn update_lanes<const N: usize, const M: usize, const MASKED: bool>(
    mean: &mut [V; N],
    cov: &mut [[V; N]; N],
    form: CovarianceForm,
    c: &[[V; N]; M],
    r: &[[V; M]; M],
    y: &[V; M],
    k: &[usize; L],
    idx: &[[usize; M]; L],
) -> UpdateOut<M> {
    // Σxy = Σ Cᵀ and S = C Σ Cᵀ + Σv
    let pct: [[V; M]; N] = mul_t(cov, c);
    let cx = mul_vec(c, mean);
    let e: [V; M] = std::array::from_fn(|a| {
        std::array::from_fn(|l| if on::<MASKED>(k, a, l) { y[a][l] - cx[a][l] } else { 0.0 })
    });
    let mut s = add(&mul(c, &pct), r);
    let bad = cholesky::<M, MASKED>(&mut s, k);
    let d: [V; M] = std::array::from_fn(|i| {
        std::array::from_fn(|l| if on::<MASKED>(k, i, l) { 1.0 / s[i][i][l] } else { 0.0 })
    });
    let mut alpha = e;
    solve_lower::<M, MASKED>(&s, &d, k, &mut alpha);
    let mut nis = ZERO;
    for (a, z) in alpha.iter().enumerate() {
        for l in 0..L {
            if on::<MASKED>(k, a, l) {
                nis[l] += z[l] * z[l];
            }
        }
    }
    solve_upper_t::<M, MASKED>(&s, &d, k, &mut alpha);
    let pivots: [V; M] = std::array::from_fn(|a| s[a][a]);
    // K = Σxy S⁻¹, row by row
    let mut gain = pct;
    for row in &mut gain {
        for (a, v) in row.iter_mut().enumerate() {
            for l in 0..L {
                if !on::<MASKED>(k, a, l) {
                    v[l] = 0.0;
                }
            }
        }
        solve_lower::<M, MASKED>(&s, &d, k, row);
        solve_upper_t::<M, MASKED>(&s, &d, k, row);
    }
    for i in 0..N {
        for a in 0..M {
            for l in 0..L {
                if on::<MASKED>(k, a, l) {
                    mean[i][l] += pct[i][a][l] * alpha[a][l];
                }
            }
        }
    }
    *cov = match form {
        CovarianceForm::Joseph => {
            let kc = mul(&gain, c);
            let ikc: [[V; N]; N] = std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    let one = f64::from(u8::from(i == j));
                    std::array::from_fn(|l| one - kc[i][j][l])
                })
            });
            let kpc = mul_t(&gain, &pct);
            let left: [[V; N]; N] = std::array::from_fn(|i| {
                std::array::from_fn(|j| std::array::from_fn(|l| cov[i][j][l] - kpc[i][j][l]))
            });
            let p = mul_t_symmetric(&left, &ikc);
            add(&p, &mul_t_symmetric(&mul(&gain, r), &gain))
        }
        CovarianceForm::Conditioning => {
            let kpc = mul_t(&gain, &pct);
            let mut p: [[V; N]; N] = std::array::from_fn(|i| {
                std::array::from_fn(|j| std::array::from_fn(|l| cov[i][j][l] - kpc[i][j][l]))
            });
            for i in 0..N {
                for j in 0..i {
                    for l in 0..L {
                        let v = 0.5 * (p[i][j][l] + p[j][i][l]);
                        p[i][j][l] = v;
                        p[j][i][l] = v;
                    }
                }
            }
            p
        }
    };
    // the residual in the components' own places
    let residual: [V; M] = if MASKED {
        let mut res = [ZERO; M];
        for l in 0..L {
            for a in 0..k[l] {
                res[idx[l][a]][l] = e[a][l];
            }
        }
        res
    } else {
        e
    };
    // failures, in FixedKalman's order: the factorisation, then anything not finite
    let mut fail = [Fail::None; L];
    for l in 0..L {
        if bad[l] < M {
            fail[l] = Fail::Pivot(bad[l]);
            continue;
        }
        let mut finite = nis[l].is_finite();
        for a in 0..M {
            finite &= !on::<MASKED>(k, a, l) || pivots[a][l].is_finite();
        }
        for i in 0..N {
            finite &= mean[i][l].is_finite();
            for j in 0..N {
                finite &= cov[i][j][l].is_finite();
            }
        }
        if !finite {
            fail[l] = Fail::Posterior;
        }
    }
    UpdateOut { residual, nis, pivots, fail }
}

/// `FixedKalman`'s `predict_in_place` on every lane, with its checks.
#[inline(always)]
fn predict_lanes<const N: usize, const M: usize, const P: usize>(
    sys: &SysLanes<N, M, P>,
    mean: &mut [V; N],
    cov: &mut [[V; N]; N],
    u: &[V; P],
) -> [Fail; L] {
    let mut next = mul_vec(&sys.a, mean);
    let bu = mul_vec(&sys.b, u);
    for i in 0..N {
        for l in 0..L {
            next[i][l] += bu[i][l];
        }
    }
    *mean = next;
    *cov = add(&mul_t_symmetric(&mul(&sys.a, cov), &sys.a), &sys.sw);
    std::array::from_fn(|l| {
        let mean_ok = mean.iter().all(|v| v[l].is_finite());
        let cov_ok = cov.iter().flatten().all(|v| v[l].is_finite());
        match (mean_ok, cov_ok) {
            (true, true) => Fail::None,
            (true, false) => Fail::PredictedCov,
            _ => Fail::PredictedMean,
        }
    })
}

// The small-matrix operations of `vesta_linalg::small`, on rows of lanes, each in the same
// order of operations as its scalar twin.

#[inline(always)]
fn mul<const R: usize, const K: usize, const C: usize>(a: &[[V; K]; R], b: &[[V; C]; K]) -> [[V; C]; R] {
    let mut out = [[ZERO; C]; R];
    for i in 0..R {
        for k in 0..K {
            let aik = a[i][k];
            for j in 0..C {
                for l in 0..L {
                    out[i][j][l] += aik[l] * b[k][j][l];
                }
            }
        }
    }
    out
}

#[inline(always)]
fn mul_t<const R: usize, const K: usize, const C: usize>(a: &[[V; K]; R], b: &[[V; K]; C]) -> [[V; C]; R] {
    let mut out = [[ZERO; C]; R];
    for i in 0..R {
        for j in 0..C {
            let mut s = ZERO;
            for k in 0..K {
                for l in 0..L {
                    s[l] += a[i][k][l] * b[j][k][l];
                }
            }
            out[i][j] = s;
        }
    }
    out
}

#[inline(always)]
fn mul_t_symmetric<const N: usize, const K: usize>(a: &[[V; K]; N], b: &[[V; K]; N]) -> [[V; N]; N] {
    let mut out = [[ZERO; N]; N];
    for i in 0..N {
        for j in i..N {
            let mut s = ZERO;
            for k in 0..K {
                for l in 0..L {
                    s[l] += a[i][k][l] * b[j][k][l];
                }
            }
            out[i][j] = s;
            out[j][i] = s;
        }
    }
    out
}

#[inline(always)]
fn mul_vec<const R: usize, const C: usize>(a: &[[V; C]; R], x: &[V; C]) -> [V; R] {
    let mut out = [ZERO; R];
    for i in 0..R {
        let mut s = ZERO;
        for j in 0..C {
            for l in 0..L {
                s[l] += a[i][j][l] * x[j][l];
            }
        }
        out[i] = s;
    }
    out
}

#[inline(always)]
fn add<const R: usize, const C: usize>(a: &[[V; C]; R], b: &[[V; C]; R]) -> [[V; C]; R] {
    let mut out = *a;
    for i in 0..R {
        for j in 0..C {
            for l in 0..L {
                out[i][j][l] += b[i][j][l];
            }
        }
    }
    out
}

/// `cholesky_in_place` per lane on the leading `k[l]` block; returns each lane's first
/// failing pivot (`usize::MAX` for none).
#[inline(always)]
fn cholesky<const M: usize, const MASKED: bool>(a: &mut [[V; M]; M], k: &[usize; L]) -> [usize; L] {
    let mut bad = [usize::MAX; L];
    for j in 0..M {
        let mut d = a[j][j];
        for p in 0..j {
            for l in 0..L {
                d[l] -= a[j][p][l] * a[j][p][l];
            }
        }
        for l in 0..L {
            if on::<MASKED>(k, j, l) && (d[l].is_nan() || d[l] <= 0.0) && bad[l] == usize::MAX {
                bad[l] = j;
            }
        }
        let mut inv = ZERO;
        for l in 0..L {
            d[l] = d[l].sqrt();
            inv[l] = 1.0 / d[l];
            if on::<MASKED>(k, j, l) {
                a[j][j][l] = d[l];
            }
        }
        for i in j + 1..M {
            let mut s = a[i][j];
            for p in 0..j {
                for l in 0..L {
                    s[l] -= a[i][p][l] * a[j][p][l];
                }
            }
            for l in 0..L {
                if on::<MASKED>(k, i, l) {
                    a[i][j][l] = s[l] * inv[l];
                }
            }
        }
    }
    bad
}

#[inline(always)]
fn solve_lower<const M: usize, const MASKED: bool>(
    s: &[[V; M]; M],
    d: &[V; M],
    k: &[usize; L],
    b: &mut [V; M],
) {
    for i in 0..M {
        let mut acc = b[i];
        for p in 0..i {
            for l in 0..L {
                acc[l] -= s[i][p][l] * b[p][l];
            }
        }
        for l in 0..L {
            if on::<MASKED>(k, i, l) {
                b[i][l] = acc[l] * d[i][l];
            }
        }
    }
}

#[inline(always)]
fn solve_upper_t<const M: usize, const MASKED: bool>(
    s: &[[V; M]; M],
    d: &[V; M],
    k: &[usize; L],
    b: &mut [V; M],
) {
    for i in (0..M).rev() {
        let mut acc = b[i];
        for p in i + 1..M {
            for l in 0..L {
                if on::<MASKED>(k, p, l) {
                    acc[l] -= s[p][i][l] * b[p][l];
                }
            }
        }
        for l in 0..L {
            if on::<MASKED>(k, i, l) {
                b[i][l] = acc[l] * d[i][l];
            }
        }
    }
}
