//! Clip, set up and rasterize into a visibility buffer.
//!
//! Threads take [`Chunk`]s in turn; each triangle is classified (culled, inside, clipped), set
//! up once ([`Setup`]) and every sample it covers (fill rule of [`Setup`]) is depth-tested
//! against the frame's visibility buffer.
//!
//! The buffer keeps, per sample, the least `(depth, reference)` pair packed in one `u64`:
//! window depth first (cleared to 1.0, as glClearDepth; only `depth < 1` passes), then the
//! [`PrimRef`], which orders primitives as submitted. That is exactly what a forward renderer
//! with depth test `less` keeps (the nearest fragment, and among equally near ones the first
//! submitted), but as a minimum it does not depend on the order fragments arrive in, so
//! threads update it with atomic `fetch_min` and the result is the same for any thread count
//! and any schedule.

use super::bin::Chunk;
use super::clip::{classify, ClipVertex, Clipped};
use super::draw::{padded, triangle_ref, ClippedTri, Draw, PrimRef, NONE, PIECE_BITS};
use super::probe::{FragmentCounts, Probe, Span};
use super::setup::{sample_x, to_window, Edge, Reject, SamplePattern, Setup};
use super::stats::Counters;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use wide::i32x8;

/// Maps a depth to a `u32` whose unsigned order is the float order (`-0.0` as `+0.0`).
#[inline(always)]
fn ordered(z: f32) -> u32 {
    let b = (z + 0.0).to_bits();
    if b >> 31 == 1 {
        !b
    } else {
        b | 0x8000_0000
    }
}

#[inline(always)]
fn unordered(k: u32) -> f32 {
    f32::from_bits(if k >> 31 == 1 { k & 0x7fff_ffff } else { !k })
}

/// Per sample, the nearest primitive so far and its depth. Sample `j` of pixel `(x, y)` is
/// cell `(y * width + x) * samples + j`.
pub struct VisBuffer {
    pub width: u32,
    pub height: u32,
    pub pattern: SamplePattern,
    cells: Vec<AtomicU64>,
    /// Fragments per sample, when a probe asked for pixel maps (empty otherwise).
    pub counts: FragmentCounts,
}

const CLEAR: u64 = ((0xbf80_0000u64) << 32) | NONE as u64; // ordered(1.0), NONE

impl VisBuffer {
    /// A cleared buffer with the standard pattern of `samples` per pixel.
    pub fn new(width: u32, height: u32, samples: u32) -> Self {
        Self::with_counts(width, height, samples, false)
    }

    /// [`VisBuffer::new`], counting the fragments of every sample if `count`.
    pub fn with_counts(width: u32, height: u32, samples: u32, count: bool) -> Self {
        let pattern = SamplePattern::standard(samples);
        let n = width as usize * height as usize * pattern.count();
        VisBuffer {
            width,
            height,
            pattern,
            // Cleared in parallel: at 4 samples and 1080p it is 66 MB.
            cells: (0..n)
                .into_par_iter()
                .map(|_| AtomicU64::new(CLEAR))
                .collect(),
            counts: if count {
                FragmentCounts::new(n)
            } else {
                FragmentCounts::default()
            },
        }
    }

    pub fn samples(&self) -> usize {
        self.pattern.count()
    }

    /// The depth test of one fragment at sample `i`: kept if nearer than what the sample
    /// holds, or as near and submitted earlier. Returns whether it passed when tested (a
    /// nearer fragment may still replace it later).
    #[inline(always)]
    pub fn test(&self, i: usize, z: f32, r: PrimRef) -> bool {
        // NaN fails too, as the GPU's depth test would.
        if z.partial_cmp(&1.0) != Some(std::cmp::Ordering::Less) {
            return false;
        }
        let v = ((ordered(z) as u64) << 32) | r as u64;
        let cell = &self.cells[i];
        if v < cell.load(Relaxed) {
            cell.fetch_min(v, Relaxed);
            true
        } else {
            false
        }
    }

    /// Depth and primitive kept at cell `i` ([`NONE`] and 1.0 where nothing was drawn).
    #[inline]
    pub fn get(&self, i: usize) -> (f32, PrimRef) {
        let v = self.cells[i].load(Relaxed);
        (unordered((v >> 32) as u32), v as u32)
    }
}

/// What rasterization leaves besides the visibility buffer.
pub struct RasterOut {
    /// The triangles made by clipping, sorted by reference.
    pub clipped: Vec<ClippedTri>,
    pub counters: Counters,
    /// One per chunk, if the probe traces.
    spans: Vec<Span>,
}

impl RasterOut {
    fn new() -> Self {
        RasterOut {
            clipped: Vec::new(),
            counters: Counters::default(),
            spans: Vec::new(),
        }
    }
}

/// Rasterizes every chunk, in parallel. Chunks are split between threads in contiguous runs
/// (rayon's halving), so threads work on distant parts of the stream and rarely write the
/// same cache lines.
pub fn raster(
    draws: &[Draw<'_>],
    bases: &[usize],
    chunks: &[Chunk],
    vis: &VisBuffer,
    probe: &Probe,
) -> RasterOut {
    let mut out = chunks
        .par_iter()
        .fold(RasterOut::new, |mut o, ch| {
            let t = std::time::Instant::now();
            let (clipped, c) = (&mut o.clipped, &mut o.counters);
            if vis.counts.is_on() {
                raster_chunk::<true, true>(draws, bases[ch.draw], ch, vis, clipped, c);
            } else {
                raster_chunk::<false, true>(draws, bases[ch.draw], ch, vis, clipped, c);
            }
            if probe.trace {
                o.spans.push(Span::since("raster chunk", t, None));
            }
            o
        })
        .reduce(RasterOut::new, |mut a, mut b| {
            a.clipped.append(&mut b.clipped);
            a.counters.add(&b.counters);
            a.spans.append(&mut b.spans);
            a
        });
    out.clipped.sort_unstable_by_key(|c| c.r);
    probe.record(std::mem::take(&mut out.spans));
    out
}

/// Classifies, clips and sets up every chunk's triangles in parallel, as [`raster`] does, but
/// rasterizes nothing: what the profiler times to split `setup+raster`. Returns the counters
/// (no fragments).
pub fn setup_only(
    draws: &[Draw<'_>],
    bases: &[usize],
    chunks: &[Chunk],
    vis: &VisBuffer,
) -> Counters {
    chunks
        .par_iter()
        .fold(RasterOut::new, |mut o, ch| {
            let (clipped, c) = (&mut o.clipped, &mut o.counters);
            raster_chunk::<false, false>(draws, bases[ch.draw], ch, vis, clipped, c);
            o
        })
        .map(|o| o.counters)
        .reduce(Counters::default, |mut a, b| {
            a.add(&b);
            a
        })
}

fn raster_chunk<const COUNT: bool, const RASTER: bool>(
    draws: &[Draw<'_>],
    base: usize,
    ch: &Chunk,
    vis: &VisBuffer,
    clipped: &mut Vec<ClippedTri>,
    c: &mut Counters,
) {
    let draw = &draws[ch.draw];
    let mut batch = [[0u32; 3]; 256];
    for b0 in (ch.start..ch.end).step_by(batch.len()) {
        let batch = &mut batch[..(ch.end - b0).min(256)];
        draw.indices.fill(b0, batch);
        for (t, tri) in (b0..).zip(batch.iter()) {
            raster_triangle::<COUNT, RASTER>(
                draw,
                ch.draw,
                *tri,
                triangle_ref(base + t),
                vis,
                clipped,
                c,
            );
        }
    }
}

/// Classifies, clips, sets up and rasterizes triangle `r` (vertex indices `tri`).
#[inline(always)]
fn raster_triangle<const COUNT: bool, const RASTER: bool>(
    draw: &Draw<'_>,
    d: usize,
    tri: [u32; 3],
    r: PrimRef,
    vis: &VisBuffer,
    clipped: &mut Vec<ClippedTri>,
    c: &mut Counters,
) {
    let (width, height) = (vis.width, vis.height);
    let vb = draw.vertices;
    c.triangles_in += 1;
    let idx = tri.map(|i| i as usize);
    let codes = idx.map(|i| vb.code[i]);
    let clip = || idx.map(|i| vb.clip_position(i, width, height));
    match classify(codes, clip, || idx.map(|i| padded(vb.varyings(i)))) {
        Clipped::Culled => c.triangles_culled += 1,
        Clipped::Inside => {
            let pos = idx.map(|i| vb.pos[i]);
            if let Some(s) = set_up(pos, vis, c) {
                if draw.cull.drops(s.front_facing()) {
                    c.triangles_backface += 1;
                } else {
                    raster_setup::<COUNT, RASTER>(vis, &s, r, c);
                }
            }
        }
        Clipped::Polygon(fan) => {
            c.triangles_clipped += 1;
            for (rk, v) in fan_pieces(&fan, r, width, height) {
                if let Some(s) = set_up(v.map(|cv| cv.pos), vis, c) {
                    if draw.cull.drops(s.front_facing()) {
                        c.triangles_backface += 1;
                        continue;
                    }
                    clipped.push(ClippedTri {
                        r: rk,
                        draw: d as u32,
                        v,
                    });
                    raster_setup::<COUNT, RASTER>(vis, &s, rk, c);
                }
            }
        }
    }
}

#[inline(always)]
fn raster_setup<const COUNT: bool, const RASTER: bool>(
    vis: &VisBuffer,
    s: &Setup,
    r: PrimRef,
    c: &mut Counters,
) {
    if !RASTER {
        // Setup only (the profiler's split of the stage): keep the setup from being
        // optimized away.
        std::hint::black_box(s);
        return;
    }
    if vis.samples() == 1 {
        rasterize::<COUNT>(vis, s, r, c);
    } else {
        rasterize_samples::<COUNT>(vis, s, r, c);
    }
}

/// The triangles of triangle `r`'s clipped polygon fan, in window form, with their references
/// (`r | (1 + k)` for piece `k`).
pub(super) fn fan_pieces(
    fan: &[ClipVertex],
    r: PrimRef,
    width: u32,
    height: u32,
) -> impl Iterator<Item = (PrimRef, [ClipVertex; 3])> + '_ {
    fan.chunks_exact(3).enumerate().map(move |(k, tri)| {
        debug_assert!(k + 1 < 1 << PIECE_BITS);
        // Clipped vertices are in front of the eye and in the guard band.
        let v = [tri[0], tri[1], tri[2]].map(|mut cv| {
            cv.pos = to_window(cv.pos, width, height);
            cv
        });
        (r | (k as PrimRef + 1), v)
    })
}

/// Sets a triangle up for the buffer's sample pattern, counting why it was dropped.
#[inline(always)]
pub(super) fn set_up(pos: [glam::Vec4; 3], vis: &VisBuffer, c: &mut Counters) -> Option<Setup> {
    let set = if vis.samples() == 1 {
        Setup::new(pos, vis.width, vis.height)
    } else {
        Setup::with_samples(pos, vis.width, vis.height, &vis.pattern)
    };
    match set {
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

/// The run `lo..=hi` (relative to the row's first pixel, `last` its final one) where every
/// edge value `row[k] + x * step_x` reaches `m[k]`; `lo > hi` when there is none. A row of a
/// convex triangle covers one run, so solving each edge exactly visits no pixel outside it.
#[inline(always)]
fn row_run(row: [i64; 3], edges: &[Edge; 3], m: [i64; 3], last: i64) -> (i64, i64) {
    let (mut lo, mut hi) = (0i64, last);
    for k in 0..3 {
        let (e, step) = (row[k], edges[k].step_x);
        if step > 0 {
            if e < m[k] {
                lo = lo.max((m[k] - e + step - 1) / step);
            }
        } else if step < 0 {
            if e < m[k] {
                hi = -1;
            } else {
                hi = hi.min((e - m[k]) / -step);
            }
        } else if e < m[k] {
            hi = -1;
        }
    }
    (lo, hi)
}

/// Adds one step of each edge (`step_x` or `step_y`).
#[inline(always)]
fn step(e: &mut [i64; 3], edges: &[Edge; 3], along: fn(&Edge) -> i64) {
    for k in 0..3 {
        e[k] += along(&edges[k]);
    }
}

/// A triangle's edge offsets from a pixel's centre to each of its samples, and the bound
/// each centre edge value must reach for some sample to be inside (pixels that miss it
/// hold no covered sample).
pub(super) struct SampleDeltas {
    delta: [[i64; 3]; 16],
    n: usize,
    pub reach: [i64; 3],
}

impl SampleDeltas {
    #[inline]
    pub(super) fn new(s: &Setup, pattern: &SamplePattern) -> Self {
        let n = pattern.count();
        let mut delta = [[0i64; 3]; 16];
        for (d, &o) in delta.iter_mut().zip(&pattern.offsets) {
            *d = [0, 1, 2].map(|k| s.sample_delta(k, o));
        }
        let reach =
            [0, 1, 2].map(|k| s.min_edge[k] - delta[..n].iter().map(|d| d[k]).max().unwrap());
        SampleDeltas { delta, n, reach }
    }

    /// The edge values of each sample, given the pixel centre's.
    #[inline(always)]
    pub(super) fn samples(&self, e: [i64; 3]) -> impl Iterator<Item = [i64; 3]> + '_ {
        self.delta[..self.n]
            .iter()
            .map(move |d| [e[0] + d[0], e[1] + d[1], e[2] + d[2]])
    }
}

/// Calls `f(x, y, e)` for every pixel of rows `ya..=yb` in the triangle's run, where every
/// centre edge value `e` reaches `reach` (the fill rule's bounds for one sample per pixel,
/// [`SampleDeltas::reach`] for several): the one traversal that rasterization and blending
/// share.
#[inline(always)]
pub(super) fn for_each_pixel(
    s: &Setup,
    reach: [i64; 3],
    ya: i32,
    yb: i32,
    mut f: impl FnMut(i32, i32, [i64; 3]),
) {
    let edges = s.edges_from(s.min_x, ya);
    let last = (s.max_x - s.min_x) as i64;
    let mut row = edges.map(|e| e.origin);
    for py in ya..=yb {
        let (lo, hi) = row_run(row, &edges, reach, last);
        let mut e = [0, 1, 2].map(|k| row[k] + lo * edges[k].step_x);
        for px in lo..=hi {
            f(s.min_x + px as i32, py, e);
            step(&mut e, &edges, |e| e.step_x);
        }
        step(&mut row, &edges, |e| e.step_y);
    }
}

/// Every covered sample of the triangle, depth-tested: one sample per pixel at its centre.
/// `COUNT`: also count fragments per sample (for the profiler's maps).
#[inline]
fn rasterize<const COUNT: bool>(vis: &VisBuffer, s: &Setup, r: PrimRef, c: &mut Counters) {
    let width = vis.width as usize;
    let plane = s.depth_plane();
    let fragment = |x: i32, y: i32, e: [i64; 3], c: &mut Counters| {
        debug_assert!(s.inside(e));
        c.fragments += 1;
        let i = y as usize * width + x as usize;
        c.depth_rejected += !vis.test(i, plane.depth(e), r) as u64;
        if COUNT {
            vis.counts.add(i);
        }
    };
    if s.min_x == s.max_x && s.min_y == s.max_y {
        // One candidate pixel, which setup found covered: far water is mostly these.
        let (sx, sy) = (sample_x(s.min_x), sample_x(s.min_y));
        fragment(s.min_x, s.min_y, [0, 1, 2].map(|k| s.edge_at(k, sx, sy)), c);
    } else if s.is_small() {
        for_each_pixel_small(s, |x, y, e| fragment(x, y, e, c));
    } else {
        for_each_pixel(s, s.min_edge, s.min_y, s.max_y, |x, y, e| {
            fragment(x, y, e, c)
        });
    }
}

/// [`for_each_pixel`] for a [`Setup::is_small`] triangle (one sample per pixel), the same
/// pixels in the same order: each row's eight edge values in `i32` lanes (exact: they stay
/// below 2^24 so near the corners), the covered pixels read from the lanes' mask. Far water
/// is mostly such triangles, and solving each row's run costs divisions this does not.
#[inline(always)]
fn for_each_pixel_small(s: &Setup, mut f: impl FnMut(i32, i32, [i64; 3])) {
    let edges = s.edges_from(s.min_x, s.min_y);
    let lane = i32x8::new([0, 1, 2, 3, 4, 5, 6, 7]);
    let live = lane.simd_lt(i32x8::splat(s.max_x - s.min_x + 1));
    let along = edges.map(|e| lane * i32x8::splat(e.step_x as i32));
    let min = s.min_edge.map(|m| i32x8::splat(m as i32));
    let mut row = edges.map(|e| e.origin);
    for py in s.min_y..=s.max_y {
        let inside = |k: usize| (i32x8::splat(row[k] as i32) + along[k]).simd_ge(min[k]);
        let mut bits = (live & inside(0) & inside(1) & inside(2)).to_bitmask();
        while bits != 0 {
            let px = bits.trailing_zeros() as i64;
            f(
                s.min_x + px as i32,
                py,
                [0, 1, 2].map(|k| row[k] + px * edges[k].step_x),
            );
            bits &= bits - 1;
        }
        step(&mut row, &edges, |e| e.step_y);
    }
}

/// [`rasterize`] for several samples per pixel: each sample's edge values are the centre's
/// plus a constant per sample and edge; pixels are visited where any sample may be inside.
#[inline]
fn rasterize_samples<const COUNT: bool>(vis: &VisBuffer, s: &Setup, r: PrimRef, c: &mut Counters) {
    let n = vis.pattern.count();
    let width = vis.width as usize;
    let deltas = SampleDeltas::new(s, &vis.pattern);
    let plane = s.depth_plane();
    for_each_pixel(s, deltas.reach, s.min_y, s.max_y, |x, y, e| {
        let cell = (y as usize * width + x as usize) * n;
        for (j, es) in deltas.samples(e).enumerate() {
            if s.inside(es) {
                c.fragments += 1;
                c.depth_rejected += !vis.test(cell + j, plane.depth(es), r) as u64;
                if COUNT {
                    vis.counts.add(cell + j);
                }
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordered_depth_keys_follow_float_order() {
        let zs = [
            f32::NEG_INFINITY,
            -2.0,
            -1e-30,
            -0.0,
            1e-38,
            0.25,
            0.5,
            0.999_999_94,
            1.0,
            3.0,
            f32::INFINITY,
        ];
        for w in zs.windows(2) {
            let (a, b) = (ordered(w[0]), ordered(w[1]));
            assert!(a < b || (w[0] == w[1]), "{} {}", w[0], w[1]);
        }
        assert_eq!(ordered(-0.0), ordered(0.0));
        for z in zs {
            assert_eq!(unordered(ordered(z)), z + 0.0);
        }
        assert_eq!(CLEAR >> 32, ordered(1.0) as u64);
    }

    #[test]
    fn small_and_one_pixel_paths_visit_the_general_paths_pixels() {
        // Random triangles up to 7 pixels across, anywhere on and off a 24x16 target, in both
        // windings: the lane path visits exactly the pixels (and edge values) of the general
        // traversal, in the same order.
        let mut rng = crate::geometry::rng::Rng::new(7);
        let mut small = 0;
        for _ in 0..20_000 {
            let (cx, cy) = (rng.uniform(-6.0, 30.0), rng.uniform(-6.0, 22.0));
            let size = rng.uniform(0.0, 7.5);
            let pos = [0; 3].map(|_| {
                glam::Vec4::new(
                    cx + rng.uniform(-0.5, 0.5) * size,
                    cy + rng.uniform(-0.5, 0.5) * size,
                    0.5,
                    1.0,
                )
            });
            let Ok(s) = Setup::new(pos, 24, 16) else {
                continue;
            };
            let mut general = Vec::new();
            for_each_pixel(&s, s.min_edge, s.min_y, s.max_y, |x, y, e| {
                general.push((x, y, e))
            });
            if s.min_x == s.max_x && s.min_y == s.max_y {
                // The one-pixel path: setup found the centre covered, so it is the one visit.
                let (sx, sy) = (sample_x(s.min_x), sample_x(s.min_y));
                let e = [0, 1, 2].map(|k| s.edge_at(k, sx, sy));
                assert_eq!(general, vec![(s.min_x, s.min_y, e)], "{s:?}");
            }
            if s.is_small() {
                small += 1;
                let mut lanes = Vec::new();
                for_each_pixel_small(&s, |x, y, e| lanes.push((x, y, e)));
                assert_eq!(lanes, general, "{s:?}");
            }
        }
        assert!(small > 4_000, "{small} small triangles");
    }

    #[test]
    fn buffer_keeps_nearest_then_first_submitted() {
        let vis = VisBuffer::new(2, 1, 1);
        assert_eq!(vis.get(0), (1.0, NONE));
        vis.test(0, 0.5, 16);
        vis.test(0, 0.5, 24);
        vis.test(0, 0.75, 8);
        assert_eq!(vis.get(0), (0.5, 16));
        vis.test(0, 0.5, 8);
        assert_eq!(vis.get(0), (0.5, 8));
        // Depth 1 (the clear value) and NaN fail, as `less` against a buffer cleared to 1.
        vis.test(1, 1.0, 8);
        vis.test(1, f32::NAN, 8);
        assert_eq!(vis.get(1), (1.0, NONE));
    }
}
