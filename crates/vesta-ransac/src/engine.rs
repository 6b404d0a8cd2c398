//! The generic engine: the model and estimator traits, the parameters, the RANSAC loop,
//! the trial-count formula and sequential extraction.

use crate::{RansacError, Result};
use glam::{DVec2, DVec3};
use rand::{Rng, RngExt};

/// A point type: anything `Copy` that can say whether it is finite.
pub trait Point: Copy {
    /// `true` when every coordinate is finite.
    fn is_finite(&self) -> bool;
}

impl Point for DVec2 {
    fn is_finite(&self) -> bool {
        DVec2::is_finite(*self)
    }
}

impl Point for DVec3 {
    fn is_finite(&self) -> bool {
        DVec3::is_finite(*self)
    }
}

/// The consensus of a model over some points: how many are within the threshold, and
/// the MSAC cost `Σ min(r², d²)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Consensus {
    /// Number of points with `r² ≤ d²`.
    pub inliers: usize,
    /// `Σ min(r², d²)` (the truncated quadratic of MSAC).
    pub cost: f64,
}

/// A fitted model: the residual of a point.
pub trait Model<P> {
    /// The squared residual `r²` of a point (for geometric models the squared distance).
    fn squared_residual(&self, point: &P) -> f64;

    /// The consensus over `points` for the squared threshold `t2`. The default calls
    /// [`Model::squared_residual`] per point; models override it with a vectorised kernel.
    fn consensus(&self, points: &[P], t2: f64) -> Consensus {
        consensus_by::<P, 4>(points, t2, |p| self.squared_residual(p))
    }
}

/// The consensus of the squared residuals `r2(p)` over `points`, in `L` interleaved
/// partial sums (added in a fixed order): the body of the models' vectorised kernels,
/// inlined into each so that it is compiled for every SIMD level there.
#[inline(always)]
pub(crate) fn consensus_by<P, const L: usize>(points: &[P], t2: f64, r2: impl Fn(&P) -> f64) -> Consensus {
    let mut count = [0u64; L];
    let mut cost = [0.0f64; L];
    let chunks = points.chunks_exact(L);
    let tail = chunks.remainder();
    for chunk in chunks {
        for l in 0..L {
            let r = r2(&chunk[l]);
            count[l] += u64::from(r <= t2);
            cost[l] += r.min(t2);
        }
    }
    let mut total = Consensus { inliers: count.iter().sum::<u64>() as usize, cost: cost.iter().sum() };
    for p in tail {
        let r = r2(p);
        total.inliers += usize::from(r <= t2);
        total.cost += r.min(t2);
    }
    total
}

/// How to build a model from points.
pub trait Estimator {
    /// The point type.
    type Point: Point;
    /// The model type.
    type Model: Model<Self::Point> + Clone;

    /// The minimal sample size `s` (2 for a line, 3 for a plane or a circle).
    const SAMPLE_SIZE: usize;

    /// Fits the models through a minimal sample of [`Estimator::SAMPLE_SIZE`] points,
    /// pushing zero (a degenerate sample) or more candidates onto `out`.
    fn fit_sample(&self, sample: &[Self::Point], out: &mut Vec<Self::Model>);

    /// The least-squares model of a set of inliers (`None` if they are degenerate).
    fn refit(&self, inliers: &[Self::Point]) -> Option<Self::Model>;
}

/// How hypotheses are compared.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Scoring {
    /// The homework's rule: the largest inlier set wins (the first one found on ties).
    #[default]
    InlierCount,
    /// MSAC: the lowest truncated-quadratic cost `Σ min(r², d²)` wins, which prefers the
    /// hypothesis whose inliers fit better when the counts are close.
    Msac,
}

/// The parameters of a run. [`RansacParams::new`] is the homework's procedure exactly:
/// `K` iterations, threshold `d`, the largest inlier set; every option is off. Each
/// field has a `with_…` builder method, the one style of every parameter struct of the
/// workspace.
///
/// ```
/// use vesta_ransac::{RansacParams, Scoring};
/// let p = RansacParams::new(0.15, 1000).with_confidence(0.999).with_scoring(Scoring::Msac).with_refit(true);
/// assert_eq!((p.threshold, p.max_iterations, p.confidence), (0.15, 1000, Some(0.999)));
/// assert_eq!(RansacParams::default(), RansacParams::new(1.0, 1000));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RansacParams {
    /// Inlier threshold `d` on the residual (a distance for the geometric models).
    pub threshold: f64,
    /// The number of iterations `K`; with [`RansacParams::confidence`] the cap.
    pub max_iterations: usize,
    /// Adaptive termination: stop once `N = ⌈log(1 − p) / log(1 − wˢ)⌉` trials have
    /// run, `w` the inlier ratio of the best hypothesis so far ([`trial_count`]).
    pub confidence: Option<f64>,
    /// How hypotheses are compared.
    pub scoring: Scoring,
    /// Refit the best hypothesis by least squares on its inliers and re-count the
    /// inliers against the refitted model.
    pub refit: bool,
    /// Local optimisation: whenever a new best hypothesis is found, refit it on its
    /// inliers and keep the refit while it scores better (at most 4 rounds).
    pub local_optimization: bool,
    /// The fewest inliers a result may have (below it the run reports no consensus).
    pub min_inliers: usize,
}

impl RansacParams {
    /// The homework's procedure: `iterations` samples, threshold `threshold`, the largest
    /// inlier set, no refit.
    pub fn new(threshold: f64, iterations: usize) -> Self {
        Self {
            threshold,
            max_iterations: iterations,
            confidence: None,
            scoring: Scoring::InlierCount,
            refit: false,
            local_optimization: false,
            min_inliers: 0,
        }
    }

    /// The inlier threshold `d`.
    #[must_use]
    pub fn with_threshold(mut self, threshold: f64) -> Self {
        self.threshold = threshold;
        self
    }

    /// The number of iterations `K` (the cap, with adaptive termination).
    #[must_use]
    pub fn with_max_iterations(mut self, iterations: usize) -> Self {
        self.max_iterations = iterations;
        self
    }

    /// Adaptive termination with confidence `p` (iterations capped at `max_iterations`).
    #[must_use]
    pub fn with_confidence(mut self, confidence: f64) -> Self {
        self.confidence = Some(confidence);
        self
    }

    /// How hypotheses are compared ([`Scoring::Msac`] for MSAC).
    #[must_use]
    pub fn with_scoring(mut self, scoring: Scoring) -> Self {
        self.scoring = scoring;
        self
    }

    /// The final least-squares refit on or off.
    #[must_use]
    pub fn with_refit(mut self, refit: bool) -> Self {
        self.refit = refit;
        self
    }

    /// Local optimisation on or off.
    #[must_use]
    pub fn with_local_optimization(mut self, on: bool) -> Self {
        self.local_optimization = on;
        self
    }

    /// The fewest inliers a result may have.
    #[must_use]
    pub fn with_min_inliers(mut self, n: usize) -> Self {
        self.min_inliers = n;
        self
    }

    fn validate(&self) -> Result<()> {
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(RansacError::InvalidParameter { what: "threshold", value: self.threshold });
        }
        if self.max_iterations == 0 {
            return Err(RansacError::InvalidParameter { what: "max_iterations", value: 0.0 });
        }
        if let Some(p) = self.confidence.filter(|p| !(0.0..=1.0).contains(p)) {
            return Err(RansacError::InvalidParameter { what: "confidence", value: p });
        }
        Ok(())
    }
}

impl Default for RansacParams {
    /// `RansacParams::new(1.0, 1000)`: the homework's procedure with a threshold of one
    /// unit (one pixel for image points) and 1,000 trials, enough for a line (`s = 2`)
    /// among 80 % outliers with 99.99 % confidence (`trial_count` gives 226). The
    /// threshold is data-dependent: set it to about 2–3 standard deviations of the
    /// inliers' noise.
    fn default() -> Self {
        Self::new(1.0, 1000)
    }
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit<M> {
    /// The final model: the least-squares refit when [`RansacParams::refit`] is on (and
    /// the inliers were not degenerate), else the best hypothesis.
    pub model: M,
    /// Indices of the points within the threshold of [`Fit::model`], ascending.
    pub inliers: Vec<usize>,
    /// The best hypothesis of the loop (after local optimisation, if on).
    pub hypothesis: M,
    /// Indices of its inliers, ascending.
    pub hypothesis_inliers: Vec<usize>,
    /// Number of iterations run (samples drawn).
    pub iterations: usize,
    /// The hypothesis' score: its inlier count for [`Scoring::InlierCount`], its cost
    /// `Σ min(r², d²)` for [`Scoring::Msac`].
    pub score: f64,
}

/// The inputs of [`trial_count`], named so that the two probabilities cannot be swapped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrialCount {
    /// The probability `p` that at least one sample is all inliers, in `[0, 1]`.
    pub confidence: f64,
    /// The inlier ratio `w`, in `[0, 1]`.
    pub inlier_ratio: f64,
    /// The minimal sample size `s`.
    pub sample_size: usize,
}

/// The number of trials after which, with probability `confidence`, at least one
/// minimal sample of `sample_size` points was all inliers, for an inlier ratio `w`:
///
/// $$ N = \left\lceil \frac{\log(1 - p)}{\log(1 - w^s)} \right\rceil. $$
///
/// Computed with `log1p` so that it stays accurate for tiny `wˢ`, and saturating at
/// `usize::MAX` where `N` is infinite or too large: `w = 0`, `p = 1` with `w < 1`, or a
/// `wˢ` that underflows. `w = 1` needs one trial (for `p > 0`) and `p = 0` none.
///
/// ```
/// use vesta_ransac::{trial_count, TrialCount};
/// // 50 % inliers, lines (s = 2), 99 %: ⌈log 0.01 / log 0.75⌉ = 17
/// let t = TrialCount { confidence: 0.99, inlier_ratio: 0.5, sample_size: 2 };
/// assert_eq!(trial_count(&t).unwrap(), 17);
/// assert_eq!(trial_count(&TrialCount { inlier_ratio: 0.0, ..t }).unwrap(), usize::MAX);
/// assert_eq!(trial_count(&TrialCount { inlier_ratio: 1.0, ..t }).unwrap(), 1);
/// assert_eq!(trial_count(&TrialCount { sample_size: 100_000, ..t }).unwrap(), usize::MAX);
/// ```
///
/// # Errors
/// [`RansacError::InvalidParameter`] for a `confidence` or `w` outside `[0, 1]` (NaN
/// included).
pub fn trial_count(inputs: &TrialCount) -> Result<usize> {
    let TrialCount { confidence, inlier_ratio, sample_size } = *inputs;
    if !(0.0..=1.0).contains(&confidence) {
        return Err(RansacError::InvalidParameter { what: "confidence", value: confidence });
    }
    if !(0.0..=1.0).contains(&inlier_ratio) {
        return Err(RansacError::InvalidParameter { what: "inlier ratio", value: inlier_ratio });
    }
    if confidence == 0.0 || sample_size == 0 {
        return Ok(usize::from(confidence > 0.0));
    }
    if inlier_ratio == 1.0 {
        return Ok(1);
    }
    if inlier_ratio == 0.0 || confidence == 1.0 {
        return Ok(usize::MAX);
    }
    // wˢ through logarithms: no overflow of s, underflow to 0 for huge s
    let ws = (sample_size as f64 * inlier_ratio.ln()).exp();
    if ws == 0.0 {
        return Ok(usize::MAX);
    }
    let n = ((-confidence).ln_1p() / (-ws).ln_1p()).ceil();
    // usize::MAX as f64 rounds up to 2⁶⁴: anything at or beyond it saturates
    Ok(if n.is_finite() && n < usize::MAX as f64 { (n as usize).max(1) } else { usize::MAX })
}

/// Runs RANSAC: draws minimal samples (uniformly, without replacement, from `rng`),
/// fits their models, scores each against every point and keeps the best, then
/// optionally refits. The same `rng` state gives the same result, bit for bit.
///
/// Returns `Ok(None)` when no hypothesis was found (every sample degenerate) or the best
/// has fewer than [`RansacParams::min_inliers`] inliers.
///
/// Hypotheses that can no longer beat the best are abandoned part-way through the
/// points (their count plus the points left cannot exceed the best, or their cost
/// already exceeds it); this changes only the time, never the result.
///
/// # Errors
/// [`RansacError::TooFewPoints`] for fewer points than a minimal sample,
/// [`RansacError::NonFinite`] for a point with a NaN or infinite coordinate,
/// [`RansacError::InvalidParameter`] for bad parameters.
pub fn ransac<E: Estimator, R: Rng + ?Sized>(
    estimator: &E,
    points: &[E::Point],
    params: &RansacParams,
    rng: &mut R,
) -> Result<Option<Fit<E::Model>>> {
    params.validate()?;
    let s = E::SAMPLE_SIZE;
    let n = points.len();
    if n < s.max(1) {
        return Err(RansacError::TooFewPoints { needed: s.max(1), got: n });
    }
    if let Some(index) = points.iter().position(|p| !p.is_finite()) {
        return Err(RansacError::NonFinite { index });
    }
    let t2 = params.threshold * params.threshold;
    let mut perm: Vec<usize> = (0..n).collect();
    let mut sample: Vec<E::Point> = Vec::with_capacity(s);
    let mut candidates: Vec<E::Model> = Vec::new();
    let mut best: Option<(E::Model, Consensus)> = None;
    let mut needed = params.max_iterations;
    let mut iterations = 0;
    while iterations < needed.min(params.max_iterations) {
        iterations += 1;
        // partial Fisher–Yates: the first s entries of perm become the sample
        for i in 0..s {
            let j = rng.random_range(i..n);
            perm.swap(i, j);
        }
        sample.clear();
        sample.extend(perm[..s].iter().map(|&i| points[i]));
        candidates.clear();
        estimator.fit_sample(&sample, &mut candidates);
        let mut improved = false;
        for model in candidates.drain(..) {
            let bound = best.as_ref().map(|(_, c)| *c);
            if let Some(c) = score(&model, points, t2, params.scoring, bound) {
                best = Some((model, c));
                improved = true;
            }
        }
        if improved {
            if params.local_optimization {
                best = best.map(|b| local_optimization(estimator, points, t2, params.scoring, b));
            }
            if let (Some(p), Some((_, c))) = (params.confidence, &best) {
                needed = trial_count(&TrialCount {
                    confidence: p,
                    inlier_ratio: c.inliers as f64 / n as f64,
                    sample_size: s,
                })?;
            }
        }
    }
    let Some((hypothesis, consensus)) = best else { return Ok(None) };
    let hypothesis_inliers = inlier_indices(&hypothesis, points, t2);
    let refitted = params
        .refit
        .then(|| estimator.refit(&hypothesis_inliers.iter().map(|&i| points[i]).collect::<Vec<_>>()))
        .flatten();
    let (model, inliers) = match refitted {
        Some(m) => {
            let inl = inlier_indices(&m, points, t2);
            (m, inl)
        }
        None => (hypothesis.clone(), hypothesis_inliers.clone()),
    };
    if inliers.len() < params.min_inliers {
        return Ok(None);
    }
    let score = match params.scoring {
        Scoring::InlierCount => consensus.inliers as f64,
        Scoring::Msac => consensus.cost,
    };
    Ok(Some(Fit { model, inliers, hypothesis, hypothesis_inliers, iterations, score }))
}

/// Points per block of the consensus scan, between the checks for abandoning.
const BLOCK: usize = 1024;

/// The consensus of `model`, or `None` as soon as it cannot beat `best`.
fn score<P, M: Model<P>>(
    model: &M,
    points: &[P],
    t2: f64,
    scoring: Scoring,
    best: Option<Consensus>,
) -> Option<Consensus> {
    let mut total = Consensus::default();
    let mut left = points.len();
    for block in points.chunks(BLOCK) {
        let c = model.consensus(block, t2);
        total.inliers += c.inliers;
        total.cost += c.cost;
        left -= block.len();
        if let Some(b) = best {
            let hopeless = match scoring {
                Scoring::InlierCount => total.inliers + left <= b.inliers,
                Scoring::Msac => total.cost >= b.cost,
            };
            if hopeless {
                return None;
            }
        }
    }
    Some(total)
}

fn better(a: Consensus, b: Consensus, scoring: Scoring) -> bool {
    match scoring {
        Scoring::InlierCount => a.inliers > b.inliers,
        Scoring::Msac => a.cost < b.cost,
    }
}

/// Iterated least-squares refits of a new best hypothesis on its inliers, kept while
/// they score better.
fn local_optimization<E: Estimator>(
    estimator: &E,
    points: &[E::Point],
    t2: f64,
    scoring: Scoring,
    mut best: (E::Model, Consensus),
) -> (E::Model, Consensus) {
    for _ in 0..4 {
        let members: Vec<E::Point> =
            points.iter().filter(|p| best.0.squared_residual(p) <= t2).copied().collect();
        let Some(m) = estimator.refit(&members) else { break };
        let c = m.consensus(points, t2);
        if !better(c, best.1, scoring) {
            break;
        }
        best = (m, c);
    }
    best
}

fn inlier_indices<P, M: Model<P>>(model: &M, points: &[P], t2: f64) -> Vec<usize> {
    (0..points.len()).filter(|&i| model.squared_residual(&points[i]) <= t2).collect()
}

/// Sequential RANSAC: fits a model, removes its inliers, and repeats on the rest, to
/// extract several models (several lines from edge pixels, say). Stops after
/// `max_models`, when fewer points than a sample are left, or when a run finds no
/// consensus with at least [`RansacParams::min_inliers`] inliers (set it: with the
/// default 0 every run succeeds until the points run out). Indices in the results refer
/// to `points`.
///
/// # Errors
/// As [`ransac`].
pub fn sequential<E: Estimator, R: Rng + ?Sized>(
    estimator: &E,
    points: &[E::Point],
    params: &RansacParams,
    max_models: usize,
    rng: &mut R,
) -> Result<Vec<Fit<E::Model>>> {
    if points.len() < E::SAMPLE_SIZE {
        return Err(RansacError::TooFewPoints { needed: E::SAMPLE_SIZE, got: points.len() });
    }
    let mut left: Vec<usize> = (0..points.len()).collect();
    let mut fits = Vec::new();
    while fits.len() < max_models && left.len() >= E::SAMPLE_SIZE.max(1) {
        let subset: Vec<E::Point> = left.iter().map(|&i| points[i]).collect();
        let Some(mut fit) = ransac(estimator, &subset, params, rng)? else { break };
        if fit.inliers.is_empty() {
            break;
        }
        let remove: Vec<bool> = {
            let mut r = vec![false; left.len()];
            for &i in &fit.inliers {
                r[i] = true;
            }
            r
        };
        for v in [&mut fit.inliers, &mut fit.hypothesis_inliers] {
            for i in v.iter_mut() {
                *i = left[*i];
            }
        }
        left = left.iter().zip(&remove).filter(|(_, r)| !**r).map(|(&i, _)| i).collect();
        fits.push(fit);
    }
    Ok(fits)
}
