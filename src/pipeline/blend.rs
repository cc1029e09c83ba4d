//! The blended pass: draws with [`Blend::Over`], after every opaque draw, in submission order.
//!
//! Each sample a blended triangle covers is depth-tested (`less`) against the opaque depth the
//! visibility buffer kept; blended draws write no depth, so every one of their fragments in
//! front of the opaque scene blends, `dst = src.rgb * a + dst * (1 - a)`, in submission order.
//! The shader runs once per pixel per triangle, as in the opaque pass.
//!
//! The blends are evaluated front to back (reverse submission order), which is the same sum:
//! `dst = sum_i src_i a_i T_i + T dst_opaque` with `T_i` the product of `1 - a_j` over the
//! fragments submitted after `i`. Per sample the colour and the transmittance `T` stay in
//! `f32` and are rounded to 8 bits once, at the end (a GPU's RGBA8 target rounds after every
//! blend, so results may differ from it by a level). Once `T` falls below 1/1024, what lies
//! further back can change the sample by under a quarter of a level, so those fragments are
//! not shaded at all: with nearly opaque layers only the first few of a pile cost anything.
//!
//! Triangles are classified and set up in parallel runs and binned into bands of 8 rows (one
//! list per band, filled run by run, so in submission order); bands run in parallel, each
//! taking its list in reverse, so the result is the same for any thread count. (16-row
//! bands left one worker idle for the last heavy band: 8 rows took 6 % less time on the
//! default scene, 4 rows more.)

use super::clip::{classify, Clipped};
use super::draw::{triangle_ref, Blend, ClippedTri, PrimRef, Prims, BATCH};
use super::probe::{classify_output, Probe, Span};
use super::raster::{
    by_sample_count, fan_pieces, for_each_pixel, set_up, SampleDeltas, VisBuffer, TILE_BITS,
};
use super::resolve::to_unorm8;
use super::setup::Setup;
use super::shade::Shader;
use super::stats::Counters;
use crate::lane::{Lane, F8};
use rayon::prelude::*;

/// Rows per band.
const BAND: u32 = 8;

/// Per-pixel profiling maps the blended pass adds to: shading time in ns and output class
/// (see [`PixelMaps`](super::probe::PixelMaps)).
pub struct BlendMaps<'a> {
    pub cost: &'a mut [f32],
    pub class: &'a mut [u8],
}

/// Blends every [`Blend::Over`] draw into the per-sample `colors` (see
/// [`shade`](super::shade::shade)). Clipped pieces join `prims.clipped`.
pub fn blend(
    prims: &mut Prims<'_>,
    vis: &VisBuffer,
    colors: &mut [[u8; 3]],
    derivative_scale: f32,
    c: &mut Counters,
    probe: &Probe,
    maps: Option<BlendMaps<'_>>,
) {
    if prims.draws.iter().all(|d| d.blend == Blend::Opaque) {
        return;
    }
    let bands = bin_bands(prims, vis, c);
    let prims = &*prims;
    let n = vis.samples();
    let width = vis.width as usize;
    let rows = width * n * BAND as usize;
    let run = |b: usize, band: &mut [[u8; 3]], list: &Vec<PrimRef>, maps: Option<BlendMaps>| {
        let t = std::time::Instant::now();
        let y0 = b as u32 * BAND;
        let k = by_sample_count!(
            vis.samples(),
            blend_band_fast(prims, vis, derivative_scale, y0, band, list, maps)
        );
        let y1 = y0 + (band.len() / (width * n)) as u32;
        let span = probe
            .trace
            .then(|| Span::since("blend band", t, Some([0, y0, vis.width, y1])));
        (k, span)
    };
    let counts: Vec<(Counters, Option<Span>)> = match maps {
        None => colors
            .par_chunks_mut(rows)
            .zip(&bands)
            .enumerate()
            .map(|(b, (band, list))| run(b, band, list, None))
            .collect(),
        Some(m) => colors
            .par_chunks_mut(rows)
            .zip(m.cost.par_chunks_mut(width * BAND as usize))
            .zip(m.class.par_chunks_mut(width * BAND as usize))
            .zip(&bands)
            .enumerate()
            .map(|(b, (((band, cost), class), list))| {
                run(b, band, list, Some(BlendMaps { cost, class }))
            })
            .collect(),
    };
    for (k, span) in counts {
        c.add(&k);
        probe.record(span);
    }
}

/// Classifies, clips and sets up the blended draws' triangles in submission order, and lists
/// each under every band its pixel bounds touch.
fn bin_bands(prims: &mut Prims<'_>, vis: &VisBuffer, c: &mut Counters) -> Vec<Vec<PrimRef>> {
    let mut bands = vec![Vec::new(); vis.height.div_ceil(BAND) as usize];
    let draws = prims.draws;
    let bases = &prims.bases;
    // Runs of triangles are classified and set up in parallel; each returns its kept
    // primitives with their band ranges in submission order, and the lists are then filled
    // run by run, so every band's list stays in submission order.
    let mut runs = Vec::new();
    for (d, draw) in draws.iter().enumerate() {
        if draw.blend != Blend::Opaque {
            let n = draw.indices.triangle_count();
            runs.extend((0..n).step_by(RUN).map(|t0| (d, t0, (t0 + RUN).min(n))));
        }
    }
    let binned: Vec<Binned> = runs
        .par_iter()
        .map(|&(d, t0, t1)| bin_run(draws, bases, d, t0..t1, vis))
        .collect();
    for b in binned {
        c.add(&b.counters);
        for (r, lo, hi) in b.kept {
            for band in &mut bands[lo as usize..=hi as usize] {
                band.push(r);
            }
        }
        prims.clipped.extend(b.clipped);
    }
    prims.clipped.sort_unstable_by_key(|c| c.r);
    bands
}

/// Triangles per run of [`bin_bands`].
const RUN: usize = 4096;

/// What one run of triangles leaves for binning.
struct Binned {
    /// Kept primitives with their first and last band.
    kept: Vec<(PrimRef, u32, u32)>,
    clipped: Vec<ClippedTri>,
    counters: Counters,
}

/// Classifies, clips and sets up triangles `ts` of blended draw `d`.
fn bin_run(
    draws: &[super::draw::Draw<'_>],
    bases: &[usize],
    d: usize,
    ts: std::ops::Range<usize>,
    vis: &VisBuffer,
) -> Binned {
    let (width, height) = (vis.width, vis.height);
    let draw = &draws[d];
    let vb = draw.vertices;
    let mut out = Binned {
        kept: Vec::new(),
        clipped: Vec::new(),
        counters: Counters::default(),
    };
    let c = &mut out.counters;
    let kept = &mut out.kept;
    let mut keep = |s: &Setup, r: PrimRef, c: &mut Counters| {
        if draw.cull.drops(s.front_facing()) {
            c.triangles_backface += 1;
            return false;
        }
        kept.push((r, s.min_y as u32 / BAND, s.max_y as u32 / BAND));
        true
    };
    for t in ts {
        c.triangles_in += 1;
        let r = triangle_ref(bases[d] + t);
        let idx = draw.indices.triangle(t).map(|i| i as usize);
        let codes = idx.map(|i| vb.code[i]);
        let clip = || idx.map(|i| vb.clip_position(i, width, height));
        match classify(codes, clip, || idx.map(|i| vb.varyings_padded(i))) {
            Clipped::Culled => c.triangles_culled += 1,
            Clipped::Inside => {
                if let Some(s) = set_up(idx.map(|i| vb.pos[i]), vis, c) {
                    keep(&s, r, c);
                }
            }
            Clipped::Polygon(fan) => {
                c.triangles_clipped += 1;
                for (rk, v) in fan_pieces(&fan, r, width, height) {
                    if let Some(s) = set_up(v.map(|cv| cv.pos), vis, c) {
                        if keep(&s, rk, c) {
                            out.clipped.push(ClippedTri {
                                r: rk,
                                draw: d as u32,
                                v,
                            });
                        }
                    }
                }
            }
        }
    }
    out
}

/// The pixels of one triangle found to blend, shaded [`BATCH`] at a time once its traversal
/// is done (the report's cloud shader runs its 3D noise in lanes), then blended in the order
/// they were found. Each pixel appears once per triangle, so deferring its blend past the
/// others' changes nothing.
#[derive(Default)]
struct Pending {
    /// Pixel and depth, for the shader.
    at: Vec<(u32, u32, f32)>,
    /// First sample cell (band-relative), samples to blend, run index in `live`.
    to: Vec<(usize, u32, usize)>,
}

impl Pending {
    fn push(&mut self, at: (u32, u32, f32), local: usize, mask: u32, seg: usize) {
        self.at.push(at);
        self.to.push((local, mask, seg));
    }

    /// Shades the pending pixels with triangle `r` and blends them under what is nearer.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn flush<L: Lane<Array = [f32; 8]>>(
        &mut self,
        prims: &Prims<'_>,
        vis: &VisBuffer,
        sh: &mut Shader<L>,
        r: PrimRef,
        acc: &mut [(glam::Vec3, f32)],
        live: &[std::cell::Cell<u32>],
        maps: &mut Option<BlendMaps<'_>>,
        touched: &mut Vec<usize>,
        c: &mut Counters,
    ) {
        let n = vis.samples();
        for (at, to) in self.at.chunks(BATCH).zip(self.to.chunks(BATCH)) {
            let mut rgba = [glam::Vec4::ZERO; BATCH];
            let mut jobs = [(r, 0, 0, 0.0); BATCH];
            for (j, &(x, y, depth)) in jobs.iter_mut().zip(at) {
                *j = (r, x, y, depth);
            }
            let m = at.len();
            sh.shade_many(prims, &jobs[..m], &mut rgba[..m], None);
            for (rgba, &(local, mask, seg)) in rgba.iter().zip(to) {
                if let Some(m) = maps {
                    let p = local / n;
                    m.class[p] |= classify_output(*rgba);
                    touched.push(p);
                }
                let a = rgba.w.clamp(0.0, 1.0);
                let src = rgba.truncate().clamp(glam::Vec3::ZERO, glam::Vec3::ONE) * a;
                for j in (0..n).filter(|j| mask & (1 << j) != 0) {
                    let (col, t) = &mut acc[local + j];
                    *col += src * *t;
                    *t *= 1.0 - a;
                    c.blended_samples += 1;
                    if *t < OPAQUE_ENOUGH {
                        let l = &live[seg];
                        l.set(l.get() - 1);
                    }
                }
            }
        }
        self.at.clear();
        self.to.clear();
    }
}

/// Transmittance below which further-back fragments are skipped.
const OPAQUE_ENOUGH: f32 = 1.0 / 1024.0;

/// [`blend_band`], built for AVX2 where the CPU has it (run-time dispatch, as shading's
/// spans; the same operations).
fn blend_band_fast<const N: usize>(
    prims: &Prims<'_>,
    vis: &VisBuffer,
    scale: f32,
    y0: u32,
    colors: &mut [[u8; 3]],
    list: &[PrimRef],
    maps: Option<BlendMaps<'_>>,
) -> Counters {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn avx2<const N: usize>(
            prims: &Prims<'_>,
            vis: &VisBuffer,
            scale: f32,
            y0: u32,
            colors: &mut [[u8; 3]],
            list: &[PrimRef],
            maps: Option<BlendMaps<'_>>,
        ) -> Counters {
            blend_band::<N, crate::lane::F8Avx>(prims, vis, scale, y0, colors, list, maps)
        }
        if crate::lane::has_avx2() {
            // SAFETY: the CPU supports AVX2 (run-time check in `has_avx2`).
            return unsafe { avx2::<N>(prims, vis, scale, y0, colors, list, maps) };
        }
    }
    blend_band::<N, F8>(prims, vis, scale, y0, colors, list, maps)
}

/// One band: its triangles front to back (reverse submission), each sample depth-tested
/// against the opaque depth; `N` samples per pixel, interpolated in lanes `L` (derivative
/// factor `scale`).
#[inline(always)]
fn blend_band<const N: usize, L: Lane<Array = [f32; 8]>>(
    prims: &Prims<'_>,
    vis: &VisBuffer,
    scale: f32,
    y0: u32,
    colors: &mut [[u8; 3]],
    list: &[PrimRef],
    mut maps: Option<BlendMaps<'_>>,
) -> Counters {
    let sh = &mut Shader::<L>::new(scale);
    let mut c = Counters::default();
    let n = N;
    let width = vis.width as usize;
    let y1 = (y0 + BAND).min(vis.height) as i32 - 1;
    // Per sample of the band: accumulated colour and transmittance.
    let mut acc = vec![(glam::Vec3::ZERO, 1.0f32); colors.len()];
    // Per run of each band row that the traversal asks about (the rasterizer's coarse tiles,
    // 4 pixels): how many of its samples still show through. Runs with none are skipped
    // whole; their samples would each be skipped anyway, uncounted, so nothing changes.
    let segs = width.div_ceil(1 << TILE_BITS);
    let live: Vec<std::cell::Cell<u32>> = (0..colors.len() / (width * n) * segs)
        .map(|k| {
            let x0 = (k % segs) << TILE_BITS;
            std::cell::Cell::new((((x0 + (1 << TILE_BITS)).min(width) - x0) * n) as u32)
        })
        .collect();
    let seg = |x: i32, py: i32| (py as u32 - y0) as usize * segs + (x as usize >> TILE_BITS);
    // With maps: the pixels (band-relative) the current triangle blended into.
    let mut touched: Vec<usize> = Vec::new();
    // The current triangle's pixels, shaded together after its traversal.
    let mut pending = Pending::default();
    for &r in list.iter().rev() {
        let t = maps.is_some().then(std::time::Instant::now);
        let (_, pos, _) = prims.fetch(r);
        let s = Setup::with_samples(pos, vis.width, vis.height, &vis.pattern)
            .expect("a binned primitive sets up");
        let deltas = SampleDeltas::<N>::new(&s, &vis.pattern);
        let (ra, rb) = (s.min_y.max(y0 as i32), s.max_y.min(y1));
        if ra > rb {
            continue;
        }
        let plane = s.depth_plane();
        // (The closures inlined by force: kept out of line, they would be built without the
        // AVX2 of `blend_band_fast`.)
        for_each_pixel(
            &s,
            deltas.reach,
            ra,
            rb,
            #[inline(always)]
            |x, py| live[seg(x, py)].get() == 0,
            #[inline(always)]
            |x, py, e| {
                let pixel = py as usize * width + x as usize;
                let local = ((py as u32 - y0) as usize * width + x as usize) * n;
                // Samples covered, in front of the opaque scene, and still showing through.
                let mut mask = 0u32;
                let mut depth = 1.0;
                for (j, es) in deltas.samples(e).enumerate() {
                    if acc[local + j].1 < OPAQUE_ENOUGH {
                        continue; // hidden behind nearer layers already
                    }
                    if s.inside(es) {
                        c.fragments += 1;
                        if vis.counts.is_on() {
                            vis.counts.add(pixel * n + j);
                        }
                        let z = plane.depth(es);
                        if z < vis.get(pixel * n + j).0 {
                            mask |= 1 << j;
                            depth = z;
                        }
                    }
                }
                if mask != 0 {
                    pending.push((x as u32, py as u32, depth), local, mask, seg(x, py));
                }
            },
        );
        pending.flush(
            prims,
            vis,
            sh,
            r,
            &mut acc,
            &live,
            &mut maps,
            &mut touched,
            &mut c,
        );
        if let Some(m) = &mut maps {
            // The triangle's time, spread over the pixels it blended into.
            if let (false, Some(t)) = (touched.is_empty(), t) {
                let per = t.elapsed().as_nanos() as f32 / touched.len() as f32;
                for &p in &touched {
                    m.cost[p] += per;
                }
                touched.clear();
            }
        }
    }
    for (dst, (col, t)) in colors.iter_mut().zip(&acc) {
        if *t < 1.0 {
            for k in 0..3 {
                dst[k] = to_unorm8(col[k] + dst[k] as f32 / 255.0 * t);
            }
        }
    }
    c.shader_invocations = sh.invocations;
    c
}
