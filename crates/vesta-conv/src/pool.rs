//! The buffers of dropped images, kept for the next allocating call on the same thread.
//!
//! A loop over frames that calls an allocating operation (`convolve`, the gradients,
//! Harris) allocates its output images and drops them each time round. glibc's
//! allocator hands large freed blocks back to the kernel. It does so when the block
//! is mapped on its own, and when a free leaves more than its trim threshold free at the
//! top of the heap, which two or three images freed together do. The next call then
//! faults every page in again, zeroed by the kernel: `gradients` at 1080p took 5.8x the
//! time of `gradients_into` (`benches/README.md`, session 17).
//!
//! So an [`Image`](crate::Image) that is dropped hands its buffer here instead, if
//! it holds at least [`MIN_BYTES`], and [`ImageBuilder`](crate::ImageBuilder) (the
//! allocating calls' output) takes a buffer of the right size from here before it asks
//! the allocator. The cache is per thread, so it takes no lock. It is bounded: at most
//! [`MAX_BUFFERS`] buffers and [`MAX_BYTES`] bytes, the oldest handed back first.
//! [`Image::release_cache`](crate::Image::release_cache) empties it. A reused buffer is
//! written whole before it is read, as fresh memory is (the builder's checks), so
//! nothing of the old image shows through.

use std::cell::RefCell;

/// Buffers smaller than this (1 MiB) go back to the allocator, whose free lists serve
/// them without faults.
pub(crate) const MIN_BYTES: usize = 1 << 20;

/// The most buffers one thread keeps.
pub(crate) const MAX_BUFFERS: usize = 4;

/// The most bytes one thread keeps (128 MiB): three 4K images, or a larger one alone.
pub(crate) const MAX_BYTES: usize = 128 << 20;

thread_local! {
    static CACHE: RefCell<Vec<Vec<f32>>> = const { RefCell::new(Vec::new()) };
}

/// Bytes of a buffer's capacity (never overflows: an allocation holds at most
/// `isize::MAX` bytes).
fn bytes(v: &Vec<f32>) -> usize {
    v.capacity() * std::mem::size_of::<f32>()
}

/// An empty vector with room for `n` values: the most recently cached buffer that
/// holds `n` to `n + n/4` values, or a new allocation.
pub(crate) fn take(n: usize) -> Vec<f32> {
    let fits = |v: &Vec<f32>| v.capacity() >= n && v.capacity() - n <= n / 4;
    if n.saturating_mul(std::mem::size_of::<f32>()) >= MIN_BYTES {
        let cached = CACHE.try_with(|c| {
            let mut c = c.borrow_mut();
            c.iter().rposition(fits).map(|i| c.remove(i))
        });
        if let Ok(Some(v)) = cached {
            debug_assert!(v.is_empty());
            return v;
        }
    }
    Vec::with_capacity(n)
}

/// Keeps `v`'s buffer for [`take`] if it is large enough and the cache has room (the
/// oldest buffers are freed to make it); otherwise frees it.
pub(crate) fn give(mut v: Vec<f32>) {
    let b = bytes(&v);
    if !(MIN_BYTES..=MAX_BYTES).contains(&b) {
        return;
    }
    v.clear();
    // after the thread's cache is destroyed (an image dropped by another thread-local's
    // destructor), `v` is simply freed
    let _ = CACHE.try_with(move |c| {
        let mut c = c.borrow_mut();
        c.push(v);
        while c.len() > MAX_BUFFERS || c.iter().map(bytes).sum::<usize>() > MAX_BYTES {
            c.remove(0);
        }
    });
}

/// Frees every buffer this thread keeps; returns their bytes.
pub(crate) fn release() -> usize {
    CACHE.try_with(|c| c.take().iter().map(bytes).sum()).unwrap_or(0)
}

/// This thread's cached buffers and their bytes.
#[cfg(test)]
pub(crate) fn held() -> (usize, usize) {
    CACHE.with(|c| {
        let c = c.borrow();
        (c.len(), c.iter().map(bytes).sum())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Border, Image, ImageBuilder, convolve, kernels};

    /// An image of `rows × cols` whose pixels differ (so that a stale pixel would show).
    fn ramp(rows: usize, cols: usize) -> Image {
        Image::from_fn(rows, cols, |r, c| ((r * 7 + c * 3) % 11) as f32 / 11.0)
    }

    #[test]
    fn a_dropped_output_is_reused_and_written_whole() {
        release();
        let img = ramp(600, 640); // 1.46 MiB
        let k = kernels::gaussian(1.5).unwrap();
        let reference = convolve(&img, &k, Border::Reflect101).unwrap();
        let mut first = convolve(&img, &k, Border::Reflect101).unwrap();
        let ptr = first.data().as_ptr();
        // poison the buffer: a pixel the next call failed to write would stay NaN
        first.data_mut().fill(f32::NAN);
        drop(first);
        assert_eq!(held(), (1, 600 * 640 * 4));
        let second = convolve(&img, &k, Border::Reflect101).unwrap();
        assert!(std::ptr::eq(second.data().as_ptr(), ptr), "the cached buffer was not reused");
        assert_eq!(held().0, 0);
        let same = second.data().iter().zip(reference.data()).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "a reused buffer changed the result");
        release();
    }

    #[test]
    fn small_images_and_other_sizes_are_left_to_the_allocator() {
        release();
        drop(Image::zeros(100, 100)); // 39 KiB: below MIN_BYTES
        assert_eq!(held(), (0, 0));
        drop(Image::zeros(1024, 1024)); // 4 MiB
        assert_eq!(held(), (1, 4 << 20));
        // a request for less than 4/5 of the buffer does not take it
        let b = ImageBuilder::new(512, 1024).unwrap();
        assert_eq!(held().0, 1);
        drop(b);
        // nor does one larger than the buffer
        let b = ImageBuilder::new(1025, 1024).unwrap();
        assert_eq!(held().0, 1);
        drop(b);
        // a request within a quarter below it does
        let b = ImageBuilder::new(900, 1024).unwrap();
        assert_eq!(held(), (0, 0));
        drop(b);
        assert_eq!(release(), 0);
    }

    #[test]
    fn the_cache_is_bounded_and_frees_the_oldest() {
        release();
        let sizes = [1usize, 2, 3, 4, 5, 6];
        for m in sizes {
            drop(Image::zeros(m * 256, 1024)); // m MiB
        }
        // the four most recent: 3 + 4 + 5 + 6 MiB
        assert_eq!(held(), (MAX_BUFFERS, 18 << 20));
        // a buffer alone over MAX_BYTES is never kept
        let huge = Vec::<f32>::with_capacity(MAX_BYTES / 4 + 1);
        give(huge);
        assert_eq!(held().0, MAX_BUFFERS);
        // bytes bound: two buffers of 50 MiB and one of 30 MiB exceed 128 MiB together
        release();
        give(Vec::with_capacity(50 << 18));
        give(Vec::with_capacity(50 << 18));
        give(Vec::with_capacity(30 << 18));
        assert_eq!(held(), (2, (50 + 30) << 20));
        assert_eq!(release(), (50 + 30) << 20);
        assert_eq!(held(), (0, 0));
    }

    #[test]
    fn into_vec_and_into_buffer_keep_their_buffer() {
        release();
        let img = Image::zeros(512, 1024);
        let ptr = img.data().as_ptr();
        let v = img.into_vec();
        assert!(std::ptr::eq(v.as_ptr(), ptr));
        assert_eq!(held(), (0, 0), "the image gave its buffer away, not to the cache");
        let img = Image::new(512, 1024, v).unwrap();
        let buf = img.into_buffer();
        assert!(std::ptr::eq(buf.as_raw().as_ptr(), ptr));
        assert_eq!(held(), (0, 0));
    }

    #[test]
    fn each_thread_keeps_its_own() {
        release();
        std::thread::spawn(|| drop(Image::zeros(512, 1024))).join().unwrap();
        assert_eq!(held(), (0, 0));
    }
}
