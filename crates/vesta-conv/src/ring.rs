//! The ring of row buffers that every streaming pass slides down an image: a
//! [`RowRing`] of computed rows and the [`RowsView`] of a window of them. The lowest
//! layer of the crate: it knows nothing of images, borders or kernels.

/// Pixels per vector chunk of the 2-D row kernels, and of the fused pipelines that
/// downstream crates build on the streaming layer (`vesta-features`' gradients and
/// structure tensor): 32 `f32`, two AVX-512 or four AVX2 registers per accumulator row.
/// One constant, so that every pass over a row splits it the same way.
pub const ROW_CHUNK: usize = 32;

/// The most values a [`RowRing`] may hold: `2²⁸` `f32`, 1 GiB.
pub const MAX_RING_VALUES: usize = 1 << 28;

/// A ring of `slots` row buffers, each `width` floats and 64-byte aligned, holding the
/// rows with virtual indices `first .. first + slots` of some row sequence. As the window
/// slides down, each row is computed once (by the caller's fill function) and reused by
/// the next `slots − 1` positions.
///
/// ```
/// use vesta_conv::RowRing;
/// let mut ring = RowRing::new(3, 2).unwrap();
/// let mut filled = Vec::new();
/// for first in 0..3 {
///     let rows = ring.advance(first, |v, buf| { filled.push(v); buf.fill(v as f32) });
///     assert_eq!(rows.row(2), &[(first + 2) as f32; 2]);
/// }
/// assert_eq!(filled, [0, 1, 2, 3, 4]); // each row once
/// ```
#[derive(Debug)]
pub struct RowRing {
    slots: usize,
    width: usize,
    /// Distance between slots: `width` rounded up to a cache line (16 floats).
    stride: usize,
    /// Offset of slot 0 in `buf`, so that every slot starts on a 64-byte boundary and
    /// vector loads across rows never split a cache line.
    base: usize,
    buf: Vec<f32>,
    held: Vec<Option<isize>>,
    /// Start in `buf` of window row `a` (virtual row `first + a`).
    starts: Vec<usize>,
}

impl RowRing {
    /// A ring of `slots` rows of `width` floats (at least one slot).
    ///
    /// # Errors
    /// [`crate::ConvError::TooLarge`] when the ring would hold more than
    /// [`MAX_RING_VALUES`] values.
    pub fn new(slots: usize, width: usize) -> crate::Result<Self> {
        let slots = slots.max(1);
        let too_large =
            |requested| crate::ConvError::TooLarge { what: "row ring", requested, max: MAX_RING_VALUES };
        let stride = width.checked_next_multiple_of(16).ok_or(too_large(usize::MAX))?;
        let total = slots.checked_mul(stride).and_then(|t| t.checked_add(16)).ok_or(too_large(usize::MAX))?;
        if total > MAX_RING_VALUES {
            return Err(too_large(total));
        }
        Ok(Self::with_capacity(slots, width, stride, total))
    }

    /// The ring, sizes checked by the caller.
    fn with_capacity(slots: usize, width: usize, stride: usize, total: usize) -> Self {
        let buf = vec![0.0f32; total];
        let base = buf.as_ptr().align_offset(64).min(15);
        Self { slots, width, stride, base, buf, held: vec![None; slots], starts: vec![0; slots] }
    }

    /// Width of each row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Makes the ring hold virtual rows `first .. first + slots`, calling `fill(v, buf)`
    /// for each row `v` not already held, and returns them. A window that would reach past
    /// `isize::MAX` is moved back to end there (no image has such rows).
    #[inline]
    pub fn advance(&mut self, first: isize, mut fill: impl FnMut(isize, &mut [f32])) -> RowsView<'_> {
        // slots ≤ MAX_RING_VALUES, so the cast and the subtraction cannot overflow
        let first = first.min(isize::MAX - (self.slots as isize - 1));
        for a in 0..self.slots {
            let v = first + a as isize;
            let s = v.rem_euclid(self.slots as isize) as usize;
            let start = self.base + s * self.stride;
            if self.held[s] != Some(v) {
                fill(v, &mut self.buf[start..start + self.width]);
                self.held[s] = Some(v);
            }
            self.starts[a] = start;
        }
        RowsView { buf: &self.buf, starts: &self.starts, offset: 0, width: self.width }
    }
}

/// The rows of a window (a [`RowRing`] or [`crate::BorderedRows`]), borrowed until it moves.
#[derive(Clone, Copy, Debug)]
pub struct RowsView<'r> {
    buf: &'r [f32],
    starts: &'r [usize],
    offset: usize,
    width: usize,
}

impl<'r> RowsView<'r> {
    /// A window of one row.
    pub(crate) fn single(row: &'r [f32]) -> Self {
        RowsView { buf: row, starts: &[0], offset: 0, width: row.len() }
    }

    /// The `len` rows of the window from its row `first` on.
    ///
    /// # Panics
    /// If they reach beyond the window.
    #[inline]
    pub fn rows(&self, first: usize, len: usize) -> RowsView<'r> {
        RowsView { starts: &self.starts[first..first + len], ..*self }
    }

    /// Row `a` of the window.
    ///
    /// # Panics
    /// If `a` is not less than the window size.
    #[inline]
    pub fn row(&self, a: usize) -> &'r [f32] {
        let s = self.starts[a] + self.offset;
        &self.buf[s..s + self.width]
    }

    /// Number of rows in the window.
    #[inline]
    pub fn len(&self) -> usize {
        self.starts.len()
    }

    /// `true` for a window of no rows (`rows(first, 0)`; a ring's window always holds one).
    pub fn is_empty(&self) -> bool {
        self.starts.is_empty()
    }

    /// Width of each row.
    #[inline]
    pub fn width(&self) -> usize {
        self.width
    }
}
