//! Border rules: what a filter reads for pixels outside the image.

use crate::{ConvError, Pixel, Result};

/// How pixels outside the image are made up when a kernel overhangs the border.
///
/// Each picture shows one row `a b c d` (n = 4) extended by three pixels on each side;
/// `|` marks the image edge. The same rule applies to columns and rows independently,
/// and for any overhang (a kernel wider than the image keeps applying the rule).
///
/// | rule | left pad, image, right pad | index `i` outside `0..n` reads | OpenCV | scipy.ndimage |
/// |---|---|---|---|---|
/// | [`Zero`](Border::Zero) | `0 0 0 \| a b c d \| 0 0 0` | `0` | `BORDER_CONSTANT` (0) | `constant`, `cval=0` |
/// | [`Constant(k)`](Border::Constant) | `k k k \| a b c d \| k k k` | `k` | `BORDER_CONSTANT` | `constant` |
/// | [`Replicate`](Border::Replicate) | `a a a \| a b c d \| d d d` | `clamp(i, 0, n−1)` | `BORDER_REPLICATE` | `nearest` |
/// | [`Reflect`](Border::Reflect) | `c b a \| a b c d \| d c b` | mirror about the edge, edge repeated | `BORDER_REFLECT` | `reflect` |
/// | [`Reflect101`](Border::Reflect101) | `d c b \| a b c d \| c b a` | mirror about the edge pixel, not repeated | `BORDER_REFLECT_101` | `mirror` |
/// | [`Wrap`](Border::Wrap) | `b c d \| a b c d \| a b c` | `i mod n` | `BORDER_WRAP` | `wrap` |
///
/// The default is [`Border::Zero`], the homework's zero padding (its Problem 1, Q1).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Border {
    /// Outside pixels are 0: the homework's zero padding. Default.
    #[default]
    Zero,
    /// Outside pixels are the given constant (must be finite).
    Constant(f32),
    /// Outside pixels copy the nearest edge pixel.
    Replicate,
    /// Half-sample symmetric: mirror with the edge pixel repeated (period `2n`).
    Reflect,
    /// Whole-sample symmetric: mirror about the edge pixel, which is not repeated
    /// (period `2n − 2`; a one-pixel axis reads its only pixel).
    Reflect101,
    /// Periodic: the image tiles the plane.
    Wrap,
}

/// Where an index outside the image reads from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Source {
    /// An in-image index.
    Pixel(usize),
    /// A constant value.
    Value(f32),
}

impl Border {
    /// Checks the rule itself: [`Border::Constant`] needs a finite value.
    ///
    /// # Errors
    /// [`ConvError::NonFiniteBorder`].
    pub fn validate(self) -> Result<()> {
        match self {
            Border::Constant(value) if !value.is_finite() => Err(ConvError::NonFiniteBorder { value }),
            _ => Ok(()),
        }
    }

    /// The in-image index that position `i` reads under this rule for an axis of length
    /// `n ≥ 1`, or `None` for the constant rules outside `0..n`.
    ///
    /// ```
    /// use vesta_conv::Border;
    /// // the row a b c d (n = 4), read at -1 and at 4
    /// assert_eq!(Border::Reflect.map_index(-1, 4), Some(0));
    /// assert_eq!(Border::Reflect101.map_index(-1, 4), Some(1));
    /// assert_eq!(Border::Wrap.map_index(4, 4), Some(0));
    /// assert_eq!(Border::Replicate.map_index(9, 4), Some(3));
    /// assert_eq!(Border::Zero.map_index(-1, 4), None);
    /// ```
    ///
    /// # Panics
    /// If `n == 0` (there is nothing to read; the filters reject empty images first).
    pub fn map_index(self, i: isize, n: usize) -> Option<usize> {
        assert!(n > 0, "an axis of length 0 has no pixels to read");
        if let Ok(p) = usize::try_from(i)
            && p < n
        {
            return Some(p);
        }
        // in i128: the periods 2n and 2n − 2 of the mirror rules fit for any usize n
        let (i, ni) = (i128::from(i as i64), n as i128);
        let m = match self {
            Border::Zero | Border::Constant(_) => return None,
            Border::Replicate => i.clamp(0, ni - 1),
            Border::Reflect => {
                let p = i.rem_euclid(2 * ni);
                if p < ni { p } else { 2 * ni - 1 - p }
            }
            Border::Reflect101 => {
                if n == 1 {
                    0
                } else {
                    let p = i.rem_euclid(2 * ni - 2);
                    if p < ni { p } else { 2 * ni - 2 - p }
                }
            }
            Border::Wrap => i.rem_euclid(ni),
        };
        // 0 ≤ m < n by construction
        Some(m as usize)
    }

    /// The value used outside the image by the constant rules (0 for the others, which
    /// never read it).
    pub(crate) fn constant(self) -> f32 {
        match self {
            Border::Constant(v) => v,
            _ => 0.0,
        }
    }

    /// Where position `i` of an axis of length `n` reads from.
    pub(crate) fn source(self, i: isize, n: usize) -> Source {
        match self.map_index(i, n) {
            Some(p) => Source::Pixel(p),
            None => Source::Value(self.constant()),
        }
    }

    /// Fills `out` with positions `start .. start + out.len()` of `row` extended under
    /// this rule: the in-image part is one copy, the rest is read by [`Border::map_index`].
    pub(crate) fn extend<P: Pixel>(self, row: &[P], start: isize, out: &mut [f32]) {
        let n = row.len() as isize;
        let end = start + out.len() as isize;
        let (lo, hi) = (start.max(0), end.min(n));
        if lo < hi {
            P::widen(&row[lo as usize..hi as usize], &mut out[(lo - start) as usize..(hi - start) as usize]);
        }
        for p in (start..end.min(0)).chain(start.max(n)..end) {
            out[(p - start) as usize] = self.read(row, p);
        }
    }

    fn read<P: Pixel>(self, row: &[P], i: isize) -> f32 {
        match self.source(i, row.len()) {
            Source::Pixel(p) => row[p].to_f32(),
            Source::Value(v) => v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pictures in the doc of [`Border`], checked.
    #[test]
    fn pictures() {
        let row = [1.0, 2.0, 3.0, 4.0]; // a b c d
        let mut out = [0.0; 10];
        let cases: [(Border, [f32; 10]); 6] = [
            (Border::Zero, [0., 0., 0., 1., 2., 3., 4., 0., 0., 0.]),
            (Border::Constant(9.0), [9., 9., 9., 1., 2., 3., 4., 9., 9., 9.]),
            (Border::Replicate, [1., 1., 1., 1., 2., 3., 4., 4., 4., 4.]),
            (Border::Reflect, [3., 2., 1., 1., 2., 3., 4., 4., 3., 2.]),
            (Border::Reflect101, [4., 3., 2., 1., 2., 3., 4., 3., 2., 1.]),
            (Border::Wrap, [2., 3., 4., 1., 2., 3., 4., 1., 2., 3.]),
        ];
        for (b, want) in cases {
            b.extend(&row, -3, &mut out);
            assert_eq!(out, want, "{b:?}");
            // any window of the extended row, including ones wholly outside
            for start in -12..12 {
                let mut part = [0.0; 5];
                b.extend(&row, start, &mut part);
                for (k, v) in part.iter().enumerate() {
                    let p = start + k as isize;
                    let want = b.map_index(p, 4).map_or(b.constant(), |i| row[i]);
                    assert_eq!(*v, want, "{b:?} at {p}");
                }
            }
        }
    }

    #[test]
    fn long_overhang_keeps_the_rule() {
        // period 2n for Reflect, 2n − 2 for Reflect101, n for Wrap
        for i in -50..50 {
            assert_eq!(Border::Reflect.map_index(i, 3), Border::Reflect.map_index(i + 6, 3));
            assert_eq!(Border::Reflect101.map_index(i, 3), Border::Reflect101.map_index(i + 4, 3));
            assert_eq!(Border::Wrap.map_index(i, 3), Border::Wrap.map_index(i + 3, 3));
            assert_eq!(Border::Reflect101.map_index(i, 1), Some(0));
            assert_eq!(Border::Reflect.map_index(i, 1), Some(0));
        }
    }

    #[test]
    fn non_finite_constant_is_rejected() {
        assert_eq!(
            Border::Constant(f32::NAN).validate().unwrap_err().to_string(),
            "border constant NaN is not finite"
        );
        assert!(Border::Constant(1.0).validate().is_ok());
    }
}
