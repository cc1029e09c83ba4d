//! Clip, set up and rasterize into a visibility buffer.
//!
//! Threads take [`Chunk`]s in turn; each triangle is classified (culled, inside, clipped), set
//! up once ([`Setup`]) and every sample it covers (fill rule of [`Setup`]) is depth-tested
//! against the frame's visibility buffer, except where a coarse depth buffer (a bound per
//! 4x4-pixel tile, refreshed after every batch of triangles) shows the triangle hidden: far
//! water behind nearer waves and cloud spheres behind nearer ones are mostly skipped so,
//! without changing any sample's result. The coarse test runs first on the corners' float
//! bounds, before setup (most hidden triangles are never set up), and again per tile. The
//! first test and the outcode culling run a batch at a time, eight triangles at once, in
//! [`triage`](super::triage).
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
use super::draw::{triangle_ref, ClippedTri, Draw, PrimRef, NONE, PIECE_BITS};
use super::probe::{FragmentCounts, Probe, Span};
use super::setup;
use super::setup::{sample_x, to_window, Edge, Reject, SamplePattern, Setup};
use super::stats::Counters;
use super::triage;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering::Relaxed};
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

/// Side of a coarse depth tile in pixels (a power of two: tile `(x >> TILE_BITS, y >> TILE_BITS)`).
pub(super) const TILE_BITS: u32 = 2;

/// Per sample, the nearest primitive so far and its depth. Sample `j` of pixel `(x, y)` is
/// cell `(y * width + x) * samples + j`.
pub struct VisBuffer {
    pub width: u32,
    pub height: u32,
    pub pattern: SamplePattern,
    cells: Vec<AtomicU64>,
    /// The coarse depth buffer: per 4x4-pixel tile (row-major, `tiles_x` per row), an upper
    /// bound of the depth key ([`ordered`]) that every sample of the tile holds. A triangle
    /// whose every sample lies further back than its tiles' bounds would fail the depth test
    /// everywhere, so the rasterizer skips it (or those tiles of it) without touching a cell.
    /// Bounds only fall, and only to a maximum read from the tile's cells, which themselves
    /// only fall: so a bound holds from the moment it is stored, whatever other threads do,
    /// and skipping changes no cell's final value.
    zmax: Vec<AtomicU32>,
    tiles_x: usize,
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
        let tiles_x = (width as usize).div_ceil(1 << TILE_BITS);
        let tiles = tiles_x * (height as usize).div_ceil(1 << TILE_BITS);
        VisBuffer {
            width,
            height,
            pattern,
            zmax: (0..tiles).map(|_| AtomicU32::new(ordered(1.0))).collect(),
            tiles_x,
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
        let mut old = cell.load(Relaxed);
        if v >= old {
            return false;
        }
        // `fetch_min` from the value just read (it would load the cell again first).
        while let Err(now) = cell.compare_exchange_weak(old, v, Relaxed, Relaxed) {
            if v >= now {
                break;
            }
            old = now;
        }
        true
    }

    /// The coarse tile that holds pixel `(x, y)`.
    #[inline(always)]
    fn tile(&self, x: i32, y: i32) -> usize {
        (y as usize >> TILE_BITS) * self.tiles_x + (x as usize >> TILE_BITS)
    }

    /// Whether every sample of tile `t` holds a depth nearer than `key` (so a fragment at
    /// least that far fails there whatever its reference).
    #[inline(always)]
    fn occludes(&self, t: usize, key: u32) -> bool {
        key > self.zmax[t].load(Relaxed)
    }

    /// Whether the tiles of pixels `(x0..=x1, y0..=y1)` all hide depth `key`.
    #[inline(always)]
    fn occludes_box(&self, x0: i32, y0: i32, x1: i32, y1: i32, key: u32) -> bool {
        let t0 = self.tile(x0, y0);
        let (w, h) = (
            ((x1 >> TILE_BITS) - (x0 >> TILE_BITS)) as usize,
            ((y1 >> TILE_BITS) - (y0 >> TILE_BITS)) as usize,
        );
        match (w, h) {
            (0, 0) => self.occludes(t0, key),
            // Boxes of up to 3x3 tiles (small triangles); larger ones are tested per tile
            // as they are traversed.
            // (Exclusive ranges and plain loops: the inclusive-range `all` was a call of its
            // own per triangle.)
            _ if w <= 2 && h <= 2 => {
                for j in 0..h + 1 {
                    let row = t0 + j * self.tiles_x;
                    for t in row..row + w + 1 {
                        if !self.occludes(t, key) {
                            return false;
                        }
                    }
                }
                true
            }
            _ => false,
        }
    }

    /// Whether the coarse depth buffer shows a triangle (window positions, inside the guard
    /// band) hidden before it is set up: its depth can be no nearer than its corners' least
    /// (with [`nearest_key`]'s margin), and its samples lie in [`float_box`]. Boxes of more
    /// than 3x3 tiles are left to setup.
    #[inline(always)]
    pub(super) fn hides(&self, pos: &[glam::Vec4; 3]) -> bool {
        let Some((x0, y0, x1, y1)) = float_box(pos, self.width, self.height) else {
            return false;
        };
        let [a, b, c] = pos;
        let lo = min(min(a.z, b.z), c.z) as f64;
        let big = max(max(a.z.abs(), b.z.abs()), c.z.abs()) as f64;
        let key = ordered((lo - big * (1.0 / (1u64 << 20) as f64)) as f32);
        self.occludes_box(x0, y0, x1, y1, key)
    }

    /// Coarse tiles per row.
    #[inline(always)]
    pub(super) fn tiles_x(&self) -> usize {
        self.tiles_x
    }

    /// The coarse bound of tile `t` (see [`VisBuffer::zmax`](Self)).
    #[inline(always)]
    pub(super) fn tile_bound(&self, t: usize) -> u32 {
        self.zmax[t].load(Relaxed)
    }

    /// Random coarse bounds (some tiles cleared, the rest random depths), for tests of the
    /// coarse test alone.
    #[cfg(test)]
    pub(super) fn randomize_bounds(&self, rng: &mut crate::geometry::rng::Rng) {
        for b in &self.zmax {
            let z = rng.uniform(-0.2, 1.2);
            b.store(ordered(if z > 1.0 { 1.0 } else { z }), Relaxed);
        }
    }

    /// Lowers the coarse bounds of the tiles in `dirty` to the greatest depth their samples
    /// hold now, and empties it.
    fn refresh(&self, dirty: &mut Dirty) {
        let n = self.samples();
        let (w, h) = (self.width as usize, self.height as usize);
        for &t in &dirty.list {
            let t = t as usize;
            let (x0, y0) = (
                (t % self.tiles_x) << TILE_BITS,
                (t / self.tiles_x) << TILE_BITS,
            );
            let (x1, y1) = (
                (x0 + (1 << TILE_BITS)).min(w),
                (y0 + (1 << TILE_BITS)).min(h),
            );
            let mut m = 0u32;
            for y in y0..y1 {
                for c in &self.cells[(y * w + x0) * n..(y * w + x1) * n] {
                    m = m.max((c.load(Relaxed) >> 32) as u32);
                }
            }
            self.zmax[t].fetch_min(m, Relaxed);
            dirty.bits[t >> 6] &= !(1 << (t & 63));
        }
        dirty.list.clear();
    }

    /// Depth and primitive kept at cell `i` ([`NONE`] and 1.0 where nothing was drawn).
    #[inline]
    pub fn get(&self, i: usize) -> (f32, PrimRef) {
        let v = self.cells[i].load(Relaxed);
        (unordered((v >> 32) as u32), v as u32)
    }
}

/// `min` and `max` as plain compares (one instruction each, where `f32::min` handles NaN
/// in several; a NaN corner gives a box that setup rejects anyway).
#[inline(always)]
fn min(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn max(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// How far [`float_box`] widens a triangle's float bounds, in pixels.
pub(super) const BOX_MARGIN: f32 = 1.0 / 128.0;

/// Inclusive pixel bounds, clamped to the target, that hold every pixel with a sample (of any
/// pattern) inside a triangle given by its float window positions: the pixels of its float
/// bounding box widened by more than snapping moves a corner (1/512 pixel) plus the `f32`
/// rounding of the widening (coordinates under 2^14). `None` where the clamp leaves none.
#[inline(always)]
fn float_box(pos: &[glam::Vec4; 3], width: u32, height: u32) -> Option<(i32, i32, i32, i32)> {
    let [a, b, c] = pos;
    // Truncation is floor for the positive values that matter; negative ones clamp to 0
    // (an extra tile only makes "hidden" harder to reach).
    let x0 = ((min(min(a.x, b.x), c.x) - BOX_MARGIN) as i32).max(0);
    let y0 = ((min(min(a.y, b.y), c.y) - BOX_MARGIN) as i32).max(0);
    let x1 = ((max(max(a.x, b.x), c.x) + BOX_MARGIN) as i32).min(width as i32 - 1);
    let y1 = ((max(max(a.y, b.y), c.y) + BOX_MARGIN) as i32).min(height as i32 - 1);
    (x0 <= x1 && y0 <= y1).then_some((x0, y0, x1, y1))
}

/// The coarse tiles one thread wrote nearer samples to since it last refreshed their bounds.
#[derive(Default)]
struct Dirty {
    bits: Vec<u64>,
    list: Vec<u32>,
}

impl Dirty {
    #[inline(always)]
    fn mark(&mut self, t: usize) {
        let (word, bit) = (t >> 6, 1u64 << (t & 63));
        if self.bits[word] & bit == 0 {
            self.bits[word] |= bit;
            self.list.push(t as u32);
        }
    }
}

/// The least depth key any sample inside a set-up triangle can have: below its corners'
/// least depth by more than interpolation can undershoot it. The depth plane's corner
/// differences are rounded to `f32` (relative error 2^-24 of differences at most twice the
/// greatest |z|), the weights of an inside sample are in [0, 1], and the result is rounded
/// once more: under 2^-21 of the greatest |z| in all, and the margin is twice that.
#[inline(always)]
fn nearest_key(s: &Setup) -> u32 {
    let lo = s.z[0].min(s.z[1]).min(s.z[2]) as f64;
    let big = s.z[0].abs().max(s.z[1].abs()).max(s.z[2].abs()) as f64;
    ordered((lo - big * (1.0 / (1u64 << 20) as f64)) as f32)
}

/// What rasterization leaves besides the visibility buffer.
pub struct RasterOut {
    /// The triangles made by clipping, sorted by reference.
    pub clipped: Vec<ClippedTri>,
    pub counters: Counters,
    /// One per chunk, if the probe traces.
    spans: Vec<Span>,
    /// This thread's tiles awaiting a coarse refresh.
    dirty: Dirty,
    /// A chunk's live runs ([`Indices::live_runs`](super::Indices::live_runs)), reused.
    runs: Vec<(usize, usize)>,
}

impl RasterOut {
    /// A worker's result, tracking the coarse tiles of `vis`.
    fn new(vis: &VisBuffer) -> Self {
        RasterOut {
            dirty: Dirty {
                bits: vec![0; vis.zmax.len().div_ceil(64)],
                list: Vec::new(),
            },
            ..Self::empty()
        }
    }

    /// An empty result to merge into (no tiles of its own to track).
    fn empty() -> Self {
        RasterOut {
            clipped: Vec::new(),
            counters: Counters::default(),
            spans: Vec::new(),
            dirty: Dirty::default(),
            runs: Vec::new(),
        }
    }

    fn merge(mut self, mut b: RasterOut) -> RasterOut {
        self.clipped.append(&mut b.clipped);
        self.counters.add(&b.counters);
        self.spans.append(&mut b.spans);
        self
    }
}

/// Rasterizes every chunk, in parallel. Chunks are split between threads in contiguous runs
/// (rayon's halving) of the order [`interleave`](super::bin::interleave) deals them into, so
/// each thread goes from near to far and threads work on different blocks of the stream.
pub fn raster(
    draws: &[Draw<'_>],
    bases: &[usize],
    chunks: &[Chunk],
    vis: &VisBuffer,
    probe: &Probe,
) -> RasterOut {
    let order = super::bin::interleave(chunks, rayon::current_num_threads());
    let mut out = order
        .par_iter()
        .fold(
            || RasterOut::new(vis),
            |mut o, ch| {
                let t = std::time::Instant::now();
                if vis.counts.is_on() {
                    raster_chunk::<true, true, i32x8>(draws, bases[ch.draw], ch, vis, &mut o);
                } else {
                    raster_chunk_fast(draws, bases[ch.draw], ch, vis, &mut o);
                }
                if probe.trace {
                    o.spans.push(Span::since("raster chunk", t, None));
                }
                o
            },
        )
        .reduce(RasterOut::empty, RasterOut::merge);
    out.clipped.sort_unstable_by_key(|c| c.r);
    probe.record(std::mem::take(&mut out.spans));
    out
}

/// Classifies, clips, coarse-tests (against `vis` as it stands, the finished frame's for the
/// profiler) and sets up every chunk's triangles in parallel, as [`raster`] does, but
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
        .fold(
            || RasterOut::new(vis),
            |mut o, ch| {
                raster_chunk::<false, false, i32x8>(draws, bases[ch.draw], ch, vis, &mut o);
                o
            },
        )
        .map(|o| o.counters)
        .reduce(Counters::default, |mut a, b| {
            a.add(&b);
            a
        })
}

/// [`raster_chunk`] without fragment counts, compiled for AVX2 where the CPU has it (the
/// same operations; the wider encodings only save instructions).
fn raster_chunk_fast(
    draws: &[Draw<'_>],
    base: usize,
    ch: &Chunk,
    vis: &VisBuffer,
    o: &mut RasterOut,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn avx2(draws: &[Draw<'_>], base: usize, ch: &Chunk, vis: &VisBuffer, o: &mut RasterOut) {
            raster_chunk::<false, true, avx2_lanes::I8Avx>(draws, base, ch, vis, o)
        }
        if crate::lane::has_avx2() {
            // SAFETY: the CPU supports AVX2 (run-time check in `has_avx2`).
            unsafe { avx2(draws, base, ch, vis, o) };
            return;
        }
    }
    raster_chunk::<false, true, i32x8>(draws, base, ch, vis, o)
}

/// Rasterizes one chunk, refreshing the coarse bounds of the tiles it wrote to after every
/// batch (so that later triangles, on any thread, can skip what it hides).
#[inline(always)]
fn raster_chunk<const COUNT: bool, const RASTER: bool, V: EdgeLanes>(
    draws: &[Draw<'_>],
    base: usize,
    ch: &Chunk,
    vis: &VisBuffer,
    o: &mut RasterOut,
) {
    let draw = &draws[ch.draw];
    let mut batch = [[0u32; 3]; triage::MAX];
    let mut live = 0;
    // The runs first, then the work in this function: a closure handed to `live_runs` is a
    // function of its own, compiled without the caller's AVX2.
    let mut runs = std::mem::take(&mut o.runs);
    runs.clear();
    draw.indices
        .live_runs(ch.start, ch.end, &mut |start, end| runs.push((start, end)));
    for &(start, end) in &runs {
        live += end - start;
        for b0 in (start..end).step_by(batch.len()) {
            let batch = &mut batch[..(end - b0).min(triage::MAX)];
            draw.indices.fill(b0, batch);
            // The batch's culled and hidden triangles end here (the profiler's fragment
            // counts test no depth).
            let fates = triage::triage(draw.vertices, batch, vis, !COUNT);
            let c = &mut o.counters;
            c.triangles_in += fates.culled + fates.hidden;
            c.triangles_culled += fates.culled;
            c.triangles_hidden += fates.hidden;
            #[cfg(target_arch = "x86_64")]
            let eights = V::AVX2 && RASTER;
            #[cfg(not(target_arch = "x86_64"))]
            let eights = false;
            if eights {
                #[cfg(target_arch = "x86_64")]
                raster_work_in_eights::<COUNT, V>(draw, ch.draw, base + b0, batch, &fates, vis, o);
            } else {
                for k in fates.each_work() {
                    let r = triangle_ref(base + b0 + k);
                    raster_triangle::<COUNT, RASTER, V>(draw, ch.draw, batch[k], r, vis, o);
                }
            }
            vis.refresh(&mut o.dirty);
        }
    }
    o.runs = runs;
    // The rest use a dropped vertex: culled, unfetched.
    let dropped = (ch.end - ch.start - live) as u64;
    o.counters.triangles_in += dropped;
    o.counters.triangles_culled += dropped;
}

/// The batch's work triangles (`first`: the global number of `batch[0]`) as
/// [`raster_triangle`] takes them one at a time, but those that need no clipping set up
/// eight at a time ([`setup::eight`]), the large ones of them still one at a time. The same
/// counters and rasterization; only the order differs (clipped and large triangles after
/// the others of their group or batch), which the visibility buffer does not see.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn raster_work_in_eights<const COUNT: bool, V: EdgeLanes>(
    draw: &Draw<'_>,
    d: usize,
    first: usize,
    batch: &[[u32; 3]],
    fates: &triage::Triage,
    vis: &VisBuffer,
    o: &mut RasterOut,
) {
    let mut g = Group {
        tris: [[0; 3]; 8],
        slot: [0; 8],
        n: 0,
        out: setup::Eight::default(),
    };
    for (w, (&work, &inside)) in fates.work.iter().zip(&fates.inside).enumerate() {
        let mut bits = work & inside;
        while bits != 0 {
            let k = w * 64 + bits.trailing_zeros() as usize;
            bits &= bits - 1;
            (g.tris[g.n], g.slot[g.n]) = (batch[k], k);
            g.n += 1;
            if g.n == 8 {
                raster_eight::<COUNT, V>(draw, d, first, batch, &mut g, vis, o);
            }
        }
    }
    if g.n > 0 {
        raster_eight::<COUNT, V>(draw, d, first, batch, &mut g, vis, o);
    }
    for (w, (&work, &inside)) in fates.work.iter().zip(&fates.inside).enumerate() {
        let mut bits = work & !inside;
        while bits != 0 {
            let k = w * 64 + bits.trailing_zeros() as usize;
            bits &= bits - 1;
            raster_triangle::<COUNT, true, V>(draw, d, batch[k], triangle_ref(first + k), vis, o);
        }
    }
}

/// Up to eight triangles that [`raster_eight`] sets up together.
#[cfg(target_arch = "x86_64")]
struct Group {
    tris: [[u32; 3]; 8],
    /// Each one's place in the batch.
    slot: [usize; 8],
    n: usize,
    out: setup::Eight,
}

/// [`raster_work_in_eights`] for one group (emptied after). A function, not a closure: a
/// closure is compiled on its own, without the caller's AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn raster_eight<const COUNT: bool, V: EdgeLanes>(
    draw: &Draw<'_>,
    d: usize,
    first: usize,
    batch: &[[u32; 3]],
    g: &mut Group,
    vis: &VisBuffer,
    o: &mut RasterOut,
) {
    let live = (1u32 << g.n) - 1;
    g.n = 0;
    let rules = setup::Rules {
        width: vis.width,
        height: vis.height,
        pattern: &vis.pattern,
        cull: draw.cull,
    };
    let e = &mut g.out;
    // SAFETY: `V::AVX2` holds only for the AVX2 lanes, made only after `has_avx2`.
    unsafe { setup::eight::set_up(&draw.vertices.pos, &g.tris, live, &rules, e) };
    let c = &mut o.counters;
    let count = |m: u32| m.count_ones() as u64;
    c.triangles_in += count(live & !e.scalar);
    c.triangles_degenerate += count(e.degenerate);
    c.triangles_no_sample += count(e.no_sample);
    c.triangles_set_up += count(e.ok | e.back);
    c.triangles_backface += count(e.back);
    let mut ok = e.ok;
    while ok != 0 {
        let l = ok.trailing_zeros() as usize;
        ok &= ok - 1;
        let r = triangle_ref(first + g.slot[l]);
        raster_setup::<COUNT, true, V>(vis, &e.setups[l], r, &mut o.counters, &mut o.dirty);
    }
    let mut large = e.scalar;
    while large != 0 {
        let l = large.trailing_zeros() as usize;
        large &= large - 1;
        let k = g.slot[l];
        raster_triangle::<COUNT, true, V>(draw, d, batch[k], triangle_ref(first + k), vis, o);
    }
}

/// Clips, sets up and rasterizes triangle `r` (vertex indices `tri`), which the front end
/// ([`triage`]) did not cull or show hidden.
#[inline(always)]
fn raster_triangle<const COUNT: bool, const RASTER: bool, V: EdgeLanes>(
    draw: &Draw<'_>,
    d: usize,
    tri: [u32; 3],
    r: PrimRef,
    vis: &VisBuffer,
    o: &mut RasterOut,
) {
    let (c, dirty) = (&mut o.counters, &mut o.dirty);
    let (width, height) = (vis.width, vis.height);
    let vb = draw.vertices;
    c.triangles_in += 1;
    let idx = tri.map(|i| i as usize);
    let codes = idx.map(|i| vb.code[i]);
    let clip = || idx.map(|i| vb.clip_position(i, width, height));
    match classify(codes, clip, || idx.map(|i| vb.varyings_padded(i))) {
        Clipped::Culled => c.triangles_culled += 1,
        Clipped::Inside => {
            let pos = idx.map(|i| vb.pos[i]);
            if let Some(s) = set_up(pos, vis, c) {
                if draw.cull.drops(s.front_facing()) {
                    c.triangles_backface += 1;
                } else {
                    raster_setup::<COUNT, RASTER, V>(vis, &s, r, c, dirty);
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
                    o.clipped.push(ClippedTri {
                        r: rk,
                        draw: d as u32,
                        v,
                    });
                    raster_setup::<COUNT, RASTER, V>(vis, &s, rk, c, dirty);
                }
            }
        }
    }
}

#[inline(always)]
fn raster_setup<const COUNT: bool, const RASTER: bool, V: EdgeLanes>(
    vis: &VisBuffer,
    s: &Setup,
    r: PrimRef,
    c: &mut Counters,
    dirty: &mut Dirty,
) {
    if !RASTER {
        // Setup only (the profiler's split of the stage): keep the setup from being
        // optimized away.
        std::hint::black_box(s);
        return;
    }
    // With fragment counts on (the depth-complexity map) every covered sample is tested.
    let key = nearest_key(s);
    if !COUNT && vis.occludes_box(s.min_x, s.min_y, s.max_x, s.max_y, key) {
        c.triangles_hidden += 1;
        return;
    }
    let hidden = |x: i32, y: i32| !COUNT && vis.occludes(vis.tile(x, y), key);
    if vis.samples() == 1 {
        rasterize::<COUNT, V>(vis, s, r, c, dirty, hidden);
    } else {
        by_sample_count!(
            vis.samples(),
            rasterize_samples_fast::<COUNT>(vis, s, r, c, dirty, hidden)
        );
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

/// A triangle's edge offsets from a pixel's centre to each of its `N` samples, and the bound
/// each centre edge value must reach for some sample to be inside (pixels that miss it
/// hold no covered sample). `N` is the pattern's count, known at compile time so that the
/// per-sample loops unroll ([`by_sample_count!`] picks it).
pub(super) struct SampleDeltas<const N: usize> {
    delta: [[i64; 3]; N],
    pub reach: [i64; 3],
}

impl<const N: usize> SampleDeltas<N> {
    /// # Panics
    /// If `pattern` does not have `N` samples.
    #[inline(always)]
    pub(super) fn new(s: &Setup, pattern: &SamplePattern) -> Self {
        let offsets: &[(i64, i64); N] = pattern.offsets[..]
            .try_into()
            .expect("the pattern has N samples");
        let delta = offsets.map(|o| [0, 1, 2].map(|k| s.sample_delta(k, o)));
        let reach = [0, 1, 2].map(|k| {
            let most = delta.iter().map(|d| d[k]).max().unwrap_or(0);
            s.min_edge[k] - most
        });
        SampleDeltas { delta, reach }
    }

    /// The edge values of each sample, given the pixel centre's.
    #[inline(always)]
    pub(super) fn samples(&self, e: [i64; 3]) -> impl Iterator<Item = [i64; 3]> + '_ {
        self.delta
            .iter()
            .map(move |d| [e[0] + d[0], e[1] + d[1], e[2] + d[2]])
    }
}

/// `$f::<N>($args)` with `N` the standard sample count `$n` (1, 2, 4, 8 or 16) as a
/// constant, for the const-generic per-sample loops.
macro_rules! by_sample_count {
    ($n:expr, $f:ident $(::<$($g:tt),*>)? ($($arg:expr),* $(,)?)) => {
        match $n {
            1 => $f::<$($($g,)*)? 1>($($arg),*),
            2 => $f::<$($($g,)*)? 2>($($arg),*),
            4 => $f::<$($($g,)*)? 4>($($arg),*),
            8 => $f::<$($($g,)*)? 8>($($arg),*),
            16 => $f::<$($($g,)*)? 16>($($arg),*),
            n => unreachable!("{n} samples: not a standard pattern"),
        }
    };
}
pub(super) use by_sample_count;

/// Calls `f(x, y, e)` for every pixel of rows `ya..=yb` in the triangle's run, where every
/// centre edge value `e` reaches `reach` (the fill rule's bounds for one sample per pixel,
/// [`SampleDeltas::reach`] for several), except in the coarse tiles where `hidden(x, y)`
/// (asked once per row and tile, at the run's first pixel in it): the one traversal that
/// rasterization and blending share.
#[inline(always)]
pub(super) fn for_each_pixel(
    s: &Setup,
    reach: [i64; 3],
    ya: i32,
    yb: i32,
    hidden: impl Fn(i32, i32) -> bool,
    mut f: impl FnMut(i32, i32, [i64; 3]),
) {
    let edges = s.edges_from(s.min_x, ya);
    let last = (s.max_x - s.min_x) as i64;
    let mut row = edges.map(|e| e.origin);
    // Half-open ranges (the bounds are pixel coordinates, far from overflow): an inclusive
    // range's iterator costs a test of its own per step in these loops.
    for py in ya..yb + 1 {
        let (lo, hi) = row_run(row, &edges, reach, last);
        let mut px = lo;
        while px <= hi {
            let x = s.min_x + px as i32;
            // The run's last pixel in this tile.
            let end = hi.min((((x >> TILE_BITS) + 1) << TILE_BITS) as i64 - 1 - s.min_x as i64);
            if !hidden(x, py) {
                let mut e = [0, 1, 2].map(|k| row[k] + px * edges[k].step_x);
                for qx in px..end + 1 {
                    f(s.min_x + qx as i32, py, e);
                    step(&mut e, &edges, |e| e.step_x);
                }
            }
            px = end + 1;
        }
        step(&mut row, &edges, |e| e.step_y);
    }
}

/// Depth-tests one fragment at sample `cell` of pixel `(x, y)`, marking its tile for a
/// coarse refresh if it passed.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // one fragment's every input, inlined into its loops
fn depth_test<const COUNT: bool>(
    vis: &VisBuffer,
    cell: usize,
    x: i32,
    y: i32,
    z: f32,
    r: PrimRef,
    c: &mut Counters,
    dirty: &mut Dirty,
) {
    c.fragments += 1;
    if vis.test(cell, z, r) {
        if !COUNT {
            dirty.mark(vis.tile(x, y));
        }
    } else {
        c.depth_rejected += 1;
    }
    if COUNT {
        vis.counts.add(cell);
    }
}

/// Every covered sample of the triangle outside `hidden` tiles, depth-tested: one sample per
/// pixel at its centre. `COUNT`: also count fragments per sample (for the profiler's maps).
#[inline(always)]
fn rasterize<const COUNT: bool, V: EdgeLanes>(
    vis: &VisBuffer,
    s: &Setup,
    r: PrimRef,
    c: &mut Counters,
    dirty: &mut Dirty,
    hidden: impl Fn(i32, i32) -> bool,
) {
    let width = vis.width as usize;
    let plane = s.depth_plane();
    let mut fragment = |x: i32, y: i32, e: [i64; 3]| {
        debug_assert!(s.inside(e));
        let i = y as usize * width + x as usize;
        depth_test::<COUNT>(vis, i, x, y, plane.depth(e), r, c, dirty);
    };
    if s.min_x == s.max_x && s.min_y == s.max_y {
        // One candidate pixel, which setup found covered: far water is mostly these.
        let (sx, sy) = (sample_x(s.min_x), sample_x(s.min_y));
        fragment(s.min_x, s.min_y, [0, 1, 2].map(|k| s.edge_at(k, sx, sy)));
    } else if s.is_small() {
        // At most 3x3 tiles, which the caller found not all hidden: test every pixel.
        for_each_pixel_narrow::<V>(s, |_, _| false, fragment);
    } else if s.is_narrow() {
        // At most 8 pixels wide and taller: wave faces seen from the front are mostly such
        // slivers.
        for_each_pixel_narrow::<V>(s, hidden, fragment);
    } else {
        for_each_pixel(s, s.min_edge, s.min_y, s.max_y, hidden, fragment);
    }
}

/// Eight pixels of a row in `i32` lanes, for the narrow paths' coverage test: `wide`'s type
/// in the baseline build, one AVX2 register in the AVX2 build (`wide` builds its eight lanes
/// as two halves unless the whole crate is built for AVX2). The same integer operations and
/// results either way.
pub(super) trait EdgeLanes: Copy {
    /// Whether this is the AVX2 build's type: then the CPU has AVX2, and triangles are set
    /// up eight at a time ([`setup::eight`]).
    const AVX2: bool = false;
    fn from_array(a: [i32; 8]) -> Self;
    fn splat(v: i32) -> Self;
    /// Bit `l` set where every edge `k` has `row[k] + along[k][l] >= min[k][l]`.
    fn covered(row: [i32; 3], along: &[Self; 3], min: &[Self; 3]) -> u32;
}

impl EdgeLanes for i32x8 {
    #[inline(always)]
    fn from_array(a: [i32; 8]) -> Self {
        i32x8::new(a)
    }
    #[inline(always)]
    fn splat(v: i32) -> Self {
        i32x8::splat(v)
    }
    #[inline(always)]
    fn covered(row: [i32; 3], along: &[Self; 3], min: &[Self; 3]) -> u32 {
        let inside = |k: usize| (i32x8::splat(row[k]) + along[k]).simd_ge(min[k]);
        (inside(0) & inside(1) & inside(2)).to_bitmask()
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2_lanes {
    //! Soundness: an `I8Avx` may only be made and used on a CPU with AVX2; its only users
    //! are the rasterizer's AVX2 builds, which run after `has_avx2` said yes.
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub(in crate::pipeline) struct I8Avx(__m256i);

    impl super::EdgeLanes for I8Avx {
        const AVX2: bool = true;
        #[inline(always)]
        fn from_array(a: [i32; 8]) -> Self {
            // SAFETY: see the module's note; the load reads the eight lanes of `a`.
            I8Avx(unsafe { _mm256_loadu_si256(a.as_ptr() as *const __m256i) })
        }
        #[inline(always)]
        fn splat(v: i32) -> Self {
            // SAFETY: see the module's note.
            I8Avx(unsafe { _mm256_set1_epi32(v) })
        }
        #[inline(always)]
        fn covered(row: [i32; 3], along: &[Self; 3], min: &[Self; 3]) -> u32 {
            // SAFETY: see the module's note. A lane is inside every edge where no `min` is
            // greater than the edge value (`wide`'s `simd_ge` is the same negated compare).
            unsafe {
                let out = |k: usize| {
                    let e = _mm256_add_epi32(_mm256_set1_epi32(row[k]), along[k].0);
                    _mm256_cmpgt_epi32(min[k].0, e)
                };
                let any_out = _mm256_or_si256(_mm256_or_si256(out(0), out(1)), out(2));
                !(_mm256_movemask_ps(_mm256_castsi256_ps(any_out)) as u32) & 0xff
            }
        }
    }
}

/// What both narrow paths start from: the lanes inside the pixel box (bit `l`: pixel
/// `min_x + l`), and per edge each lane's step from the row's first pixel and its bound.
#[inline(always)]
fn narrow_lanes<V: EdgeLanes>(s: &Setup, edges: &[Edge; 3]) -> (u32, [V; 3], [V; 3]) {
    // (The narrow paths' boxes are at most 8 pixels wide.)
    let live = (1u32 << (s.max_x - s.min_x + 1).clamp(0, 8)) - 1;
    // Written out without closures: the arrays' `map` was left as a function of its own
    // (compiled without AVX2, calling the lane intrinsics) once the rasterizer grew its
    // eight-lane setup.
    let steps = |k: usize| {
        let step = edges[k].step_x as i32;
        [0, 1, 2, 3, 4, 5, 6, 7].map(|l| l * step)
    };
    let along = [
        V::from_array(steps(0)),
        V::from_array(steps(1)),
        V::from_array(steps(2)),
    ];
    let m = &s.min_edge;
    let min = [
        V::splat(m[0] as i32),
        V::splat(m[1] as i32),
        V::splat(m[2] as i32),
    ];
    (live, along, min)
}

/// The lanes (pixels `x0 + l` of a row, `l < 8`) in each of the up to three coarse tiles
/// they span, as bit masks (`live` leaves out lanes past the box), and the first tile's
/// column.
#[inline(always)]
fn tile_lanes(x0: i32, live: u32) -> ([u32; 3], i32) {
    // Lane l is in tile ((x0 & 3) + l) >> 2 of the row's first.
    let o = (x0 & ((1 << TILE_BITS) - 1)) as u32;
    let first = (1 << (4 - o)) - 1;
    let second = ((1 << (8 - o)) - 1) & !first;
    let third = 0xff & !(first | second);
    ([first & live, second & live, third & live], x0 >> TILE_BITS)
}

/// The lanes of row `y` outside the coarse tiles where `hidden(x, y)`, from [`tile_lanes`].
#[inline(always)]
fn open_lanes(
    (tiles, tx): ([u32; 3], i32),
    live: u32,
    y: i32,
    hidden: &impl Fn(i32, i32) -> bool,
) -> u32 {
    let mut open = live;
    for (j, lanes) in tiles.into_iter().enumerate() {
        if lanes != 0 && hidden((tx + j as i32) << TILE_BITS, y) {
            open &= !lanes;
        }
    }
    open
}

/// [`for_each_pixel`] for a [`Setup::is_narrow`] triangle (one sample per pixel), the same
/// pixels in the same order: each row's eight edge values in `i32` lanes (exact, see
/// `is_narrow`), the covered pixels read from the lanes' mask, less the lanes in tiles where
/// `hidden` (asked once per row of tiles and tile). Far water and wave faces are mostly such
/// triangles, and solving each row's run costs divisions this does not.
#[inline(always)]
fn for_each_pixel_narrow<V: EdgeLanes>(
    s: &Setup,
    hidden: impl Fn(i32, i32) -> bool,
    mut f: impl FnMut(i32, i32, [i64; 3]),
) {
    let edges = s.edges_from(s.min_x, s.min_y);
    let (live, along, min) = narrow_lanes::<V>(s, &edges);
    let tiles = tile_lanes(s.min_x, live);
    let mut row = edges.map(|e| e.origin);
    let mut open = live;
    for py in s.min_y..s.max_y + 1 {
        if py == s.min_y || py & ((1 << TILE_BITS) - 1) == 0 {
            open = open_lanes(tiles, live, py, &hidden);
        }
        let mut bits = open & V::covered(row.map(|r| r as i32), &along, &min);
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

/// [`rasterize_samples`], built for AVX2 where the CPU has it (out of line: the
/// multisampled loops are too large to inline into the chunk loop).
#[inline(always)]
fn rasterize_samples_fast<const COUNT: bool, const N: usize>(
    vis: &VisBuffer,
    s: &Setup,
    r: PrimRef,
    c: &mut Counters,
    dirty: &mut Dirty,
    hidden: impl Fn(i32, i32) -> bool,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        #[inline(never)]
        fn avx2<const COUNT: bool, const N: usize>(
            vis: &VisBuffer,
            s: &Setup,
            r: PrimRef,
            c: &mut Counters,
            dirty: &mut Dirty,
            hidden: impl Fn(i32, i32) -> bool,
        ) {
            rasterize_samples::<COUNT, N, avx2_lanes::I8Avx>(vis, s, r, c, dirty, hidden)
        }
        if crate::lane::has_avx2() {
            // SAFETY: the CPU supports AVX2 (run-time check in `has_avx2`).
            unsafe { avx2::<COUNT, N>(vis, s, r, c, dirty, hidden) };
            return;
        }
    }
    rasterize_samples::<COUNT, N, i32x8>(vis, s, r, c, dirty, hidden)
}

/// [`rasterize`] for several samples per pixel: each sample's edge values are the centre's
/// plus a constant per sample and edge; pixels are visited where any sample may be inside.
#[inline(always)]
fn rasterize_samples<const COUNT: bool, const N: usize, V: EdgeLanes>(
    vis: &VisBuffer,
    s: &Setup,
    r: PrimRef,
    c: &mut Counters,
    dirty: &mut Dirty,
    hidden: impl Fn(i32, i32) -> bool,
) {
    let width = vis.width as usize;
    let deltas = SampleDeltas::<N>::new(s, &vis.pattern);
    let test = PixelTest::<N>::new(s, &deltas, r);
    if s.max_x - s.min_x < 8 && s.is_narrow() {
        // At most 8 pixels wide (sample positions can widen the box past the corners').
        // (The pixel closures inlined by force: on their own they were functions of their
        // own, called per pixel and built without the AVX2 this is built for.)
        let cell = |x: i32, y: i32| (y as usize * width + x as usize) * N;
        if s.is_small() {
            // At most 3x3 tiles, which the caller found not all hidden: every covered sample.
            for_each_pixel_samples_narrow::<N, V>(
                s,
                &deltas,
                |_, _| false,
                #[inline(always)]
                |x, y, mask, e| test.run::<COUNT>(vis, cell(x, y), x, y, mask, e, c, dirty),
            );
        } else {
            for_each_pixel_samples_narrow::<N, V>(
                s,
                &deltas,
                hidden,
                #[inline(always)]
                |x, y, mask, e| test.run::<COUNT>(vis, cell(x, y), x, y, mask, e, c, dirty),
            );
        }
        return;
    }
    for_each_pixel(
        s,
        deltas.reach,
        s.min_y,
        s.max_y,
        hidden,
        #[inline(always)]
        |x, y, e| {
            let cell = (y as usize * width + x as usize) * N;
            let mut mask = 0u32;
            for (j, es) in deltas.samples(e).enumerate() {
                mask |= (s.inside(es) as u32) << j;
            }
            if mask != 0 {
                test.run::<COUNT>(vis, cell, x, y, mask, e, c, dirty);
            }
        },
    );
}

/// The depth tests of one pixel's covered samples for [`rasterize_samples`]: the same
/// depths as [`DepthPlane::depth`] of each sample's edge values (their sums with the
/// sample deltas are integers under 2^53, so adding them in `f64` is exact), the pixel's
/// counters and its tile's mark taken once rather than per sample.
struct PixelTest<const N: usize> {
    plane: super::setup::DepthPlane,
    /// Per sample, edges 1 and 2's deltas from the centre.
    d1: [f64; N],
    d2: [f64; N],
    r: PrimRef,
}

impl<const N: usize> PixelTest<N> {
    #[inline(always)]
    fn new(s: &Setup, deltas: &SampleDeltas<N>, r: PrimRef) -> Self {
        PixelTest {
            plane: s.depth_plane(),
            d1: deltas.delta.map(|d| d[1] as f64),
            d2: deltas.delta.map(|d| d[2] as f64),
            r,
        }
    }

    /// Depth of sample `j` from the centre's edges 1 and 2 in `f64`.
    #[inline(always)]
    fn depth(&self, e1: f64, e2: f64, j: usize) -> f32 {
        self.plane.depth_at(e1 + self.d1[j], e2 + self.d2[j])
    }

    /// Tests the samples of `mask` (bit `j`: sample `j` is covered) of the pixel `(x, y)`
    /// whose first cell is `cell`, from the centre's edge values `e`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // one pixel's every input, inlined into its loops
    fn run<const COUNT: bool>(
        &self,
        vis: &VisBuffer,
        cell: usize,
        x: i32,
        y: i32,
        mask: u32,
        e: [i64; 3],
        c: &mut Counters,
        dirty: &mut Dirty,
    ) {
        let (e1, e2) = (e[1] as f64, e[2] as f64);
        let mut passed = false;
        let mut rejected = 0;
        for j in 0..N {
            if mask & (1 << j) != 0 {
                if vis.test(cell + j, self.depth(e1, e2, j), self.r) {
                    passed = true;
                } else {
                    rejected += 1;
                }
                if COUNT {
                    vis.counts.add(cell + j);
                }
            }
        }
        c.fragments += mask.count_ones() as u64;
        c.depth_rejected += rejected;
        if passed && !COUNT {
            dirty.mark(vis.tile(x, y));
        }
    }
}

/// The pixels of a [`Setup::is_narrow`] triangle whose pixel box is at most 8 wide that have
/// a covered sample, as [`rasterize_samples`]'s general loop finds them (pixel by pixel),
/// less those in tiles where `hidden` (as in [`for_each_pixel_narrow`]): per row and
/// sample, the eight pixels' edge values in `i32` lanes (exact, see `is_narrow`), the
/// covered ones read from the lanes' masks. `f(x, y, covered samples (bit j: sample j),
/// centre's edge values)`.
#[inline(always)]
fn for_each_pixel_samples_narrow<const N: usize, V: EdgeLanes>(
    s: &Setup,
    deltas: &SampleDeltas<N>,
    hidden: impl Fn(i32, i32) -> bool,
    mut f: impl FnMut(i32, i32, u32, [i64; 3]),
) {
    let edges = s.edges_from(s.min_x, s.min_y);
    let (live, along, min) = narrow_lanes::<V>(s, &edges);
    let tiles = tile_lanes(s.min_x, live);
    let d = &deltas.delta;
    let mut row = edges.map(|e| e.origin);
    let mut open = live;
    for py in s.min_y..s.max_y + 1 {
        if py == s.min_y || py & ((1 << TILE_BITS) - 1) == 0 {
            open = open_lanes(tiles, live, py, &hidden);
        }
        let mut bits = [0u32; N];
        let mut any = 0;
        for (b, dj) in bits.iter_mut().zip(d) {
            *b = open & V::covered([0, 1, 2].map(|k| (row[k] + dj[k]) as i32), &along, &min);
            any |= *b;
        }
        while any != 0 {
            let px = any.trailing_zeros();
            let mut mask = 0;
            for (j, b) in bits.iter().enumerate() {
                mask |= (b >> px & 1) << j;
            }
            let e = [0, 1, 2].map(|k| row[k] + px as i64 * edges[k].step_x);
            f(s.min_x + px as i32, py, mask, e);
            any &= any - 1;
        }
        step(&mut row, &edges, |e| e.step_y);
    }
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

    /// A random triangle up to 7.5 pixels across, or one in three a sliver up to 7.5 wide
    /// and 70 tall, on or off a 24x80 target, either winding.
    fn small_triangle(rng: &mut crate::geometry::rng::Rng) -> [glam::Vec4; 3] {
        let (cx, cy) = (rng.uniform(-6.0, 30.0), rng.uniform(-6.0, 86.0));
        let size = rng.uniform(0.0, 7.5);
        let tall = if rng.uniform(0.0, 3.0) < 1.0 {
            rng.uniform(1.0, 70.0 / 7.5)
        } else {
            1.0
        };
        [0; 3].map(|_| {
            glam::Vec4::new(
                cx + rng.uniform(-0.5, 0.5) * size,
                cy + rng.uniform(-0.5, 0.5) * size * tall,
                0.5,
                1.0,
            )
        })
    }

    /// A `hidden(x, y)` for the 24x80 target of [`small_triangle`]: a random third of its
    /// 6x20 coarse tiles hidden.
    fn random_hidden_tiles(rng: &mut crate::geometry::rng::Rng) -> impl Fn(i32, i32) -> bool {
        let tiles: Vec<bool> = (0..6 * 20).map(|_| rng.uniform(0.0, 3.0) < 1.0).collect();
        move |x, y| tiles[(y >> TILE_BITS) as usize * 6 + (x >> TILE_BITS) as usize]
    }

    #[test]
    fn small_and_one_pixel_paths_visit_the_general_paths_pixels() {
        // Random triangles up to 7 pixels across and slivers up to 70 tall, anywhere on and
        // off a 24x80 target, in both windings: the lane path visits exactly the pixels (and
        // edge values) of the general traversal, in the same order, and with tiles hidden
        // exactly those outside them.
        let mut rng = crate::geometry::rng::Rng::new(7);
        let (mut small, mut tall) = (0, 0);
        for _ in 0..20_000 {
            let pos = small_triangle(&mut rng);
            let Ok(s) = Setup::new(pos, 24, 80) else {
                continue;
            };
            let mut general = Vec::new();
            let never = |_: i32, _: i32| false;
            for_each_pixel(&s, s.min_edge, s.min_y, s.max_y, never, |x, y, e| {
                general.push((x, y, e))
            });
            let hidden = random_hidden_tiles(&mut rng);
            let mut general_hidden = Vec::new();
            for_each_pixel(&s, s.min_edge, s.min_y, s.max_y, &hidden, |x, y, e| {
                general_hidden.push((x, y, e))
            });
            if s.min_x == s.max_x && s.min_y == s.max_y {
                // The one-pixel path: setup found the centre covered, so it is the one visit.
                let (sx, sy) = (sample_x(s.min_x), sample_x(s.min_y));
                let e = [0, 1, 2].map(|k| s.edge_at(k, sx, sy));
                assert_eq!(general, vec![(s.min_x, s.min_y, e)], "{s:?}");
            }
            if s.is_narrow() {
                small += 1;
                tall += (s.max_y - s.min_y >= 8) as usize;
                let visits = narrow_visits::<i32x8>;
                assert_eq!(visits(&s, &never), general, "{s:?}");
                assert_eq!(visits(&s, &hidden), general_hidden, "{s:?}, tiles hidden");
                #[cfg(target_arch = "x86_64")]
                if crate::lane::has_avx2() {
                    let visits = narrow_visits::<avx2_lanes::I8Avx>;
                    assert_eq!(visits(&s, &never), general, "AVX2 {s:?}");
                    assert_eq!(visits(&s, &hidden), general_hidden, "AVX2 {s:?}, hidden");
                }
            }
        }
        assert!(
            small > 4_000 && tall > 1_000,
            "{small} narrow triangles, {tall} tall"
        );
    }

    /// The pixels (and edge values) [`for_each_pixel_narrow`] visits with lanes `V`.
    fn narrow_visits<V: EdgeLanes>(
        s: &Setup,
        hidden: &dyn Fn(i32, i32) -> bool,
    ) -> Vec<(i32, i32, [i64; 3])> {
        let mut out = Vec::new();
        for_each_pixel_narrow::<V>(s, hidden, |x, y, e| out.push((x, y, e)));
        out
    }

    #[test]
    fn small_multisample_path_finds_the_general_paths_samples() {
        // As above, for every sample count: the lane path yields exactly the covered samples
        // (pixel, sample, edge values) of the general loop, in the same order.
        let mut rng = crate::geometry::rng::Rng::new(11);
        for count in [2, 4, 8, 16] {
            let small = by_sample_count!(count, small_against_general(&mut rng));
            assert!(small > 4_000, "{count}: {small} small triangles");
        }
    }

    /// [`small_multisample_path_finds_the_general_paths_samples`] at `N` samples: how many
    /// small triangles it compared.
    fn small_against_general<const N: usize>(rng: &mut crate::geometry::rng::Rng) -> usize {
        let pattern = SamplePattern::standard(N as u32);
        let mut small = 0;
        for _ in 0..20_000 {
            let mut pos = small_triangle(rng);
            // A sloped depth plane, so that the per-pixel depths are checked.
            for p in &mut pos {
                p.z = rng.uniform(0.0, 1.0);
            }
            let Ok(s) = Setup::with_samples(pos, 24, 80, &pattern) else {
                continue;
            };
            let deltas = SampleDeltas::<N>::new(&s, &pattern);
            let mut general = Vec::new();
            let never = |_: i32, _: i32| false;
            for_each_pixel(&s, deltas.reach, s.min_y, s.max_y, never, |x, y, e| {
                for (j, es) in deltas.samples(e).enumerate() {
                    if s.inside(es) {
                        general.push((x, y, j, es));
                    }
                }
            });
            if s.is_narrow() && s.max_x - s.min_x < 8 {
                small += 1;
                let mut lanes = Vec::new();
                let test = PixelTest::<N>::new(&s, &deltas, 0);
                let plane = s.depth_plane();
                for_each_pixel_samples_narrow::<_, i32x8>(&s, &deltas, never, |x, y, mask, e| {
                    assert_ne!(mask, 0, "({x}, {y}): a pixel without a covered sample");
                    for (j, es) in deltas.samples(e).enumerate() {
                        // The per-pixel depths are the plane's at each sample, bit for bit.
                        let z = test.depth(e[1] as f64, e[2] as f64, j);
                        assert_eq!(z.to_bits(), plane.depth(es).to_bits(), "({x}, {y}) {j}");
                        if mask & (1 << j) != 0 {
                            lanes.push((x, y, j, es));
                        }
                    }
                });
                assert_eq!(lanes, general, "{N} samples, {s:?}");
                // With random coarse tiles hidden: the general loop's samples outside them.
                let hidden = random_hidden_tiles(rng);
                let mut general_hidden = Vec::new();
                for_each_pixel(&s, deltas.reach, s.min_y, s.max_y, &hidden, |x, y, e| {
                    for (j, es) in deltas.samples(e).enumerate() {
                        if s.inside(es) {
                            general_hidden.push((x, y, j, es));
                        }
                    }
                });
                lanes.clear();
                for_each_pixel_samples_narrow::<_, i32x8>(&s, &deltas, &hidden, |x, y, mask, e| {
                    for (j, es) in deltas.samples(e).enumerate() {
                        if mask & (1 << j) != 0 {
                            lanes.push((x, y, j, es));
                        }
                    }
                });
                assert_eq!(lanes, general_hidden, "{N} samples, {s:?}, tiles hidden");
                #[cfg(target_arch = "x86_64")]
                if crate::lane::has_avx2() {
                    let visits = narrow_samples::<N, avx2_lanes::I8Avx>;
                    assert_eq!(visits(&s, &deltas, &never), general, "AVX2 {N}, {s:?}");
                    let got = visits(&s, &deltas, &hidden);
                    assert_eq!(got, general_hidden, "AVX2 {N}, {s:?}, tiles hidden");
                }
            }
        }
        small
    }

    /// The covered samples (pixel, sample, edge values) [`for_each_pixel_samples_narrow`]
    /// visits with lanes `V`.
    fn narrow_samples<const N: usize, V: EdgeLanes>(
        s: &Setup,
        deltas: &SampleDeltas<N>,
        hidden: &dyn Fn(i32, i32) -> bool,
    ) -> Vec<(i32, i32, usize, [i64; 3])> {
        let mut out = Vec::new();
        for_each_pixel_samples_narrow::<N, V>(s, deltas, hidden, |x, y, mask, e| {
            for (j, es) in deltas.samples(e).enumerate() {
                if mask & (1 << j) != 0 {
                    out.push((x, y, j, es));
                }
            }
        });
        out
    }

    /// Random window-space triangles over a `w` x `h` target: a mix of large ones (up to the
    /// whole target) and small ones, at random depths in [0, 1] (some spanning most of it), a
    /// third of them flat at one of three depths give or take a few ulps (near ties).
    fn random_window_triangles(
        rng: &mut crate::geometry::rng::Rng,
        count: usize,
        w: f32,
        h: f32,
    ) -> Vec<[glam::Vec4; 3]> {
        (0..count)
            .map(|k| {
                let size = if k % 4 == 0 {
                    rng.uniform(8.0, w)
                } else {
                    rng.uniform(0.5, 12.0)
                };
                let (cx, cy) = (rng.uniform(-4.0, w + 4.0), rng.uniform(-4.0, h + 4.0));
                let level = [0.25f32, 0.5, 0.75][(rng.next_u64() % 3) as usize];
                let ulps = (rng.next_u64() % 9) as f32 - 4.0;
                let z = if k % 3 == 1 {
                    level + ulps * 6e-8
                } else {
                    rng.uniform(0.0, 1.0)
                };
                let spread = match k % 21 {
                    1 | 4 | 10 | 13 | 16 | 19 => 0.0,
                    0 | 7 | 14 => 1.0,
                    _ => 0.01,
                };
                [0; 3].map(|_| {
                    glam::Vec4::new(
                        cx + rng.uniform(-0.5, 0.5) * size,
                        cy + rng.uniform(-0.5, 0.5) * size,
                        (z + rng.uniform(-0.5, 0.5) * spread).clamp(0.0, 1.0),
                        1.0,
                    )
                })
            })
            .collect()
    }

    #[test]
    fn inside_samples_are_no_nearer_than_the_coarse_key() {
        // The coarse test skips a tile when `nearest_key` is above its bound, which is only
        // right if no covered sample's interpolated depth lies below that key.
        let mut rng = crate::geometry::rng::Rng::new(11);
        let pattern = SamplePattern::standard(4);
        let mut tested = 0;
        for tri in random_window_triangles(&mut rng, 4000, 64.0, 48.0) {
            let Ok(s) = Setup::with_samples(tri, 64, 48, &pattern) else {
                continue;
            };
            let (key, plane) = (nearest_key(&s), s.depth_plane());
            let deltas = SampleDeltas::<4>::new(&s, &pattern);
            for_each_pixel(
                &s,
                deltas.reach,
                s.min_y,
                s.max_y,
                |_, _| false,
                |x, y, e| {
                    for es in deltas.samples(e).filter(|&es| s.inside(es)) {
                        let z = plane.depth(es);
                        assert!(ordered(z) >= key, "({x}, {y}): {z} below the key of {s:?}");
                        tested += 1;
                    }
                },
            );
        }
        assert!(tested > 100_000, "{tested} samples");
    }

    /// What the shader of these tests would be, were it run (rasterization only here).
    struct Unused;
    impl super::super::draw::FragmentShader for Unused {
        fn shade(&self, _: &super::super::draw::Fragment) -> glam::Vec3 {
            glam::Vec3::ZERO
        }
    }

    #[test]
    fn coarse_skipping_changes_no_sample() {
        // The same overlapping triangles rasterized with the coarse test (maps off) and
        // without it (fragment counts on): every cell ends the same, and the coarse run
        // skipped triangles and tested fewer fragments.
        use super::super::{bin, clip, draw, vertex};
        let (w, h) = (96u32, 64u32);
        let mut rng = crate::geometry::rng::Rng::new(5);
        // First near ties in one chunk, in submission order: the whole target covered at a
        // depth a few ulps behind 0.5, then small flat triangles a few ulps either side of
        // it (those in front must not be skipped). Then several chunks of random triangles,
        // which run out of submission order (nearest first).
        let (wf, hf) = (w as f32, h as f32);
        let flat = |x: f32, y: f32, z: f32| glam::Vec4::new(x, y, z, 1.0);
        let behind = 0.5 + 3.0 * f32::EPSILON / 2.0;
        let mut tris = Vec::new();
        for _ in 0..100 {
            tris.push([
                flat(-1.0, -1.0, behind),
                flat(wf + 1.0, -1.0, behind),
                flat(-1.0, hf + 1.0, behind),
            ]);
            tris.push([
                flat(wf + 1.0, -1.0, behind),
                flat(wf + 1.0, hf + 1.0, behind),
                flat(-1.0, hf + 1.0, behind),
            ]);
        }
        for _ in 0..800 {
            let z = 0.5 + ((rng.next_u64() % 9) as f32 - 4.0) * f32::EPSILON / 2.0;
            let (x, y) = (rng.uniform(0.0, wf), rng.uniform(0.0, hf));
            let d = rng.uniform(1.0, 6.0);
            tris.push([flat(x, y, z), flat(x + d, y, z), flat(x, y + d, z)]);
        }
        assert!(tris.len() <= bin::CHUNK, "the near ties fill one chunk");
        tris.extend(random_window_triangles(&mut rng, 24 * 1024, wf, hf));
        let pos: Vec<glam::Vec4> = tris
            .iter()
            .flatten()
            .map(|p| super::super::setup::from_window(*p, w, h))
            .collect();
        let mut vb = vertex::VertexBuffer {
            varyings: vec![0.0; pos.len()],
            pos,
            stride: 1,
            code: Vec::new(),
            ..Default::default()
        };
        vertex::viewport_transform(&mut vb, w, h);
        assert!(vb.code.iter().all(|&c| c & clip::WINDOW != 0));
        let idx: Vec<[u32; 3]> = (0..tris.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect();
        let draws = [draw::Draw {
            vertices: &vb,
            indices: &idx,
            shader: &Unused,
            blend: draw::Blend::Opaque,
            cull: draw::Cull::None,
        }];
        let chunks = bin::bin(&draws);
        for samples in [1, 4] {
            let run = |count: bool| {
                let vis = VisBuffer::with_counts(w, h, samples, count);
                let out = raster(&draws, &[0], &chunks, &vis, &Probe::off());
                let cells: Vec<u64> = vis.cells.iter().map(|c| c.load(Relaxed)).collect();
                (cells, out.counters)
            };
            let ((coarse, c), (every, e)) = (run(false), run(true));
            assert!(coarse == every, "{samples} samples: cells differ");
            assert_eq!(e.triangles_hidden, 0);
            assert!(c.triangles_hidden > 500, "{samples} samples: {c:?}");
            assert!(
                c.fragments < e.fragments / 2,
                "{samples} samples: {c:?} {e:?}"
            );
            // Most of the hidden ones were skipped before setup.
            assert!(
                c.triangles_set_up + 500 < e.triangles_set_up,
                "{samples} samples: {c:?} {e:?}"
            );
        }
    }

    #[test]
    fn the_float_box_holds_the_setup_bounds() {
        // The coarse test before setup looks at the float box's tiles: it must hold every
        // pixel setup would rasterize, for any sample count, also for corners a hair from a
        // pixel boundary (where snapping moves them across).
        let mut rng = crate::geometry::rng::Rng::new(21);
        let mut tris = random_window_triangles(&mut rng, 20_000, 64.0, 48.0);
        for _ in 0..20_000 {
            let p = |rng: &mut crate::geometry::rng::Rng| {
                let x = (rng.next_u64() % 70) as f32 - 3.0 + rng.uniform(-1.0, 1.0) / 600.0;
                let y = (rng.next_u64() % 54) as f32 - 3.0 + rng.uniform(-1.0, 1.0) / 600.0;
                glam::Vec4::new(x, y, 0.5, 1.0)
            };
            tris.push([p(&mut rng), p(&mut rng), p(&mut rng)]);
        }
        let mut checked = 0;
        for count in [1, 2, 4, 8, 16] {
            let pattern = SamplePattern::standard(count);
            for tri in &tris {
                let Ok(s) = Setup::with_samples(*tri, 64, 48, &pattern) else {
                    continue;
                };
                let (x0, y0, x1, y1) = float_box(tri, 64, 48).expect("setup found pixels");
                assert!(
                    x0 <= s.min_x && s.max_x <= x1 && y0 <= s.min_y && s.max_y <= y1,
                    "{tri:?}: box {:?}, setup {:?}",
                    (x0, y0, x1, y1),
                    (s.min_x, s.min_y, s.max_x, s.max_y)
                );
                checked += 1;
            }
        }
        assert!(checked > 50_000, "{checked}");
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
