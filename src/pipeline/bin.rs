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
