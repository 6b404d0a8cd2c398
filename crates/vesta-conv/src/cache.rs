//! The buffers of dropped images, kept for the next allocating call on the same thread.
//!
//! A loop over frames that calls an allocating operation (the filters, the gradients,
//! Harris) allocates its output images and drops them each time round. glibc's allocator
//! hands large freed blocks back to the kernel: a block mapped on its own, and the top of
//! its heap when a free leaves more than its trim threshold there, which two or three
//! images freed together do. The next call then faults every page in again, zeroed by the
//! kernel: `gradients` at 1080p took 6.8x the time of `gradients_into`
//! (`benches/README.md`, session 17).
//!
//! So an [`Image`](crate::Image) whose buffer holds at least [`MIN_BYTES`] leaves it here
//! when dropped (and so does an [`ImageBuilder`](crate::ImageBuilder) dropped unfinished,
//! on an error path), and a new [`ImageBuilder`](crate::ImageBuilder), the allocating
//! calls' output, takes a buffer of the right size from here before it asks the
//! allocator (as does [`pyr_down`](crate::pyr_down), which fills its level row by row). The cache is per thread, so it takes no lock, and bounded: at most
//! [`MAX_BUFFERS`] buffers and [`MAX_BYTES`] bytes, the oldest freed first.
//! [`Image::release_cache`](crate::Image::release_cache) empties the calling thread's,
//! `vesta_conv::par::release_cache` those of rayon's threads. A reused buffer is handed
//! out empty, and the builder's checks see that every pixel is written before the image
//! exists, as for fresh memory; only its spare capacity (at most a quarter) may still
//! hold old values, which safe code cannot read.

use std::cell::RefCell;

/// Buffers smaller than this (1 MiB) go back to the allocator, whose free lists serve
/// them without faults.
pub(crate) const MIN_BYTES: usize = 1 << 20;

/// The most buffers one thread keeps: the five outputs of the gradients and the structure
/// tensor of one frame, and room to spare.
pub(crate) const MAX_BUFFERS: usize = 8;

/// The most bytes one thread keeps (128 MiB): four 4K images, or fewer larger ones.
pub(crate) const MAX_BYTES: usize = 128 << 20;

thread_local! {
    static CACHE: RefCell<Vec<Vec<f32>>> = const { RefCell::new(Vec::new()) };
}

/// Bytes of a buffer's capacity (never overflows: an allocation holds at most
/// `isize::MAX` bytes).
fn bytes(v: &Vec<f32>) -> usize {
    v.capacity() * std::mem::size_of::<f32>()
}

/// An empty vector with room for `n` values: the smallest cached buffer that holds `n`
/// to `n + n/4` values (the most recent of equals), or a new allocation.
pub(crate) fn take(n: usize) -> Vec<f32> {
    if n.saturating_mul(std::mem::size_of::<f32>()) >= MIN_BYTES {
        let cached = CACHE.try_with(|c| {
            let mut c = c.borrow_mut();
            let fits = |v: &Vec<f32>| v.capacity() >= n && v.capacity() - n <= n / 4;
            // the last of the smallest: ties go to the most recent
            let best =
                (0..c.len()).filter(|&i| fits(&c[i])).min_by_key(|&i| (c[i].capacity(), usize::MAX - i));
            best.map(|i| c.remove(i))
        });
        if let Ok(Some(mut v)) = cached {
            // empty already (`give` clears); cleared again, for nothing, so that a builder's
            // `len = 0` never rests on another function
            v.clear();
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
        // a request for less than 4/5 of the buffer does not take it (a plain `Vec`
        // dropped goes to the allocator, not here)
        drop(take(512 * 1024));
        assert_eq!(held().0, 1);
        drop(take(838_860)); // one value under 4/5 of 1024 · 1024
        assert_eq!(held().0, 1);
        // nor does one larger than the buffer
        drop(take(1024 * 1024 + 1));
        assert_eq!(held().0, 1);
        // a request of exactly 4/5 of it does, and so does an image builder within it
        drop(take(838_861));
        assert_eq!(held(), (0, 0));
        drop(Image::zeros(1024, 1024));
        let b = ImageBuilder::new(900, 1024).unwrap();
        assert_eq!(held(), (0, 0));
        drop(b);
        assert_eq!(release(), 4 << 20, "the builder's buffer came back when it was dropped");
    }

    #[test]
    fn the_cache_is_bounded_and_frees_the_oldest() {
        release();
        for m in 1..=10 {
            drop(Image::zeros(m * 256, 1024)); // m MiB
        }
        // the eight most recent: 3 + 4 + … + 10 MiB
        assert_eq!(held(), (MAX_BUFFERS, 52 << 20));
        // the bounds are inclusive: exactly MIN_BYTES and exactly MAX_BYTES are kept, one
        // value less than MIN_BYTES and one more than MAX_BYTES are not
        release();
        give(Vec::with_capacity(MIN_BYTES / 4 - 1));
        give(Vec::with_capacity(MAX_BYTES / 4 + 1));
        assert_eq!(held(), (0, 0));
        give(Vec::with_capacity(MIN_BYTES / 4));
        assert_eq!(held(), (1, MIN_BYTES));
        give(Vec::with_capacity(MAX_BYTES / 4));
        // MAX_BYTES alone: the smaller, older buffer made room
        assert_eq!(held(), (1, MAX_BYTES));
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
    fn the_smallest_buffer_that_fits_is_taken_then_the_most_recent() {
        release();
        let n = 1 << 20; // 4 MiB of f32
        let exact = Vec::<f32>::with_capacity(n);
        let (exact_ptr, a) = (exact.as_ptr(), Vec::<f32>::with_capacity(n + n / 5));
        let a_ptr = a.as_ptr();
        give(exact);
        give(a); // more recent, but larger
        assert!(std::ptr::eq(take(n).as_ptr(), exact_ptr), "took the larger buffer");
        assert!(std::ptr::eq(take(n).as_ptr(), a_ptr), "the larger buffer still fits");
        // of two equal buffers, the one given last
        let (b, c) = (Vec::<f32>::with_capacity(n), Vec::<f32>::with_capacity(n));
        let c_ptr = c.as_ptr();
        give(b);
        give(c);
        assert!(std::ptr::eq(take(n).as_ptr(), c_ptr), "took the older of two equals");
        release();
    }

    #[test]
    fn a_builder_dropped_unfinished_leaves_its_buffer() {
        release();
        let mut b = ImageBuilder::new(1024, 1024).unwrap();
        b.push_row(|r| r.put(0, &[1.0f32; 1024]));
        drop(b);
        assert_eq!(held(), (1, 4 << 20));
        // and the next builder starts empty on it
        let mut b = ImageBuilder::new(1024, 1024).unwrap();
        assert_eq!((held().0, b.rows_written()), (0, 0));
        for _ in 0..1024 {
            b.push_row(|r| r.put(0, &[2.0f32; 1024]));
        }
        assert!(b.finish().data().iter().all(|&v| v == 2.0));
        release();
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
    fn pyr_down_reuses_a_dropped_level() {
        release();
        let img = ramp(1200, 1280); // a level of 600 x 640, 1.46 MiB
        let reference = crate::pyr_down(img.view(), Border::Reflect101).unwrap();
        let mut first = crate::pyr_down(img.view(), Border::Reflect101).unwrap();
        let ptr = first.data().as_ptr();
        first.data_mut().fill(f32::NAN);
        drop(first);
        let second = crate::pyr_down(img.view(), Border::Reflect101).unwrap();
        assert!(std::ptr::eq(second.data().as_ptr(), ptr), "the dropped level was not reused");
        let same = second.data().iter().zip(reference.data()).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "a reused buffer changed the level");
        release();
    }

    #[test]
    fn each_thread_keeps_its_own() {
        release();
        std::thread::spawn(|| drop(Image::zeros(512, 1024))).join().unwrap();
        assert_eq!(held(), (0, 0));
    }
}
