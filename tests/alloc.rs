//! The huge-page allocator: blocks above and below its threshold, zeroing, alignment, every
//! kind of resize (keeping contents), and a frame rendered with it installed as the binary
//! installs it.

use std::alloc::{GlobalAlloc, Layout};
use stormsea::alloc::{HugePages, THRESHOLD};

#[global_allocator]
static ALLOC: HugePages = HugePages;

/// Fills `len` bytes at `p` with a pattern of `seed`.
fn fill(p: *mut u8, len: usize, seed: u8) {
    // SAFETY: the callers pass live blocks of at least `len` bytes.
    let s = unsafe { std::slice::from_raw_parts_mut(p, len) };
    for (i, b) in s.iter_mut().enumerate() {
        *b = (i as u8).wrapping_mul(31).wrapping_add(seed);
    }
}

/// Whether the first `len` bytes at `p` hold [`fill`]'s pattern of `seed`.
fn holds(p: *const u8, len: usize, seed: u8) -> bool {
    // SAFETY: the callers pass live blocks of at least `len` bytes.
    let s = unsafe { std::slice::from_raw_parts(p, len) };
    s.iter()
        .enumerate()
        .all(|(i, &b)| b == (i as u8).wrapping_mul(31).wrapping_add(seed))
}

#[test]
fn blocks_are_aligned_zeroed_where_asked_and_writable() {
    let a = HugePages;
    for size in [
        1,
        4096,
        THRESHOLD - 1,
        THRESHOLD,
        THRESHOLD + 1,
        3 * THRESHOLD + 12345,
    ] {
        for align in [1, 8, 64, 4096, 1 << 21, 1 << 22] {
            let l = Layout::from_size_align(size, align).unwrap();
            // SAFETY: non-zero size; the block is freed with its layout below.
            let z = unsafe { a.alloc_zeroed(l) };
            assert!(!z.is_null(), "{size} bytes aligned {align}");
            assert_eq!(z as usize % align, 0, "{size} bytes aligned {align}");
            // SAFETY: `z` holds `size` bytes.
            let zs = unsafe { std::slice::from_raw_parts(z, size) };
            assert!(zs.iter().all(|&b| b == 0), "{size} bytes aligned {align}");
            fill(z, size, 7);
            assert!(holds(z, size, 7));
            // SAFETY: non-zero size.
            let p = unsafe { a.alloc(l) };
            assert_eq!(p as usize % align, 0);
            fill(p, size, 9);
            assert!(holds(z, size, 7) && holds(p, size, 9), "blocks overlap");
            // SAFETY: both came from `a` with layout `l`.
            unsafe {
                a.dealloc(z, l);
                a.dealloc(p, l);
            }
        }
    }
}

#[test]
fn resizing_keeps_contents_across_and_above_the_threshold() {
    let a = HugePages;
    // Small to large, large to larger (remapped), within one page, large to small.
    let steps = [
        1000,
        THRESHOLD + 10,
        THRESHOLD + 20,
        5 * THRESHOLD,
        THRESHOLD + 5,
        100,
    ];
    for align in [8, 4096, 1 << 16] {
        let mut l = Layout::from_size_align(steps[0], align).unwrap();
        // SAFETY: non-zero size.
        let mut p = unsafe { a.alloc(l) };
        fill(p, l.size(), 3);
        for &size in &steps[1..] {
            let kept = l.size().min(size);
            // SAFETY: `p` is live with layout `l`; `size` is non-zero and with `align` a
            // valid layout.
            p = unsafe { a.realloc(p, l, size) };
            assert!(!p.is_null());
            assert_eq!(p as usize % align, 0, "{size} bytes aligned {align}");
            assert!(holds(p, kept, 3), "{} -> {size} bytes lost data", l.size());
            l = Layout::from_size_align(size, align).unwrap();
            fill(p, size, 3);
        }
        // SAFETY: `p` is live with layout `l`.
        unsafe { a.dealloc(p, l) };
    }
}

#[test]
fn vectors_and_a_frame_work_with_it_installed() {
    // With glibc's thresholds set as the binary sets them.
    stormsea::alloc::configure();
    // `vec![0; n]` takes the zeroed path, growth by push the resize path.
    let z = vec![0u64; THRESHOLD];
    assert!(z.iter().all(|&v| v == 0));
    let mut v = Vec::new();
    for i in 0..(THRESHOLD as u32) {
        v.push(i);
    }
    assert!(v.iter().enumerate().all(|(i, &x)| x == i as u32));
    drop((z, v));
    let sets = ["frame.width=320", "frame.height=180", "ocean.n=256"].map(String::from);
    let scene = stormsea::Scene::preset_with_overrides(stormsea::Preset::Original, &sets).unwrap();
    let a = stormsea::render(&scene, stormsea::View::Shaded).unwrap();
    let b = stormsea::render(&scene, stormsea::View::Shaded).unwrap();
    assert_eq!(a.image.data, b.image.data);
    assert!(a.image.data.iter().any(|&b| b != 0));
}

#[test]
fn trimming_the_heap_keeps_live_blocks() {
    // Blocks below the threshold come from glibc's heap; one freed in the middle of them,
    // then the heap trimmed (its free pages handed back), the others keep their contents and
    // new blocks work.
    stormsea::alloc::configure();
    let sizes = [1 << 20, 3 << 20, 64 << 10, 2 << 20];
    let mut live: Vec<Vec<u8>> = sizes.iter().map(|&n| vec![0u8; n]).collect();
    for (k, v) in live.iter_mut().enumerate() {
        fill(v.as_mut_ptr(), v.len(), k as u8);
    }
    let freed = live.remove(1);
    drop(freed);
    stormsea::alloc::trim();
    let seeds = [0u8, 2, 3];
    for (v, &seed) in live.iter().zip(&seeds) {
        assert!(holds(v.as_ptr(), v.len(), seed), "a live block changed");
    }
    let mut again = vec![0u8; 3 << 20];
    assert!(again.iter().all(|&b| b == 0));
    fill(again.as_mut_ptr(), again.len(), 9);
    assert!(holds(again.as_ptr(), again.len(), 9));
}
