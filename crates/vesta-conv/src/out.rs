//! Writing outputs once: [`OutRow`], the row a kernel writes, and [`ImageBuilder`], an
//! image built row by row in memory that is never zero-filled first.
//!
//! The allocating calls ([`crate::convolve`], the gradients, Harris) build their result
//! with an [`ImageBuilder`] (the filters wherever the engine streams whole rows; rings
//! of rows too large for L2 stream column strips into a zero-filled image instead): each row is handed to the kernel as an [`OutRow`] over the
//! image's not yet initialised memory, and the kernel's stores are the only writes that
//! memory sees. The `_into` calls hand the kernel an [`OutRow`] over the caller's pixels
//! ([`OutRow::new`]), so both run the same kernel code.
//!
//! # Soundness
//! The module holds the crate's `unsafe` operations on memory, each a line:
//! - [`OutRow::new`] views a caller's `&mut [f32]` as `&mut [MaybeUninit<f32>]` (the same
//!   layout). That is sound because an [`OutRow`] only ever stores initialised `f32`
//!   values through it ([`OutRow::put`], [`OutRow::set`]): the caller's slice stays
//!   initialised.
//! - [`ImageBuilder::push_rows`] (and [`ImageBuilder::push_row`], its one-row case)
//!   extends the vector's length over the rows just written, and
//!   `ImageBuilder::par_bands` (feature `rayon`) over all rows once every band has
//!   written its own.
//!   An [`OutRow`] counts how far its stores cover the row without a gap from its start
//!   (`covered`: a store starting at or before `covered` extends it to its end; any other
//!   store does not count), so `px[..covered]` is always initialised. Every row handed
//!   out is checked when its writer returns (`fill_rows`): that it is still the row handed
//!   out (same address and length: the writer cannot have put another `OutRow` in its
//!   place) and that `covered == cols`; and each band for all its rows, its bands tiling
//!   the image. Only then is a length extended; a row or band left short panics instead
//!   (a bug in a kernel, never a consequence of the input).

use crate::images::pixel_count;
use crate::{ConvError, Image, Result};
use std::mem::MaybeUninit;

/// One output row for a kernel to write, each pixel once: a caller's pixels, or a row of
/// an [`ImageBuilder`] whose memory holds no value yet. Only stores are offered (no
/// reads), so the kernel code is the same for both.
///
/// ```
/// use vesta_conv::OutRow;
/// let mut px = [0.0f32; 6];
/// let mut row = OutRow::new(&mut px);
/// row.put(0, &[1.0, 2.0, 3.0, 4.0]);
/// row.set(4, 5.0);
/// row.set(5, 6.0);
/// assert_eq!(px, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
/// ```
#[derive(Debug)]
pub struct OutRow<'a> {
    px: &'a mut [MaybeUninit<f32>],
    /// `px[..covered]` holds values (the invariant every store keeps).
    covered: usize,
}

impl<'a> OutRow<'a> {
    /// The row over a caller's pixels, which keep their values until they are stored over.
    pub fn new(px: &'a mut [f32]) -> Self {
        let len = px.len();
        // SAFETY: `MaybeUninit<f32>` has the layout of `f32`, and an `OutRow` only stores
        // initialised `f32` values through this view (`put`, `set`), so every element of
        // the caller's slice still holds a value when the borrow ends
        let px = unsafe { &mut *(std::ptr::from_mut::<[f32]>(px) as *mut [MaybeUninit<f32>]) };
        Self { px, covered: len }
    }

    /// The row over memory holding no value yet (an [`ImageBuilder`]'s next row).
    fn uninit(px: &'a mut [MaybeUninit<f32>]) -> Self {
        Self { px, covered: 0 }
    }

    /// The number of pixels in the row.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.px.len()
    }

    /// `true` for a row of no pixels.
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.px.is_empty()
    }

    /// Stores `values` at pixels `at .. at + N`.
    ///
    /// # Panics
    /// If `at + N` exceeds [`OutRow::len`].
    #[inline(always)]
    pub fn put<const N: usize>(&mut self, at: usize, values: &[f32; N]) {
        for (p, &v) in self.px[at..at + N].iter_mut().zip(values) {
            p.write(v);
        }
        if at <= self.covered {
            self.covered = self.covered.max(at + N);
        }
    }

    /// Stores `value` at pixel `at`.
    ///
    /// # Panics
    /// If `at` is out of range.
    #[inline(always)]
    pub fn set(&mut self, at: usize, value: f32) {
        self.px[at].write(value);
        if at <= self.covered {
            self.covered = self.covered.max(at + 1);
        }
    }
}

/// Where whole rows are pushed in order, each written once: an [`ImageBuilder`], or one
/// of its [`Band`]s on a thread of its own, so that a pass over rows is written once for
/// both.
pub trait PushRow {
    /// The number of pixels in a row.
    fn cols(&self) -> usize;
    /// Writes the next row: `fill` must store every one of its pixels.
    ///
    /// # Panics
    /// As [`ImageBuilder::push_row`].
    fn push_row(&mut self, fill: impl FnOnce(&mut OutRow<'_>));
    /// Writes the next `N` rows together: `fill` must store every pixel of each.
    ///
    /// # Panics
    /// As [`ImageBuilder::push_rows`].
    fn push_rows<const N: usize>(&mut self, fill: impl FnOnce(&mut [OutRow<'_>; N]));
}

impl PushRow for ImageBuilder {
    fn cols(&self) -> usize {
        self.cols
    }

    #[inline]
    fn push_row(&mut self, fill: impl FnOnce(&mut OutRow<'_>)) {
        ImageBuilder::push_row(self, fill);
    }

    #[inline]
    fn push_rows<const N: usize>(&mut self, fill: impl FnOnce(&mut [OutRow<'_>; N])) {
        ImageBuilder::push_rows(self, fill);
    }
}

impl PushRow for Band<'_> {
    fn cols(&self) -> usize {
        self.cols
    }

    #[inline]
    fn push_row(&mut self, fill: impl FnOnce(&mut OutRow<'_>)) {
        Band::push_row(self, fill);
    }

    #[inline]
    fn push_rows<const N: usize>(&mut self, fill: impl FnOnce(&mut [OutRow<'_>; N])) {
        Band::push_rows(self, fill);
    }
}

/// An image built row by row, top to bottom: each row is written once, by the closure
/// given to [`ImageBuilder::push_row`], straight into the image's memory (never
/// zero-filled first). This is how the allocating calls write their results.
///
/// ```
/// use vesta_conv::ImageBuilder;
/// let mut b = ImageBuilder::new(2, 3).unwrap();
/// for r in 0..2 {
///     b.push_row(|row| {
///         for c in 0..3 {
///             row.set(c, (10 * r + c) as f32);
///         }
///     });
/// }
/// let img = b.finish();
/// assert_eq!(img.row(1), &[10.0, 11.0, 12.0]);
/// ```
#[derive(Debug)]
pub struct ImageBuilder {
    rows: usize,
    cols: usize,
    written: usize,
    data: Vec<f32>,
}

impl ImageBuilder {
    /// Room for `rows × cols` pixels, none written yet.
    ///
    /// # Errors
    /// [`ConvError::TooLarge`] if `rows · cols` overflows. (Memory that cannot be had
    /// aborts, as it does for `Vec::with_capacity`.)
    pub fn new(rows: usize, cols: usize) -> Result<Self> {
        let n = rows.checked_mul(cols).ok_or(ConvError::TooLarge {
            what: "image",
            requested: usize::MAX,
            max: usize::MAX,
        })?;
        Ok(Self { rows, cols, written: 0, data: crate::cache::take(n) })
    }

    /// For sizes the caller already holds an image of.
    pub(crate) fn of_shape(rows: usize, cols: usize) -> Self {
        Self { rows, cols, written: 0, data: crate::cache::take(pixel_count(rows, cols)) }
    }

    /// The number of rows written so far.
    pub fn rows_written(&self) -> usize {
        self.written
    }

    /// Writes the next row: `fill` must store every one of its `cols` pixels.
    ///
    /// # Panics
    /// If all rows are written already, or if `fill` left a pixel unwritten.
    pub fn push_row(&mut self, fill: impl FnOnce(&mut OutRow<'_>)) {
        self.push_rows(|[row]: &mut [OutRow<'_>; 1]| fill(row));
    }

    /// Writes the next `N` rows together (a kernel that shares its loads between
    /// neighbouring output rows): `fill` must store every pixel of each.
    ///
    /// ```
    /// use vesta_conv::ImageBuilder;
    /// let mut b = ImageBuilder::new(3, 2).unwrap();
    /// b.push_rows(|[a, b]| {
    ///     a.put(0, &[1.0, 2.0]);
    ///     b.put(0, &[3.0, 4.0]);
    /// });
    /// b.push_row(|c| c.put(0, &[5.0, 6.0]));
    /// assert_eq!(b.finish().data(), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    /// ```
    ///
    /// # Panics
    /// If fewer than `N` rows are left to write, or if `fill` left a pixel unwritten.
    pub fn push_rows<const N: usize>(&mut self, fill: impl FnOnce(&mut [OutRow<'_>; N])) {
        assert!(
            N <= self.rows - self.written,
            "ImageBuilder::push_rows: {N} rows pushed with {} of {} left",
            self.rows - self.written,
            self.rows
        );
        let cols = self.cols;
        // N · cols ≤ the capacity left, rows · cols, checked when the builder was made
        fill_rows(&mut self.data.spare_capacity_mut()[..N * cols], cols, fill);
        // SAFETY: `fill_rows` returned, so each of the `N · cols` values after `len` was stored
        unsafe { self.data.set_len(self.data.len() + N * cols) };
        self.written += N;
    }

    /// Writes all rows in bands of `band_rows` rows on rayon's threads: `fill(rows, band)`
    /// must push every row of the band `rows`, in order. The bands are independent, so a
    /// `fill` that computes each row from the input alone gives the image one thread
    /// would. The first error of a band is returned (and nothing of the image is kept).
    ///
    /// ```
    /// use vesta_conv::ImageBuilder;
    /// let img = ImageBuilder::new(5, 2).unwrap().par_bands(2, |rows, band| {
    ///     for r in rows {
    ///         band.push_row(|row| row.put(0, &[r as f32, -(r as f32)]));
    ///     }
    ///     Ok::<(), ()>(())
    /// });
    /// assert_eq!(img.unwrap().row(4), &[4.0, -4.0]);
    /// ```
    ///
    /// # Panics
    /// If rows were pushed before, or a band's rows were not all pushed (or as `fill`
    /// panics).
    #[cfg(feature = "rayon")]
    pub fn par_bands<E: Send>(
        self,
        band_rows: usize,
        fill: impl Fn(std::ops::Range<usize>, &mut Band<'_>) -> std::result::Result<(), E> + Sync,
    ) -> std::result::Result<Image, E> {
        let [image] = Self::par_bands_n([self], band_rows, |rows, [band]| fill(rows, band))?;
        Ok(image)
    }

    /// [`ImageBuilder::par_bands`] for `N` images of one shape written together (the two
    /// gradients of one pass): `fill(rows, bands)` pushes the band's rows of each.
    ///
    /// # Panics
    /// If the builders differ in shape or rows were pushed before, or a band's rows were
    /// not all pushed (or as `fill` panics).
    #[cfg(feature = "rayon")]
    pub fn par_bands_n<const N: usize, E: Send>(
        mut builders: [Self; N],
        band_rows: usize,
        fill: impl Fn(std::ops::Range<usize>, &mut [Band<'_>; N]) -> std::result::Result<(), E> + Sync,
    ) -> std::result::Result<[Image; N], E> {
        use rayon::prelude::*;
        let (rows, cols) = builders.first().map_or((0, 0), |b| (b.rows, b.cols));
        for b in &builders {
            assert!(b.written == 0, "ImageBuilder::par_bands: rows were pushed before");
            assert!(
                (b.rows, b.cols) == (rows, cols),
                "ImageBuilder::par_bands_n: builders of different shapes"
            );
        }
        let n = rows * cols; // the capacity, checked when each builder was made
        if n > 0 {
            // at most all rows in one band, so that `band_rows · cols ≤ n` cannot overflow
            let band_rows = band_rows.clamp(1, rows);
            let mut chunks =
                builders.each_mut().map(|b| b.data.spare_capacity_mut()[..n].chunks_mut(band_rows * cols));
            let bands: Vec<[Band<'_>; N]> = (0..rows.div_ceil(band_rows))
                .map(|_| {
                    chunks.each_mut().map(|c| {
                        let px = c.next().expect("a chunk per band");
                        Band { cols, rows: px.len() / cols, written: 0, px }
                    })
                })
                .collect();
            bands.into_par_iter().enumerate().try_for_each(|(k, mut bands)| {
                let first = k * band_rows;
                let range = first..(first + band_rows).min(rows);
                let want = range.len();
                fill(range, &mut bands)?;
                for band in &bands {
                    assert_eq!(band.rows, want, "a band's memory is its rows");
                    assert_eq!(
                        band.written, band.rows,
                        "ImageBuilder::par_bands: a band's rows were not all pushed"
                    );
                }
                Ok(())
            })?;
            for b in &mut builders {
                // SAFETY: every band of every builder pushed all its rows (asserted above),
                // each stored whole (`fill_rows`), and the bands tile the `n` values after
                // `len` (= 0): `rows.div_ceil(band_rows)` chunks of `band_rows` rows, the
                // last shorter, each band's rows those of its range (asserted)
                unsafe { b.data.set_len(n) };
            }
        }
        Ok(builders.map(|mut b| {
            b.written = rows;
            b.finish()
        }))
    }

    /// The image.
    ///
    /// # Panics
    /// If fewer than all rows were written.
    pub fn finish(mut self) -> Image {
        assert_eq!(
            self.rows_written(),
            self.rows,
            "ImageBuilder::finish: {} of {} rows written",
            self.rows_written(),
            self.rows
        );
        let data = std::mem::take(&mut self.data);
        Image::new(self.rows, self.cols, data).expect("rows · cols values by construction")
    }
}

impl Drop for ImageBuilder {
    /// An unfinished builder (an error or a panic on the way) leaves its buffer to the
    /// thread's cache, as a dropped image does ([`Image`], "Memory").
    fn drop(&mut self) {
        crate::cache::give(std::mem::take(&mut self.data));
    }
}

/// Hands `fill` the `N` rows of `cols` pixels in `px` (`N · cols` values, none yet), and
/// returns once every pixel of each was stored.
///
/// # Panics
/// If `fill` left a pixel unwritten.
#[inline(always)]
fn fill_rows<const N: usize>(
    px: &mut [MaybeUninit<f32>],
    cols: usize,
    fill: impl FnOnce(&mut [OutRow<'_>; N]),
) {
    assert_eq!(px.len(), N * cols, "N rows of memory");
    let at = px.as_ptr();
    let mut chunks = px.chunks_exact_mut(cols.max(1));
    let mut rows: [OutRow<'_>; N] = std::array::from_fn(|_| {
        OutRow::uninit(if cols == 0 { &mut [] } else { chunks.next().expect("N rows") })
    });
    fill(&mut rows);
    for (i, row) in rows.iter().enumerate() {
        // each row must still be the one handed out: `fill` may have put another `OutRow`
        // (over memory of its own, all covered) in its place
        assert!(
            row.px.len() == cols && (cols == 0 || std::ptr::eq(row.px.as_ptr(), at.wrapping_add(i * cols))),
            "the row handed out was replaced"
        );
        assert_eq!(row.covered, cols, "a pixel of the row was left unwritten");
    }
}

/// The rows of one band of an [`ImageBuilder`] written on a thread of its own
/// (`ImageBuilder::par_bands`, feature `rayon`).
#[derive(Debug)]
pub struct Band<'a> {
    px: &'a mut [MaybeUninit<f32>],
    cols: usize,
    rows: usize,
    written: usize,
}

impl Band<'_> {
    /// The band's next row, as [`ImageBuilder::push_row`].
    ///
    /// # Panics
    /// If all the band's rows are written already, or if `fill` left a pixel unwritten.
    pub fn push_row(&mut self, fill: impl FnOnce(&mut OutRow<'_>)) {
        self.push_rows(|[row]: &mut [OutRow<'_>; 1]| fill(row));
    }

    /// The band's next `N` rows, as [`ImageBuilder::push_rows`].
    ///
    /// # Panics
    /// If fewer than `N` of the band's rows are left, or if `fill` left a pixel unwritten.
    pub fn push_rows<const N: usize>(&mut self, fill: impl FnOnce(&mut [OutRow<'_>; N])) {
        assert!(
            N <= self.rows - self.written,
            "Band::push_rows: {N} rows pushed with {} of the band's {} left",
            self.rows - self.written,
            self.rows
        );
        let at = self.written * self.cols;
        fill_rows(&mut self.px[at..at + N * self.cols], self.cols, fill);
        self.written += N;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_counts_only_stores_without_a_gap() {
        let mut px = [MaybeUninit::<f32>::uninit(); 8];
        let mut row = OutRow::uninit(&mut px);
        row.put(4, &[1.0; 4]); // a gap before it: not counted
        assert_eq!(row.covered, 0);
        row.put(0, &[1.0; 2]);
        assert_eq!(row.covered, 2);
        row.set(2, 1.0);
        assert_eq!(row.covered, 3);
        row.set(3, 1.0); // closes the gap, but what lies beyond was counted before
        assert_eq!(row.covered, 4);
        row.put(4, &[1.0; 4]);
        assert_eq!(row.covered, 8);
    }

    #[test]
    #[should_panic(expected = "left unwritten")]
    fn a_row_with_a_hole_is_refused() {
        let mut b = ImageBuilder::new(1, 4).unwrap();
        b.push_row(|r| {
            r.put(0, &[1.0; 2]);
            r.set(3, 1.0);
        });
    }

    #[test]
    #[should_panic(expected = "1 of 2 rows")]
    fn an_unfinished_image_is_refused() {
        let mut b = ImageBuilder::new(2, 1).unwrap();
        b.push_row(|r| r.set(0, 1.0));
        let _ = b.finish();
    }

    #[test]
    #[should_panic(expected = "replaced")]
    fn a_row_swapped_for_another_is_refused() {
        // found in review: an OutRow over memory of the closure's own, all covered, put in
        // the row's place, passed the coverage check and left the row unwritten
        let mut b = ImageBuilder::new(1, 4).unwrap();
        b.push_row(|r| *r = OutRow::new(Box::leak(vec![0.0f32; 4].into_boxed_slice())));
    }

    #[test]
    #[should_panic(expected = "left unwritten")]
    fn a_hole_in_any_row_of_a_block_is_refused() {
        let mut b = ImageBuilder::new(2, 3).unwrap();
        b.push_rows(|[first, second]| {
            first.put(0, &[1.0; 3]);
            second.put(0, &[1.0; 2]);
        });
    }

    #[test]
    #[should_panic(expected = "2 rows pushed with 1 of 3 left")]
    fn a_block_beyond_the_last_row_is_refused() {
        let mut b = ImageBuilder::new(3, 1).unwrap();
        b.push_rows(|[x, y]| {
            x.set(0, 1.0);
            y.set(0, 2.0);
        });
        b.push_rows(|[x, y]| {
            x.set(0, 3.0);
            y.set(0, 4.0);
        });
    }

    #[cfg(feature = "rayon")]
    #[test]
    fn blocks_of_rows_fill_a_band() {
        let img = ImageBuilder::new(5, 2)
            .unwrap()
            .par_bands(3, |rows, band| {
                let mut r = rows.start;
                while r + 2 <= rows.end {
                    band.push_rows(|[a, b]| {
                        a.put(0, &[r as f32; 2]);
                        b.put(0, &[(r + 1) as f32; 2]);
                    });
                    r += 2;
                }
                if r < rows.end {
                    band.push_row(|a| a.put(0, &[r as f32; 2]));
                }
                Ok::<(), ()>(())
            })
            .unwrap();
        assert_eq!(img.data(), &[0., 0., 1., 1., 2., 2., 3., 3., 4., 4.]);
    }

    #[cfg(feature = "rayon")]
    #[test]
    fn bands_larger_than_the_image_are_one_band() {
        // found in review: band_rows · cols wrapped for a huge band, tiling the image
        // with fewer rows than the bands claimed
        for band_rows in [usize::MAX / 3 + 2, usize::MAX, 7, 2, 1, 0] {
            let img = ImageBuilder::new(5, 3)
                .unwrap()
                .par_bands(band_rows, |rows, band| {
                    for r in rows {
                        band.push_row(|row| row.put(0, &[r as f32; 3]));
                    }
                    Ok::<(), ()>(())
                })
                .unwrap();
            assert_eq!(img.data(), &[0., 0., 0., 1., 1., 1., 2., 2., 2., 3., 3., 3., 4., 4., 4.]);
        }
    }

    #[test]
    fn sizes_that_overflow_are_errors() {
        assert!(matches!(ImageBuilder::new(usize::MAX, 2), Err(ConvError::TooLarge { what: "image", .. })));
    }

    #[test]
    fn new_keeps_what_is_not_stored_over() {
        let mut px = [7.0f32; 4];
        let mut row = OutRow::new(&mut px);
        row.set(1, 1.0);
        assert_eq!(row.covered, 4);
        assert_eq!(px, [7.0, 1.0, 7.0, 7.0]);
    }
}
