//! Clip, set up and bin: every triangle of every draw is classified (culled, inside,
//! clipped), set up, and its reference appended to each screen tile its bounding box
//! touches.
//!
//! Work is split into fixed chunks of submission order; each chunk bins into its own lists,
//! and a tile's primitives are its lists read chunk by chunk ([`Bins::tile`]), so every tile
//! sees them in submission order whatever the thread count, with no merged copy.

use super::clip::{classify, Clipped};
use super::draw::{padded, ClippedTri, Draw, PrimRef, Prims, CLIPPED};
use super::setup::{to_window, Reject, Setup};
use super::stats::Counters;
use rayon::prelude::*;

/// Tile side in pixels.
pub const TILE: u32 = 64;
const CHUNK: usize = 1 << 15;

/// The binned frame: per chunk, one primitive list per tile (row-major tiles).
pub struct Bins {
    pub tiles_x: u32,
    pub tiles_y: u32,
    chunks: Vec<ChunkBins>,
}

struct ChunkBins {
    lists: Vec<Vec<PrimRef>>,
    /// Where this chunk's clipped triangles start in the merged store.
    clipped_offset: PrimRef,
}

impl Bins {
    pub fn tile_count(&self) -> usize {
        (self.tiles_x * self.tiles_y) as usize
    }

    /// The primitives of tile `t` in submission order.
    pub fn tile(&self, t: usize) -> impl Iterator<Item = PrimRef> + '_ {
        self.chunks.iter().flat_map(move |c| {
            c.lists[t].iter().map(move |&r| {
                if r & CLIPPED != 0 {
                    r + c.clipped_offset
                } else {
                    r
                }
            })
        })
    }
}

struct ChunkOut {
    lists: Vec<Vec<PrimRef>>,
    clipped: Vec<ClippedTri>,
    counters: Counters,
}

/// Bins all draws for a `width` x `height` target. Clipped triangles go into `prims`.
pub fn bin(prims: &mut Prims<'_>, width: u32, height: u32, counters: &mut Counters) -> Bins {
    let tiles_x = width.div_ceil(TILE);
    let tiles_y = height.div_ceil(TILE);
    let ntiles = (tiles_x * tiles_y) as usize;
    let draws: &[Draw] = prims.draws;
    let mut jobs = Vec::new();
    for (d, draw) in draws.iter().enumerate() {
        let n = draw.indices.triangle_count();
        let mut s = 0;
        while s < n {
            jobs.push((d, s, (s + CHUNK).min(n)));
            s += CHUNK;
        }
    }
    let bases = &prims.bases;
    let outs: Vec<ChunkOut> = jobs
        .par_iter()
        .map(|&(d, start, end)| {
            let draw = &draws[d];
            let mut out = ChunkOut {
                lists: vec![Vec::new(); ntiles],
                clipped: Vec::new(),
                counters: Counters::default(),
            };
            let c = &mut out.counters;
            let vb = draw.vertices;
            for t in start..end {
                c.triangles_in += 1;
                let idx = draw.indices.triangle(t).map(|i| i as usize);
                let codes = idx.map(|i| vb.code[i]);
                let clip = || idx.map(|i| vb.clip_position(i, width, height));
                match classify(codes, clip, || idx.map(|i| padded(vb.varyings(i)))) {
                    Clipped::Culled => c.triangles_culled += 1,
                    Clipped::Inside => {
                        let pos = idx.map(|i| vb.pos[i]);
                        if let Some(s) = set_up(pos, width, height, c) {
                            push(&mut out.lists, tiles_x, &s, (bases[d] + t) as PrimRef, c);
                        }
                    }
                    Clipped::Polygon(fan) => {
                        c.triangles_clipped += 1;
                        for tri in fan.chunks_exact(3) {
                            // Clipped vertices are in front of the eye and in the guard band.
                            let mut v = [tri[0], tri[1], tri[2]];
                            for cv in &mut v {
                                cv.pos = to_window(cv.pos, width, height);
                            }
                            let pos = v.map(|cv| cv.pos);
                            if let Some(s) = set_up(pos, width, height, c) {
                                let r = CLIPPED | out.clipped.len() as PrimRef;
                                out.clipped.push(ClippedTri { draw: d as u32, v });
                                push(&mut out.lists, tiles_x, &s, r, c);
                            }
                        }
                    }
                }
            }
            out
        })
        .collect();
    let mut chunks = Vec::with_capacity(outs.len());
    for o in outs {
        let clipped_offset = prims.clipped.len() as PrimRef;
        prims.clipped.extend_from_slice(&o.clipped);
        counters.add(&o.counters);
        chunks.push(ChunkBins {
            lists: o.lists,
            clipped_offset,
        });
    }
    counters.tiles = ntiles as u64;
    Bins {
        tiles_x,
        tiles_y,
        chunks,
    }
}

fn set_up(pos: [glam::Vec4; 3], width: u32, height: u32, c: &mut Counters) -> Option<Setup> {
    match Setup::new(pos, width, height) {
        Ok(s) => {
            c.triangles_set_up += 1;
            Some(s)
        }
        Err(Reject::Degenerate) => {
            c.triangles_degenerate += 1;
            None
        }
        Err(Reject::NoSample) => {
            c.triangles_no_sample += 1;
            None
        }
    }
}

fn push(lists: &mut [Vec<PrimRef>], tiles_x: u32, s: &Setup, r: PrimRef, c: &mut Counters) {
    let (tx0, tx1) = (s.min_x as u32 / TILE, s.max_x as u32 / TILE);
    let (ty0, ty1) = (s.min_y as u32 / TILE, s.max_y as u32 / TILE);
    for ty in ty0..=ty1 {
        for tx in tx0..=tx1 {
            lists[(ty * tiles_x + tx) as usize].push(r);
            c.bin_entries += 1;
        }
    }
}
