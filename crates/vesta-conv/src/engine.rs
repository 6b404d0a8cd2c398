//! The filtering engine: correlation of one band of output rows, streaming the input
//! through a ring of border-extended rows (whole rows while the ring fits in L2, else
//! column strips sized so that it stays in L1), with SIMD row kernels chosen at run time.
//!
//! Every output pixel is a sum accumulated from `0.0` in one fixed order whatever the
//! path: the vector lanes, the scalar tail, every SIMD level the CPU offers, every
//! strip, rows read in place or through the ring, and every split of the rows across
//! threads. Each step is a fused multiply-add
//! (`f32::mul_add`: one rounding, the same on every platform; emulated where the CPU
//! lacks FMA), so results are bitwise reproducible across machines and thread counts.
//! The order is: for a 2-D kernel, one partial sum per tap row over its columns (fused,
//! from 0), the rows then added top to bottom; for a 1-D kernel, the taps in order; and
//! for a symmetric 1-D kernel of `2r + 1` taps, `Σ_{k<r} w[k]·(p[k] + p[2r−k])` then
//! `+ w[r]·p[r]`.

use crate::border::{Border, Source};
use crate::images::{ImageView, Pixel};
use crate::out::{OutRow, PushRow};
use crate::ring::{RowRing, RowsView};
use std::borrow::Cow;
use std::ops::Range;

/// Whether the kernel is flipped (convolution) or not (correlation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Convolve,
    Correlate,
}

/// The taps the engine correlates with, already flipped for a convolution.
pub enum Taps<'k> {
    Full { w: Cow<'k, [f32]>, kh: usize, kw: usize },
    Separable { c: Cow<'k, [f32]>, r: Cow<'k, [f32]> },
}

/// Where the engine writes a band's output rows.
pub(crate) trait RowSink {
    /// Hands `fill` the pixels `strip` of the band's row `k` to write, and keeps them.
    fn write(&mut self, k: usize, strip: Range<usize>, fill: impl FnOnce(&mut OutRow<'_>));
    /// Hands `fill` the pixels `strip` of the band's rows `k .. k + N` to write together.
    fn write_rows<const N: usize>(
        &mut self,
        k: usize,
        strip: Range<usize>,
        fill: impl FnOnce(&mut [OutRow<'_>; N]),
    );
    /// `true` if the sink needs whole rows, in order (the caller has checked with
    /// [`whole_rows_fit`] that the engine streams them).
    fn whole_rows(&self) -> bool {
        false
    }
}

/// A band held in a slice of `cols`-pixel rows (the `_into` calls, and each thread's band).
pub(crate) struct SliceRows<'o> {
    pub(crate) out: &'o mut [f32],
    pub(crate) cols: usize,
}

impl RowSink for SliceRows<'_> {
    #[inline]
    fn write(&mut self, k: usize, strip: Range<usize>, fill: impl FnOnce(&mut OutRow<'_>)) {
        let o = k * self.cols;
        fill(&mut OutRow::new(&mut self.out[o + strip.start..o + strip.end]));
    }

    #[inline]
    fn write_rows<const N: usize>(
        &mut self,
        k: usize,
        strip: Range<usize>,
        fill: impl FnOnce(&mut [OutRow<'_>; N]),
    ) {
        let cols = self.cols.max(1);
        let mut rows = self.out[k * self.cols..(k + N) * self.cols].chunks_exact_mut(cols);
        fill(&mut std::array::from_fn(|_| OutRow::new(&mut rows.next().expect("N rows")[strip.clone()])));
    }
}

/// Whole rows written in order into a new image (the allocating calls) or into one
/// thread's band of it: the kernels store each row straight into the image's memory,
/// which is never zero-filled first ([`ImageBuilder`]). Only for taps and widths the
/// engine streams as whole rows ([`whole_rows_fit`]).
pub(crate) struct AppendRows<'b, B: PushRow>(pub(crate) &'b mut B);

impl<B: PushRow> RowSink for AppendRows<'_, B> {
    #[inline]
    fn write(&mut self, _k: usize, strip: Range<usize>, fill: impl FnOnce(&mut OutRow<'_>)) {
        debug_assert_eq!(strip, 0..self.0.cols(), "whole rows, in order");
        self.0.push_row(fill);
    }

    #[inline]
    fn write_rows<const N: usize>(
        &mut self,
        _k: usize,
        strip: Range<usize>,
        fill: impl FnOnce(&mut [OutRow<'_>; N]),
    ) {
        debug_assert_eq!(strip, 0..self.0.cols(), "whole rows, in order");
        self.0.push_rows(fill);
    }

    fn whole_rows(&self) -> bool {
        true
    }
}

/// Whether a ring of `ring_rows` whole rows of `cols + extra` values stays within
/// [`WHOLE_ROW_RING_VALUES`]: then the engine streams whole rows (one strip per row).
/// Tests can force strips (`FORCE_STRIPS`) for every caller at once: the strips, the
/// allocating calls' choice of sink, the separable blocks.
fn whole_rows_fit_ring(cols: usize, ring_rows: usize, extra: usize) -> bool {
    #[cfg(test)]
    if FORCE_STRIPS.with(std::cell::Cell::get) {
        return false;
    }
    ring_rows.checked_mul(cols.saturating_add(extra)).is_some_and(|v| v <= WHOLE_ROW_RING_VALUES)
}

/// The ring's rows and extra columns per row for `taps` on a `cols`-pixel image (what
/// [`correlate_band`] and [`separable_band`] ask [`strips`] for).
fn ring_shape(taps: &Taps<'_>, cols: usize) -> (usize, usize) {
    match taps {
        Taps::Full { kh, kw, .. } => (*kh, *kw - 1),
        Taps::Separable { c, r } => (c.len() + separable_block(cols, c.len(), r.len()), r.len() - 1),
    }
}

/// Output rows per block of the vertical pass of a `kh × kw` separable filter on a
/// `cols`-pixel image: [`V_ROWS`], except where the ring of whole rows would then
/// outgrow [`WHOLE_ROW_RING_VALUES`] but fits with one (whole rows beat strips more
/// than blocks gain).
fn separable_block(cols: usize, kh: usize, kw: usize) -> usize {
    #[cfg(test)]
    if FORCE_ONE_ROW.with(std::cell::Cell::get) {
        return 1;
    }
    let fits = |block: usize| whole_rows_fit_ring(cols, kh + block, kw - 1);
    if !fits(V_ROWS) && fits(1) { 1 } else { V_ROWS }
}

/// Whether the engine streams whole rows of a `cols`-pixel image for `taps` (so that
/// [`AppendRows`] can take them).
pub(crate) fn whole_rows_fit(taps: &Taps<'_>, cols: usize) -> bool {
    let (ring_rows, extra) = ring_shape(taps, cols);
    whole_rows_fit_ring(cols, ring_rows, extra)
}

/// The largest ring of whole rows, in `f32` values (384 KiB): within a 512 KiB L2 with
/// room for the rows streaming in and out. Measured on this project's machines, rows
/// streamed whole through L2 beat L1-sized column strips (which re-read their overlap and
/// break the hardware prefetcher's streams): σ = 2 at 4K in 23 ms against 37 to 43 ms.
/// Rings beyond it fall back to strips.
const WHOLE_ROW_RING_VALUES: usize = 96 * 1024;

/// Runs the engine on output rows `rows`, writing the band into `out`.
pub(crate) fn run_band<P: Pixel>(
    image: ImageView<'_, P>,
    taps: &Taps<'_>,
    border: Border,
    rows: Range<usize>,
    out: &mut impl RowSink,
) {
    // f32 input under the unrolled 2-D kernels is read in place (no ring of copies)
    #[cfg(test)]
    let ring = FORCE_RING.with(std::cell::Cell::get);
    #[cfg(not(test))]
    let ring = false;
    let in_place = P::as_f32(image.data())
        .filter(|_| !ring)
        .map(|d| ImageView::new(image.rows(), image.cols(), d).expect("same shape"));
    match (taps, in_place) {
        (Taps::Full { w, kh: 3, kw: 3 }, Some(img)) => {
            correlate_band_direct(img, w, border, rows, out, direct_row_3x3);
        }
        (Taps::Full { w, kh: 5, kw: 5 }, Some(img)) => {
            correlate_band_direct(img, w, border, rows, out, direct_row_5x5);
        }
        (Taps::Full { w, kh, kw }, _) => correlate_band(image, w, *kh, *kw, border, rows, out),
        (Taps::Separable { c, r }, _) => separable_band(image, c, r, border, rows, out),
    }
}

/// Rows per band: enough bands for load balance, each long enough to amortise the ring.
#[cfg(feature = "rayon")]
pub(crate) fn band_rows(rows: usize, kh: usize) -> usize {
    let threads = rayon::current_num_threads().max(1);
    // whole blocks of the separable vertical pass, so that only the last band ends in
    // rows computed one by one
    (rows.div_ceil(4 * threads)).max(4 * kh).max(16).next_multiple_of(V_ROWS)
}

/// Runs the engine over bands of output rows on rayon's threads.
#[cfg(feature = "rayon")]
pub(crate) fn run_bands<P: Pixel>(
    image: ImageView<'_, P>,
    taps: &Taps<'_>,
    border: Border,
    kh: usize,
    out: &mut [f32],
) {
    let cols = image.cols();
    let band = band_rows(image.rows(), kh);
    use rayon::prelude::*;
    out.par_chunks_mut(band * cols).enumerate().for_each(|(b, chunk)| {
        let start = b * band;
        run_band(image, taps, border, start..start + chunk.len() / cols, &mut SliceRows { out: chunk, cols });
    });
}

/// Output pixels per vector chunk of the 1-D passes: 32 `f32`, two AVX-512 or four AVX2
/// registers of independent accumulators. LLVM keeps them in registers across the tap
/// loop; with 64 it kept them on the stack, a load and a store around every fused
/// multiply-add (σ = 2: 5–10 % slower in the horizontal pass).
const LANES: usize = 32;

/// Output pixels per vector chunk of the 2-D kernels, which keep one accumulator per
/// tap row (up to 5 rows × 2 AVX-512 registers) and add the rows at the end.
const LANES_2D: usize = crate::ring::ROW_CHUNK;

#[cfg(test)]
thread_local! {
    /// Tests set it to stream L1 strips where whole rows would fit, so that the two
    /// layouts can be compared bit for bit.
    pub(crate) static FORCE_STRIPS: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

#[cfg(test)]
thread_local! {
    /// Tests set it to stream `f32` rows through the ring where they would be read in
    /// place, so that the two can be compared bit for bit.
    pub(crate) static FORCE_RING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

#[cfg(test)]
thread_local! {
    /// Tests set it to run the vertical pass of separable filters one row at a time,
    /// so that it can be compared bit for bit with blocks of [`V_ROWS`] rows.
    pub(crate) static FORCE_ONE_ROW: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Budget for the ring of rows in flight, in bytes: most of a 32–48 KiB L1 data cache.
const RING_BYTES: usize = 32 * 1024;

/// Column strips `[y0, y1)` covering `0..cols`: one strip of whole rows when a ring of
/// `ring_rows` whole rows fits [`WHOLE_ROW_RING_VALUES`], else strips each at most as wide
/// as [`RING_BYTES`] allows for `ring_rows` rows of `strip + extra` floats (but at least
/// 256).
fn strips(cols: usize, ring_rows: usize, extra: usize) -> impl Iterator<Item = Range<usize>> {
    let fit = (RING_BYTES / 4 / ring_rows).saturating_sub(extra) / LANES * LANES;
    let whole = whole_rows_fit_ring(cols, ring_rows, extra);
    let width = if whole { cols.max(1) } else { fit.max(256) };
    (0..cols.div_ceil(width)).map(move |s| s * width..((s + 1) * width).min(cols))
}

/// Correlates the rows `rows` of the output with the `kh × kw` taps `w` (row-major,
/// centre at `(kh/2, kw/2)`): `out(x, y) = Σ_a Σ_b w[a][b] · I(x + a − kh/2, y + b − kw/2)`,
/// reading outside pixels by `border`. `out` holds the band, `rows.len() · cols` pixels.
pub(crate) fn correlate_band<P: Pixel>(
    src: ImageView<'_, P>,
    w: &[f32],
    kh: usize,
    kw: usize,
    border: Border,
    rows: Range<usize>,
    out: &mut impl RowSink,
) {
    let cols = src.cols();
    let rx = (kw / 2) as isize;
    debug_assert!(
        !out.whole_rows() || whole_rows_fit_ring(cols, kh, kw - 1),
        "whole rows asked for, strips given"
    );
    for strip in strips(cols, kh, kw - 1) {
        let width = strip.len() + kw - 1;
        let mut ring = RowRing::new(kh, width).expect("the kernel fits the image: the ring is bounded");
        let seg_start = strip.start as isize - rx;
        for (k, x) in rows.clone().enumerate() {
            let rows = ring
                .advance(x as isize - (kh / 2) as isize, |v, buf| extend_row(src, border, v, seg_start, buf));
            out.write(k, strip.clone(), |o| correlate_row(rows, w, kh, kw, o));
        }
    }
}

/// The 2-D correlation of the output rows `rows` reading the input rows in place, for
/// `f32` input and the unrolled 3x3 and 5x5 kernels: no ring of border-extended copies
/// (a row outside the image under a constant rule reads a row of the constant), which
/// measured 1.2–1.35x faster for the 3x3 kernels at 1080p and 4K. Each pixel is the sum
/// of [`correlate_band`] in its order, so the bits are the same.
fn correlate_band_direct<const KH: usize>(
    src: ImageView<'_>,
    w: &[f32],
    border: Border,
    rows: Range<usize>,
    out: &mut impl RowSink,
    row_fn: fn([&[f32]; KH], &[f32], Border, &mut OutRow<'_>),
) {
    let cols = src.cols();
    let constant = vec![border.constant(); cols];
    for (k, x) in rows.enumerate() {
        let tap: [&[f32]; KH] = std::array::from_fn(|a| {
            match border.source(x as isize + a as isize - (KH / 2) as isize, src.rows()) {
                Source::Pixel(p) => src.row(p),
                Source::Value(_) => &constant[..],
            }
        });
        out.write(k, 0..cols, |o| row_fn(tap, w, border, o));
    }
}

vesta_linalg::simd_fn! {
    /// One output row of a 3x3 correlation read from the rows in place: [`direct_row`].
    fn direct_row_3x3(tap: [&[f32]; 3], w: &[f32], border: Border, out: &mut OutRow<'_>) {
        direct_row::<3, 3>(tap, w, border, out);
    }
}

vesta_linalg::simd_fn! {
    /// One output row of a 5x5 correlation read from the rows in place: [`direct_row`].
    fn direct_row_5x5(tap: [&[f32]; 5], w: &[f32], border: Border, out: &mut OutRow<'_>) {
        direct_row::<5, 5>(tap, w, border, out);
    }
}

/// One output row of a `KH × KW` correlation from the tap rows in place: the columns at
/// least `KW/2` from both edges in vector chunks straight from the rows, the others one
/// by one through the border rule, each in the order of [`fixed`].
#[inline(always)]
fn direct_row<const KH: usize, const KW: usize>(
    tap: [&[f32]; KH],
    w: &[f32],
    border: Border,
    out: &mut OutRow<'_>,
) {
    let w: [[f32; KW]; KH] = std::array::from_fn(|a| std::array::from_fn(|b| w[a * KW + b]));
    let n = out.len();
    let rx = KW / 2;
    let inner = n.saturating_sub(2 * rx);
    if inner < LANES_2D {
        for y in 0..n {
            out.set(y, edge_pixel(&tap, &w, border, n, y));
        }
        return;
    }
    for y in 0..rx {
        out.set(y, edge_pixel(&tap, &w, border, n, y));
    }
    let (chunks, _) = chunk_plan::<LANES_2D>(inner);
    for c in chunks {
        // output column rx + c reads columns c .. c + KW − 1 + LANES_2D of each tap row
        let mut total = row_partial::<KW>(tap[0], &w[0], c);
        for a in 1..KH {
            let part = row_partial::<KW>(tap[a], &w[a], c);
            for l in 0..LANES_2D {
                total[l] += part[l];
            }
        }
        out.put(rx + c, &total);
    }
    for y in n - rx..n {
        out.set(y, edge_pixel(&tap, &w, border, n, y));
    }
}

/// Output pixel `y` of a row of [`direct_row`] (`n` pixels) through the border rule, in the order of
/// [`fixed`]. A function, inlined into each SIMD version, where `mul_add` is one
/// instruction: as a closure it stayed out of line and called the C library's `fmaf`
/// (6 % of the 3x3 kernel's time, for the two edge pixels of each row).
#[inline(always)]
fn edge_pixel<const KH: usize, const KW: usize>(
    tap: &[&[f32]; KH],
    w: &[[f32; KW]; KH],
    border: Border,
    n: usize,
    y: usize,
) -> f32 {
    let rx = KW / 2;
    let mut acc = [0.0f32; KH];
    for a in 0..KH {
        for b in 0..KW {
            let c = y as isize + b as isize - rx as isize;
            let v = if (0..n as isize).contains(&c) {
                tap[a][c as usize]
            } else {
                match border.map_index(c, n) {
                    Some(m) => tap[a][m],
                    None => border.constant(),
                }
            };
            acc[a] = w[a][b].mul_add(v, acc[a]);
        }
    }
    acc[1..].iter().fold(acc[0], |t, s| t + s)
}

/// The separable form: `out(x, y) = Σ_a c[a] · h(x + a − kh/2, y)` with the horizontal
/// pass `h(x, y) = Σ_b r[b] · I(x, y + b − kw/2)`, both under `border`. The ring holds the
/// `kh` horizontally filtered rows in flight, so each input row is filtered once per strip.
pub(crate) fn separable_band<P: Pixel>(
    src: ImageView<'_, P>,
    c: &[f32],
    r: &[f32],
    border: Border,
    rows: Range<usize>,
    out: &mut impl RowSink,
) {
    let cols = src.cols();
    let (kh, kw) = (c.len(), r.len());
    let (c_sym, r_sym) = (symmetric(c), symmetric(r));
    let rx = (kw / 2) as isize;
    let most = separable_block(cols, kh, kw);
    debug_assert!(
        !out.whole_rows() || whole_rows_fit_ring(cols, kh + most, kw - 1),
        "whole rows asked for, strips given"
    );
    for strip in strips(cols, kh + most, kw - 1) {
        // the kh rows of one output row and the most − 1 rows below them
        let mut ring =
            RowRing::new(kh + most - 1, strip.len()).expect("the kernel fits the image: the ring is bounded");
        let mut extended = vec![0.0; strip.len() + kw - 1];
        let seg_start = strip.start as isize - rx;
        // whole f32 rows wider than the taps are filtered in place (no copy of the row)
        #[cfg(test)]
        let ring_only = FORCE_RING.with(std::cell::Cell::get);
        #[cfg(not(test))]
        let ring_only = false;
        let in_place = strip.len() == cols && cols > kw && !ring_only;
        let mut k = 0;
        while k < rows.len() {
            let x = rows.start + k;
            // blocks of `most` output rows; the last rows of the band one by one
            let block = if rows.len() - k >= most { most } else { 1 };
            // the window below holds rows up to x + kh/2 + most − 1; the next step adds the
            // `block` rows after it (without blocks, the row after that, as it always did)
            for ahead in 0..block {
                prefetch_segment(src, x + kh / 2 + most + ahead + usize::from(most == 1), strip.clone());
            }
            let window = ring.advance(x as isize - (kh / 2) as isize, |v, buf| {
                let row = match border.source(v, src.rows()) {
                    Source::Pixel(p) if in_place => P::as_f32(src.row(p)),
                    _ => None,
                };
                if let Some(row) = row {
                    horizontal_in_place(row, border, r, r_sym, buf, &mut extended);
                } else {
                    extend_row(src, border, v, seg_start, &mut extended);
                    horizontal_1d(&extended, r, r_sym, buf);
                }
            });
            if block == V_ROWS {
                out.write_rows(k, strip.clone(), |o| vertical_1d_block(window, c, c_sym, o));
            } else {
                out.write(k, strip.clone(), |o| vertical_1d(window.rows(0, kh), c, c_sym, o));
            }
            k += block;
        }
    }
}

/// The horizontal pass of a whole `f32` row read in place, for taps `w` shorter than the
/// row: the columns at least `w.len()/2` from both edges straight from `row`, the edge
/// columns from copies of the row's ends extended by `border` (in `edge`, at least
/// `3·(w.len()/2)` long). Each pixel is the sum of [`horizontal_1d`] over the extended
/// row, in its order, so the bits are those of filtering a copy; saving the copy made
/// σ = 2 6 % faster at 1080p and 4K (interleaved in one process, 40 rounds).
fn horizontal_in_place(row: &[f32], border: Border, w: &[f32], sym: bool, out: &mut [f32], edge: &mut [f32]) {
    let (n, rx) = (row.len(), w.len() / 2);
    debug_assert!(n > 2 * rx && out.len() == n && edge.len() >= 3 * rx);
    horizontal_1d(row, w, sym, &mut out[rx..n - rx]);
    // output column y reads columns y − rx ..= y + rx
    let seg = &mut edge[..3 * rx];
    border.extend(row, -(rx as isize), seg);
    horizontal_1d(seg, w, sym, &mut out[..rx]);
    border.extend(row, (n - 2 * rx) as isize, seg);
    horizontal_1d(seg, w, sym, &mut out[n - rx..]);
}

/// Output rows that the vertical pass of a separable filter computes together, chunk by
/// chunk: the `kh + V_ROWS − 1` ring rows they read are loaded from L2 once per chunk
/// and then from L1, where one row at a time loaded each of its `kh` rows from L2
/// (σ = 2 at 1080p: 2.2 ms of 4.1 in the vertical pass).
const V_ROWS: usize = 8;

/// Asks the CPU to start loading the columns `cols` of input row `x` (if it exists),
/// which a strip will need two rows from now: consecutive rows of a strip lie a whole
/// image row apart, a stride the hardware prefetchers do not follow across pages.
#[inline(always)]
fn prefetch_segment<P: Pixel>(src: ImageView<'_, P>, x: usize, cols: Range<usize>) {
    #[cfg(target_arch = "x86_64")]
    if x < src.rows() {
        let row = &src.row(x)[cols];
        // one hint per 64-byte line
        for line in row.chunks((64 / std::mem::size_of::<P>()).max(1)) {
            // SAFETY: prefetching is a hint; the pointer is in bounds and is never dereferenced
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(line.as_ptr().cast());
            };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (src, x, cols);
}

/// `true` if the taps read the same both ways, so that pairs can be added before the
/// multiply (Gaussian and box kernels).
pub(crate) fn symmetric(w: &[f32]) -> bool {
    w.len() % 2 == 1 && (3..=2 * MAX_FIXED_RADIUS + 1).contains(&w.len()) && w.iter().eq(w.iter().rev())
}

/// Fills `buf` with positions `start .. start + buf.len()` of input row `v` (any integer;
/// outside rows and columns are read by `border`).
pub(crate) fn extend_row<P: Pixel>(
    src: ImageView<'_, P>,
    border: Border,
    v: isize,
    start: isize,
    buf: &mut [f32],
) {
    match border.source(v, src.rows()) {
        Source::Pixel(p) => border.extend(src.row(p), start, buf),
        // a row wholly outside the image under a constant rule: every pixel is the constant
        Source::Value(value) => buf.fill(value),
    }
}

/// Where the vector chunks of a row of `n` pixels start, and which pixels are left to
/// the scalar loop: full chunks of `LANES` pixels, then the tail as one more chunk ending
/// at the last pixel (recomputing a few pixels, identically), or, on rows shorter than a
/// chunk, every pixel by the scalar loop.
#[inline(always)]
fn chunk_plan<const L: usize>(n: usize) -> (impl Iterator<Item = usize>, Range<usize>) {
    let full = n / L;
    let overlap = (!n.is_multiple_of(L) && n >= L).then(|| n - L);
    let scalar = if n < L { 0..n } else { n..n };
    ((0..full).map(|c| c * L).chain(overlap), scalar)
}

/// A lane-chunk of `src` starting at `at`.
#[inline(always)]
fn lanes<const L: usize>(src: &[f32], at: usize) -> &[f32; L] {
    src[at..at + L].try_into().expect("chunk in range")
}

vesta_linalg::simd_fn! {
    /// One output row of a 2-D correlation:
    /// `out[y] = Σ_a Σ_b w[a·kw + b] · buf[starts[a] + y + b]`, where tap row `a` is a buffer
    /// of `width = out.len() + kw − 1` pixels.
    fn correlate_row(rows: RowsView<'_>, w: &[f32], kh: usize, kw: usize, out: &mut OutRow<'_>) {
        debug_assert_eq!(rows.width(), out.len() + kw - 1);
        let tap_row = |a: usize| rows.row(a);
        match (kh, kw) {
            (3, 3) => fixed::<3, 3>(std::array::from_fn(tap_row), w, out),
            (5, 5) => fixed::<5, 5>(std::array::from_fn(tap_row), w, out),
            _ => dynamic(rows, w, kh, kw, out),
        }
    }
}

/// Row kernel for a kernel size known at compile time: the tap loops unroll, and each
/// tap row has its own accumulator, `s_a = Σ_b w[a][b]·p[a][b]` (fused, from 0), so that
/// the chains run in parallel; the rows are then added in order, `((s_0 + s_1) + s_2)…`.
#[inline(always)]
fn fixed<const KH: usize, const KW: usize>(rows: [&[f32]; KH], w: &[f32], out: &mut OutRow<'_>) {
    let w: [[f32; KW]; KH] = std::array::from_fn(|a| std::array::from_fn(|b| w[a * KW + b]));
    let (chunks, scalar) = chunk_plan::<LANES_2D>(out.len());
    for y in chunks {
        let mut total = row_partial::<KW>(rows[0], &w[0], y);
        for a in 1..KH {
            let part = row_partial::<KW>(rows[a], &w[a], y);
            for l in 0..LANES_2D {
                total[l] += part[l];
            }
        }
        out.put(y, &total);
    }
    for y in scalar {
        let mut acc = [0.0f32; KH];
        for a in 0..KH {
            for b in 0..KW {
                acc[a] = w[a][b].mul_add(rows[a][y + b], acc[a]);
            }
        }
        out.set(y, acc[1..].iter().fold(acc[0], |t, s| t + s));
    }
}

/// The partial sum of one tap row over a chunk: `Σ_b w[b]·row[y + b + l]`, fused, from 0.
#[inline(always)]
fn row_partial<const KW: usize>(row: &[f32], w: &[f32; KW], y: usize) -> [f32; LANES_2D] {
    let mut acc = [0.0f32; LANES_2D];
    for b in 0..KW {
        let s = lanes::<LANES_2D>(row, y + b);
        for l in 0..LANES_2D {
            acc[l] = w[b].mul_add(s[l], acc[l]);
        }
    }
    acc
}

/// Row kernel for any kernel size, in the order of [`fixed`]: per tap row a partial
/// sum from 0, the rows added in order.
#[inline(always)]
fn dynamic(rows: RowsView<'_>, w: &[f32], kh: usize, kw: usize, out: &mut OutRow<'_>) {
    let tap_row = |a: usize| rows.row(a);
    let (chunks, scalar) = chunk_plan::<LANES_2D>(out.len());
    for y in chunks {
        let mut total = [0.0f32; LANES_2D];
        for a in 0..kh {
            let row = tap_row(a);
            let mut acc = [0.0f32; LANES_2D];
            for (b, &wt) in w[a * kw..(a + 1) * kw].iter().enumerate() {
                let s = lanes::<LANES_2D>(row, y + b);
                for l in 0..LANES_2D {
                    acc[l] = wt.mul_add(s[l], acc[l]);
                }
            }
            if a == 0 {
                total = acc;
            } else {
                for l in 0..LANES_2D {
                    total[l] += acc[l];
                }
            }
        }
        out.put(y, &total);
    }
    for y in scalar {
        let mut total = 0.0f32;
        for a in 0..kh {
            let row = tap_row(a);
            let mut acc = 0.0f32;
            for b in 0..kw {
                acc = w[a * kw + b].mul_add(row[y + b], acc);
            }
            total = if a == 0 { acc } else { total + acc };
        }
        out.set(y, total);
    }
}

/// Taps per 1-D pass up to which the kernels are compiled for a fixed size (radius 12:
/// a Gaussian up to σ = 3 with the default truncation); longer kernels take the dynamic path.
const MAX_FIXED_RADIUS: usize = 12;

vesta_linalg::simd_fn! {
    /// One row of the horizontal 1-D pass: `out[y] = Σ_b w[b] · src[y + b]`, with
    /// `src.len() = out.len() + w.len() − 1`.
    pub(crate) fn horizontal_1d(src: &[f32], w: &[f32], sym: bool, out: &mut [f32]) {
        let out = &mut OutRow::new(out);
        macro_rules! dispatch {
            ($($r:literal),*) => {
                // the radius of an odd tap count; an even count (the public 1-D passes take
                // any) has no unrolled form and runs the dynamic kernel
                match (sym, (w.len() % 2 == 1).then_some(w.len() / 2)) {
                    $((true, Some($r)) => h_sym::<$r>(src, w, out),)*
                    (false, Some(1)) => fixed::<1, 3>([src], w, out),
                    (false, Some(2)) => fixed::<1, 5>([src], w, out),
                    _ => dynamic(RowsView::single(src), w, 1, w.len(), out),
                }
            };
        }
        dispatch!(1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12);
    }
}

vesta_linalg::simd_fn! {
    /// One row of the vertical 1-D pass: `out[y] = Σ_a w[a] · buf[starts[a] + y]`.
    pub(crate) fn vertical_1d(rows: RowsView<'_>, w: &[f32], sym: bool, out: &mut OutRow<'_>) {
        vertical_rows::<1>(rows, w, sym, std::array::from_mut(out));
    }
}

vesta_linalg::simd_fn! {
    /// [`V_ROWS`] consecutive rows of the vertical 1-D pass, output row `i` reading the
    /// window's rows `i .. i + w.len()`, each as [`vertical_1d`].
    fn vertical_1d_block(rows: RowsView<'_>, w: &[f32], sym: bool, out: &mut [OutRow<'_>; V_ROWS]) {
        vertical_rows::<V_ROWS>(rows, w, sym, out);
    }
}

/// `N` consecutive rows of the vertical 1-D pass: symmetric taps by [`v_sym`], chunk by
/// chunk across the rows; other taps row by row.
#[inline(always)]
fn vertical_rows<const N: usize>(rows: RowsView<'_>, w: &[f32], sym: bool, out: &mut [OutRow<'_>; N]) {
    let kh = w.len();
    macro_rules! dispatch {
        ($($r:literal),*) => {
            match (sym, (kh % 2 == 1).then_some(kh / 2)) {
                $((true, Some($r)) => v_sym::<$r, N>(rows, w, out),)*
                _ => for (i, out) in out.iter_mut().enumerate() {
                    let rows = rows.rows(i, kh);
                    let row = |a: usize| &rows.row(a)[..out.len()];
                    match (kh % 2 == 1).then_some(kh / 2) {
                        Some(1) => fixed::<3, 1>(std::array::from_fn(row), w, out),
                        Some(2) => fixed::<5, 1>(std::array::from_fn(row), w, out),
                        _ => dynamic(rows, w, kh, 1, out),
                    }
                },
            }
        };
    }
    dispatch!(1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12);
}

/// Horizontal pass with symmetric taps of radius `R`: mirrored pairs are added first,
/// `out[y] = Σ_{k<R} w[k]·(src[y+k] + src[y+2R−k]) + w[R]·src[y+R]`.
#[inline(always)]
fn h_sym<const R: usize>(src: &[f32], w: &[f32], out: &mut OutRow<'_>) {
    let w: [f32; MAX_FIXED_RADIUS + 1] = std::array::from_fn(|k| if k <= R { w[k] } else { 0.0 });
    let (chunks, scalar) = chunk_plan::<LANES>(out.len());
    for y in chunks {
        let win = &src[y..y + LANES + 2 * R];
        let mut acc = [0.0f32; LANES];
        for k in 0..R {
            let (p, q) = (lanes::<LANES>(win, k), lanes::<LANES>(win, 2 * R - k));
            for l in 0..LANES {
                acc[l] = w[k].mul_add(p[l] + q[l], acc[l]);
            }
        }
        let c = lanes::<LANES>(win, R);
        for l in 0..LANES {
            acc[l] = w[R].mul_add(c[l], acc[l]);
        }
        out.put(y, &acc);
    }
    for y in scalar {
        let mut acc = 0.0f32;
        for k in 0..R {
            acc = w[k].mul_add(src[y + k] + src[y + 2 * R - k], acc);
        }
        acc = w[R].mul_add(src[y + R], acc);
        out.set(y, acc);
    }
}

/// Vertical pass with symmetric taps of radius `R` for `N` output rows, row `i` over the
/// window's rows `i ..= i + 2R`, in the same order as [`h_sym`]. The rows are computed
/// chunk by chunk together, so that the rows they share are loaded from L1.
#[inline(always)]
fn v_sym<const R: usize, const N: usize>(rows: RowsView<'_>, w: &[f32], out: &mut [OutRow<'_>; N]) {
    let w: [f32; MAX_FIXED_RADIUS + 1] = std::array::from_fn(|k| if k <= R { w[k] } else { 0.0 });
    let n = out[0].len();
    // tap rows of output row i, padded with empty slices beyond 2R
    let taps: [[&[f32]; 2 * MAX_FIXED_RADIUS + 1]; N] = std::array::from_fn(|i| {
        std::array::from_fn(|a| if a < 2 * R + 1 { &rows.row(i + a)[..n] } else { &[][..] })
    });
    let (chunks, scalar) = chunk_plan::<LANES>(n);
    for y in chunks {
        for (rows, out) in taps.iter().zip(out.iter_mut()) {
            let mut acc = [0.0f32; LANES];
            for k in 0..R {
                let (p, q) = (lanes::<LANES>(rows[k], y), lanes::<LANES>(rows[2 * R - k], y));
                for l in 0..LANES {
                    acc[l] = w[k].mul_add(p[l] + q[l], acc[l]);
                }
            }
            let c = lanes::<LANES>(rows[R], y);
            for l in 0..LANES {
                acc[l] = w[R].mul_add(c[l], acc[l]);
            }
            out.put(y, &acc);
        }
    }
    for y in scalar {
        for (rows, out) in taps.iter().zip(out.iter_mut()) {
            let mut acc = 0.0f32;
            for k in 0..R {
                acc = w[k].mul_add(rows[k][y] + rows[2 * R - k][y], acc);
            }
            acc = w[R].mul_add(rows[R][y], acc);
            out.set(y, acc);
        }
    }
}
