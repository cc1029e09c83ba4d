//! Binning: the triangle stream of every draw is cut into fixed chunks of submission order,
//! the units of work the rasterizer's threads take, and the chunks are ordered near to far.
//!
//! The order is only a schedule: the visibility buffer resolves depth ties by submission
//! order ([`PrimRef`](super::draw::PrimRef)), so the image is the same for any order. Near
//! chunks first make most farther fragments fail the depth test instead of overwriting.
//!
//! (Binning by screen tile, with a list per tile, was measured slower here: it set each
//! triangle up twice and fetched its vertices again per tile. See the README's performance
//! notes.)

use super::clip::WINDOW;
use super::draw::Draw;

/// Triangles per chunk: a sphere of the clouds, a quarter row of the 2048-wide ocean grid. Small
/// chunks make the near-first order finer (a row's middle is nearer than its ends) and let
/// the coarse depth buffer hide more: at 4 samples, 8192 -> 1024 took the original frame
/// from 23.3 M to 18.6 M fragments tested.
pub const CHUNK: usize = 1 << 10;

/// A run of consecutive triangles of one draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    pub draw: usize,
    pub start: usize,
    pub end: usize,
}

/// The chunks of the opaque draws, nearest first (by the window depth of a few of their vertices;
/// ties keep submission order).
pub fn bin(draws: &[Draw<'_>]) -> Vec<Chunk> {
    let mut chunks = Vec::new();
    for (d, draw) in draws.iter().enumerate() {
        if draw.blend != super::draw::Blend::Opaque {
            continue; // blended draws come after, in order (see super::blend)
        }
        let n = draw.indices.triangle_count();
        let mut s = 0;
        while s < n {
            chunks.push(Chunk {
                draw: d,
                start: s,
                end: (s + CHUNK).min(n),
            });
            s += CHUNK;
        }
    }
    let mut keyed: Vec<(f32, Chunk)> = chunks
        .into_iter()
        .map(|c| (sample_depth(&draws[c.draw], &c), c))
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
    keyed.into_iter().map(|(_, c)| c).collect()
}

/// The least window depth among the vertices of a chunk's first, middle and last triangles
/// (1 where none is in window form).
fn sample_depth(draw: &Draw<'_>, c: &Chunk) -> f32 {
    let vb = draw.vertices;
    let mut z = 1.0f32;
    for t in [c.start, (c.start + c.end) / 2, c.end - 1] {
        for i in draw.indices.triangle(t) {
            let i = i as usize;
            if vb.code.get(i).is_some_and(|&k| k & WINDOW != 0) {
                z = z.min(vb.pos[i].z);
            }
        }
    }
    z
}

/// Chunks per block of [`interleave`].
const BLOCK: usize = 16;

/// The nearest-first `chunks` reordered for `workers` threads that split the list into
/// contiguous runs (rayon's halving): blocks of [`BLOCK`] chunks dealt round-robin into
/// `workers` runs, each still nearest first. Without it the first worker takes the near half
/// and the second the far half at the same time, so the far half is drawn before what hides
/// it; dealt out, both go from near to far together (4 samples: 18.6 M -> 16.2-16.6 M fragments
/// tested, setup+raster 405.6 -> 364.2 ms, median of 7 alternating runs; one sample: no
/// change). One worker keeps the plain order.
pub fn interleave(chunks: &[Chunk], workers: usize) -> Vec<Chunk> {
    let workers = workers.max(1);
    let blocks: Vec<&[Chunk]> = chunks.chunks(BLOCK).collect();
    (0..workers)
        .flat_map(|w| blocks.iter().skip(w).step_by(workers))
        .flat_map(|b| b.iter().copied())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interleaving_deals_blocks_and_keeps_each_run_in_order() {
        let chunks: Vec<Chunk> = (0..100)
            .map(|k| Chunk {
                draw: 0,
                start: k,
                end: k + 1,
            })
            .collect();
        assert_eq!(interleave(&chunks, 1), chunks);
        assert_eq!(interleave(&chunks, 0), chunks);
        let two = interleave(&chunks, 2);
        let starts: Vec<usize> = two.iter().map(|c| c.start).collect();
        // Blocks 0, 2, 4, 6 (chunks 0-15, 32-47, 64-79, 96-99), then blocks 1, 3, 5.
        let mut expect: Vec<usize> = Vec::new();
        for b in [0, 2, 4, 6, 1, 3, 5] {
            expect.extend(b * BLOCK..((b + 1) * BLOCK).min(100));
        }
        assert_eq!(starts, expect);
        let mut sorted = starts.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..100).collect::<Vec<_>>(), "a permutation");
    }
}
