//! Fragment shading: once per pixel per primitive among its samples, for the primitives the
//! visibility buffer kept.
//!
//! Varyings are interpolated perspective-correctly at the pixel centre; their derivatives are
//! the quad differences described at [`Fragment`]. Pixels no primitive covers take the
//! background shader. Bands of rows are shaded in parallel, each colour quantized to 8 bits
//! per sample as it is shaded (see [`super::resolve::to_unorm8`]).

use super::draw::{is_clipped, Blend, Fragment, PrimRef, Prims, BATCH, NONE, PIECE_BITS};
use super::probe::{classify_output, Probe, Span};
use super::raster::{by_sample_count, VisBuffer};
use super::resolve::{resolve_box, sum_samples, to_unorm8};
use super::setup::Setup;
use super::vertex::MAX_VARYINGS;
use crate::lane::{Lane, F8};
use glam::{Vec3, Vec4};
use rayon::prelude::*;

/// The primitive last shaded, kept while consecutive pixels share it ([`NONE`] before any;
/// updated in place: building a new one and moving it in went through the stack with
/// overlapping stores and loads, which stalled store forwarding on every new primitive).
struct Current<L> {
    r: PrimRef,
    setup: Setup,
    /// The corners' stored varyings in setup order.
    v: [L; 3],
}

/// What shading needs of the draw of the primitive last shaded (draws change seldom).
struct DrawState<L> {
    draw: usize,
    /// Varyings the shader reads (stored and derived).
    n: usize,
    /// Whether the draw's shader reads derivatives ([`FragmentShader::uses_derivatives`]).
    ///
    /// [`FragmentShader::uses_derivatives`]: super::FragmentShader::uses_derivatives
    derivatives: bool,
    /// The buffer's [`Derived::lanes`], if it derives varyings.
    ///
    /// [`Derived::lanes`]: super::vertex::Derived::lanes
    derived: Option<[L; 4]>,
}

#[inline]
pub(super) fn unorm(c: Vec3) -> [u8; 3] {
    [to_unorm8(c.x), to_unorm8(c.y), to_unorm8(c.z)]
}

/// [`unorm`] of each colour's RGB into `out`, eight colours at a time in lanes `L` (the
/// rest one by one): `max` with 0 takes NaN to 0 as `to_unorm8` does, and the truncating
/// conversion of `[0.5, 255.5]` is its `as u8`, so every byte is the same. (Plain loops,
/// not `extend` with a closure: that was a function of its own, built without the AVX2
/// its caller is built for.)
#[inline(always)]
fn unorm_lanes<L: Lane<Array = [f32; 8]>>(colors: &[Vec4], out: &mut [[u8; 3]]) {
    let mut groups = colors.chunks_exact(8);
    let mut outs = out.chunks_exact_mut(8);
    // A function, not a closure called three times (one LLVM keeps out of line is built
    // without the caller's AVX2).
    #[inline(always)]
    fn channel<L: Lane<Array = [f32; 8]>>(cs: &[Vec4], k: usize) -> L::IArray {
        let mut v = [0.0; 8];
        for (d, c) in v.iter_mut().zip(cs) {
            *d = c[k];
        }
        let v = L::from_array(v);
        (v.max(L::splat(0.0)).min(L::splat(1.0)) * L::splat(255.0) + L::splat(0.5)).to_i32_array()
    }
    for (cs, os) in (&mut groups).zip(&mut outs) {
        let (r, g, b) = (
            channel::<L>(cs, 0),
            channel::<L>(cs, 1),
            channel::<L>(cs, 2),
        );
        let (r, g, b) = (r.as_ref(), g.as_ref(), b.as_ref());
        for (l, o) in os.iter_mut().enumerate() {
            *o = [r[l] as u8, g[l] as u8, b[l] as u8];
        }
    }
    for (o, c) in outs.into_remainder().iter_mut().zip(groups.remainder()) {
        *o = unorm(c.truncate());
    }
}

/// The background: a colour for every pixel no primitive covers.
pub type Background<'a> = &'a (dyn Fn(u32, u32) -> Vec3 + Sync);

/// Which pixels a shading pass runs shaders for (the profiler times each shader alone).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Only {
    /// Every pixel: the frame.
    All,
    /// Only samples whose primitive belongs to draw `d`; other samples stay black.
    Draw(usize),
    /// Only samples no primitive covers.
    Background,
}

impl Only {
    #[inline]
    fn wants(self, prims: &Prims<'_>, r: PrimRef) -> bool {
        match self {
            Only::All => true,
            Only::Draw(d) => r != NONE && prims.draw_of(r) == d,
            Only::Background => r == NONE,
        }
    }
}

/// What the opaque shading pass returns.
pub struct Shaded {
    /// 8-bit colour per sample (cell `pixel * samples + j`, as the visibility buffer).
    pub colors: Vec<[u8; 3]>,
    /// Pixels a primitive covers.
    pub covered: u64,
    /// Fragment shader runs.
    pub invocations: u64,
    /// Pixels with a sample no primitive covers (the background shader ran for them).
    pub background: u64,
    /// Blocks shaded.
    pub tiles: u64,
    /// With a probe asking for pixels: per pixel, the shading time in ns, the winning
    /// triangle's area and the output class (see [`PixelMaps`](super::probe::PixelMaps)).
    pub maps: Option<(Vec<f32>, Vec<f32>, Vec<u8>)>,
}

/// Per-band results, concatenated in band order.
struct Band {
    covered: u64,
    invocations: u64,
    background: u64,
    tiles: u64,
    spans: Vec<Span>,
    cost: Vec<f32>,
    area: Vec<f32>,
    class: Vec<u8>,
}

/// What shading stores per pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Store {
    /// Every sample's colour (cell `pixel * samples + j`), for the blended pass and the
    /// resolve that follow.
    Samples,
    /// The pixel's samples resolved ([`resolve_box`]) as soon as they are shaded: one colour
    /// per pixel, the image, and no per-sample buffer. For frames that blend nothing.
    Resolved,
}

impl Store {
    /// Colours stored per pixel of `samples`.
    pub fn per_pixel(self, samples: usize) -> usize {
        match self {
            Store::Samples => samples,
            Store::Resolved => 1,
        }
    }
}

/// Shades every pixel that `only` selects (bands of rows in parallel, blocks within a band),
/// storing what `store` says.
pub fn shade(
    prims: &Prims<'_>,
    vis: &VisBuffer,
    background: Background<'_>,
    derivative_scale: f32,
    only: Only,
    store: Store,
    probe: &Probe,
) -> Shaded {
    let (width, height) = (vis.width, vis.height);
    let n = vis.samples();
    // Colours stored per pixel.
    let per = store.per_pixel(n);
    let mut data = vec![[0u8; 3]; width as usize * height as usize * per];
    let stride = width as usize * per;
    let bands: Vec<Band> = data
        .par_chunks_mut(stride * BLOCK as usize)
        .enumerate()
        .map(|(b, band)| {
            let rows = band.len() / stride;
            let px = if probe.pixels {
                rows * width as usize
            } else {
                0
            };
            let mut out = Band {
                covered: 0,
                invocations: 0,
                background: 0,
                tiles: 0,
                spans: Vec::new(),
                cost: vec![0.0; px],
                area: vec![0.0; px],
                class: vec![0; px],
            };
            let mut scratch = Scratch::default();
            // Block by block within the band: neighbouring pixels mostly fetch the same or
            // adjacent primitives, so blocks keep their vertices in cache (whole rows did not).
            for x0 in (0..width).step_by(BLOCK as usize) {
                let x1 = (x0 + BLOCK).min(width);
                let y0 = b as u32 * BLOCK;
                let block_start = std::time::Instant::now();
                for (j, row) in band.chunks_exact_mut(stride).enumerate() {
                    let y = y0 + j as u32;
                    let span = &mut row[x0 as usize * per..x1 as usize * per];
                    let t = probe.pixels.then(std::time::Instant::now);
                    let maps = probe.pixels.then(|| {
                        let at = j * width as usize + x0 as usize..j * width as usize + x1 as usize;
                        (&mut out.area[at.clone()], &mut out.class[at])
                    });
                    let (c, i, bg) = shade_span(
                        prims,
                        vis,
                        background,
                        derivative_scale,
                        &mut scratch,
                        y,
                        x0,
                        span,
                        store,
                        only,
                        maps,
                    );
                    if let (Some(t), true) = (t, c > 0) {
                        // The row's time, spread over the pixels a primitive covers.
                        let per = t.elapsed().as_nanos() as f32 / c as f32;
                        let at = j * width as usize;
                        for k in x0 as usize..x1 as usize {
                            if out.area[at + k] > 0.0 {
                                out.cost[at + k] = per;
                            }
                        }
                    }
                    out.covered += c;
                    out.invocations += i;
                    out.background += bg;
                }
                out.tiles += 1;
                if probe.trace {
                    let tile = [x0, y0, x1, y0 + rows as u32];
                    out.spans
                        .push(Span::since("shade block", block_start, Some(tile)));
                }
            }
            out
        })
        .collect();
    let mut shaded = Shaded {
        colors: Vec::new(),
        covered: 0,
        invocations: 0,
        background: 0,
        tiles: 0,
        maps: probe.pixels.then(Default::default),
    };
    for b in bands {
        shaded.covered += b.covered;
        shaded.invocations += b.invocations;
        shaded.background += b.background;
        shaded.tiles += b.tiles;
        probe.record(b.spans);
        if let Some((cost, area, class)) = &mut shaded.maps {
            cost.extend(b.cost);
            area.extend(b.area);
            class.extend(b.class);
        }
    }
    shaded.colors = data;
    shaded
}

/// Side of the square blocks pixels are shaded in.
const BLOCK: u32 = 32;

/// One shader run a span needs: primitive `r` at pixel `k` of the span (sample depth `depth`).
#[derive(Clone, Copy)]
struct Job {
    k: u32,
    draw: u32,
    r: PrimRef,
    depth: f32,
}

/// What a sample of a span takes besides a job's colour ([`Scratch::slot`]).
const BLACK: u16 = u16::MAX;
const BACKGROUND: u16 = u16::MAX - 1;
/// [`Job::draw`] once the job is shaded.
const SHADED: u32 = u32::MAX;

/// A span's shader runs and where its samples take their colours, reused span to span.
#[derive(Default)]
struct Scratch {
    jobs: Vec<Job>,
    /// Per job: its colour, the colour in 8 bits (converted once, for all the samples that
    /// take it), and the area of its primitive (for the probe's map).
    color: Vec<Vec4>,
    color8: Vec<[u8; 3]>,
    area: Vec<f32>,
    /// Per sample of the span (`k * samples + j`): a job, [`BACKGROUND`] or [`BLACK`].
    slot: Vec<u16>,
    /// Jobs of one draw, batched for the shader.
    batch: Vec<u16>,
}

/// Shades the pixels `x0..` of row `y` whose colours (as `store` says) `out` holds; returns
/// how many have a covered sample, the shader runs, and how many took the background
/// somewhere. Under multisampling the shader runs once per primitive among a pixel's
/// samples, and each sample takes its primitive's colour. The span's shader runs are found
/// first and shaded draw by draw in batches of up to [`BATCH`] (a shader in lanes shades a
/// batch at once), then the samples take their colours.
/// `maps`: per pixel of the span, the winning triangle's area and the output class, to fill.
/// Compiled for AVX2 where the CPU has it (the same operations; the wider encodings only
/// save instructions).
#[allow(clippy::too_many_arguments)]
fn shade_span(
    prims: &Prims<'_>,
    vis: &VisBuffer,
    background: Background<'_>,
    derivative_scale: f32,
    scratch: &mut Scratch,
    y: u32,
    x0: u32,
    out: &mut [[u8; 3]],
    store: Store,
    only: Only,
    maps: Option<(&mut [f32], &mut [u8])>,
) -> (u64, u64, u64) {
    let args = (
        prims,
        vis,
        background,
        derivative_scale,
        scratch,
        y,
        x0,
        out,
        store,
        only,
        maps,
    );
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn avx2(args: SpanArgs<'_, '_>) -> (u64, u64, u64) {
            shade_span_in::<crate::lane::F8Avx>(args)
        }
        if crate::lane::has_avx2() {
            // SAFETY: the CPU supports AVX2 (run-time check in `has_avx2`).
            return unsafe { avx2(args) };
        }
    }
    shade_span_in::<F8>(args)
}

/// [`shade_span`]'s arguments.
type SpanArgs<'a, 'p> = (
    &'a Prims<'p>,
    &'a VisBuffer,
    Background<'a>,
    f32,
    &'a mut Scratch,
    u32,
    u32,
    &'a mut [[u8; 3]],
    Store,
    Only,
    Option<(&'a mut [f32], &'a mut [u8])>,
);

/// [`shade_span`]'s body, interpolating in lanes `L` (the AVX2 build's own register type
/// there: `wide`'s eight lanes are two SSE2 halves unless the whole crate targets AVX2).
#[inline(always)]
fn shade_span_in<L: Lane<Array = [f32; 8]>>(
    (prims, vis, background, scale, scratch, y, x0, out, store, only, maps): SpanArgs<'_, '_>,
) -> (u64, u64, u64) {
    let sh = &mut Shader::<L>::new(scale);
    let n = vis.samples();
    let per = store.per_pixel(n);
    let pixels = out.len() / per;
    let Scratch {
        jobs,
        color,
        color8,
        area,
        slot,
        batch,
    } = scratch;
    jobs.clear();
    slot.clear();
    // Which primitive each sample shows: one job per primitive among a pixel's samples.
    let args = (prims, vis, y, x0, pixels, only);
    by_sample_count!(n, find_jobs(args, jobs, slot));
    // The shader runs, draw by draw, in batches.
    color.clear();
    color.resize(jobs.len(), Vec4::ZERO);
    // Areas only for the profiler's map (computing one per pixel cost a division each).
    let with_area = maps.is_some();
    area.clear();
    if with_area {
        area.resize(jobs.len(), 0.0);
    }
    let mut next = 0;
    while next < jobs.len() {
        let d = jobs[next].draw;
        batch.clear();
        for i in next..jobs.len() {
            if jobs[i].draw == d {
                jobs[i].draw = SHADED;
                batch.push(i as u16);
                if batch.len() == BATCH {
                    let a = with_area.then_some(&mut area[..]);
                    run_batch(prims, sh, jobs, batch, x0, y, color, a);
                    batch.clear();
                }
            }
        }
        let a = with_area.then_some(&mut area[..]);
        run_batch(prims, sh, jobs, batch, x0, y, color, a);
        while next < jobs.len() && jobs[next].draw == SHADED {
            next += 1;
        }
    }
    color8.clear();
    color8.resize(color.len(), [0; 3]);
    unorm_lanes::<L>(color, color8);
    // Each sample takes its colour.
    let take = Take {
        slot,
        color,
        color8,
        area,
        background,
        x0,
        y,
    };
    let (covered, bg) = by_sample_count!(n, take_colours(&take, out, per, maps));
    (covered, sh.invocations, bg)
}

/// What the samples of a span of row `y` from `x0` take their colours from: per sample a
/// job (or [`BACKGROUND`], [`BLACK`]), per job its colour (float and 8-bit) and area.
struct Take<'a> {
    slot: &'a [u16],
    color: &'a [Vec4],
    color8: &'a [[u8; 3]],
    area: &'a [f32],
    background: Background<'a>,
    x0: u32,
    y: u32,
}

/// Writes each pixel's `N` sample colours into `out` (`per` = `N` colours per pixel), or
/// with `per` = 1 their resolve; fills `maps`; returns how many pixels have a covered sample
/// and how many took the background. `N` is known at compile time so that the per-sample
/// loop unrolls and the resolve divides by a shift.
#[inline(always)]
fn take_colours<const N: usize>(
    take: &Take<'_>,
    out: &mut [[u8; 3]],
    per: usize,
    mut maps: Option<(&mut [f32], &mut [u8])>,
) -> (u64, u64) {
    let (mut covered, mut bg) = (0, 0);
    for (k, (x, dst)) in (take.x0..).zip(out.chunks_exact_mut(per)).enumerate() {
        // The samples' colours: in place, or (resolving) on the stack until the pixel's
        // done.
        let mut samples = [[0u8; 3]; N];
        let (px, resolve_into) = if per == N {
            (dst, None)
        } else {
            (&mut samples[..], Some(dst))
        };
        let slots: &[u16; N] = take.slot[k * N..(k + 1) * N].try_into().unwrap();
        let mut any = false;
        let mut back = None;
        for (p, &s) in px.iter_mut().zip(slots) {
            *p = match s {
                BLACK => [0; 3],
                BACKGROUND => *back.get_or_insert_with(|| {
                    bg += 1;
                    unorm((take.background)(x, take.y))
                }),
                i => {
                    let i = i as usize;
                    if let Some((areas, class)) = &mut maps {
                        if !any {
                            areas[k] = take.area[i];
                        }
                        class[k] |= classify_output(take.color[i]);
                    }
                    any = true;
                    take.color8[i]
                }
            };
        }
        if let Some(dst) = resolve_into {
            dst[0] = resolve_box(sum_samples(px), N as u32);
        }
        covered += any as u64;
    }
    (covered, bg)
}

/// The shader runs that pixels `x0..x0 + pixels` of row `y` need, `N` samples each (the
/// count known at compile time: one sample needs no search for a primitive seen already),
/// into `jobs`, and per sample the job (or [`BACKGROUND`], [`BLACK`]) it takes, into `slot`.
#[inline(always)]
fn find_jobs<const N: usize>(
    (prims, vis, y, x0, pixels, only): (&Prims<'_>, &VisBuffer, u32, u32, usize, Only),
    jobs: &mut Vec<Job>,
    slot: &mut Vec<u16>,
) {
    let width = vis.width as usize;
    // Written in place (pushing each cost a capacity test and a length update apiece).
    let base0 = slot.len();
    slot.resize(base0 + pixels * N, BLACK);
    jobs.reserve(pixels * N);
    // The draw found last and its triangle numbers: neighbouring pixels mostly show one
    // draw, which a range test finds without searching the draws.
    let mut seen = (0, 0..0);
    for k in 0..pixels {
        let pixel = y as usize * width + x0 as usize + k;
        let cells: [(f32, PrimRef); N] = std::array::from_fn(|j| vis.get(pixel * N + j));
        let base = base0 + k * N;
        for j in 0..N {
            let (depth, r) = cells[j];
            let s = if let Some(i) = cells[..j].iter().position(|c| c.1 == r) {
                slot[base + i] // this primitive is shaded already
            } else if only != Only::All && !only.wants(prims, r) {
                BLACK
            } else if r == NONE {
                BACKGROUND
            } else {
                let g = (r >> PIECE_BITS) as usize;
                let draw = if !is_clipped(r) && seen.1.contains(&g) {
                    seen.0
                } else {
                    let d = prims.draw_of(r);
                    seen = (d, prims.triangles_of(d));
                    d
                };
                jobs.push(Job {
                    k: k as u32,
                    draw: draw as u32,
                    r,
                    depth,
                });
                (jobs.len() - 1) as u16
            };
            slot[base + j] = s;
        }
    }
}

/// Shades the jobs `batch` (of one draw) of a span of row `y` from `x0`, storing each
/// one's colour and, if `area` (for the profiler's map), its primitive's area.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn run_batch<L: Lane<Array = [f32; 8]>>(
    prims: &Prims<'_>,
    sh: &mut Shader<L>,
    jobs: &[Job],
    batch: &[u16],
    x0: u32,
    y: u32,
    color: &mut [Vec4],
    area: Option<&mut [f32]>,
) {
    if batch.is_empty() {
        return;
    }
    let m = batch.len();
    let mut at = [(NONE, 0, 0, 0.0); BATCH];
    for (a, &b) in at.iter_mut().zip(batch) {
        let jb = jobs[b as usize];
        *a = (jb.r, x0 + jb.k, y, jb.depth);
    }
    let (mut rgba, mut areas) = ([Vec4::ZERO; BATCH], [0.0; BATCH]);
    let want = area.is_some().then_some(&mut areas[..m]);
    sh.shade_many(prims, &at[..m], &mut rgba[..m], want);
    for (k, &b) in batch.iter().enumerate() {
        color[b as usize] = rgba[k];
    }
    if let Some(area) = area {
        for (k, &b) in batch.iter().enumerate() {
            area[b as usize] = areas[k];
        }
    }
}

/// Runs fragment shaders, keeping the last primitive's setup while pixels share it.
pub(super) struct Shader<L = F8> {
    cached: Current<L>,
    draw: Option<DrawState<L>>,
    pub(super) invocations: u64,
    /// Factor on derivatives ([`Target::derivative_scale`](super::Target)).
    scale: f32,
}

impl<L: Lane<Array = [f32; 8]>> Shader<L> {
    #[inline(always)]
    pub(super) fn new(derivative_scale: f32) -> Self {
        Shader {
            cached: Current {
                r: NONE,
                setup: Setup::EMPTY,
                v: [L::splat(0.0); 3],
            },
            draw: None,
            invocations: 0,
            scale: derivative_scale,
        }
    }

    /// Area in pixels of the primitive shaded last (0 before any).
    pub(super) fn area(&self) -> f32 {
        let one = super::setup::ONE as f64;
        (self.cached.setup.area as f64 / (2.0 * one * one)) as f32
    }

    /// The colours and alphas of up to [`BATCH`] fragments `(r, x, y, depth)` of one draw,
    /// into `out`, and where asked the area of each one's primitive into `areas`: varyings interpolated at
    /// the pixel centre (GLSL's default, also under multisampling), derivatives over the
    /// quad, and the shader given them all at once ([`FragmentShader::shade_many`]).
    ///
    /// [`FragmentShader::shade_many`]: super::FragmentShader::shade_many
    #[inline(always)]
    pub(super) fn shade_many(
        &mut self,
        prims: &Prims<'_>,
        at: &[(PrimRef, u32, u32, f32)],
        out: &mut [Vec4],
        mut areas: Option<&mut [f32]>,
    ) {
        debug_assert!(at.len() <= BATCH && out.len() == at.len());
        let mut qs = [Interpolated::default(); BATCH];
        for (k, (q, &(r, x, y, _))) in qs.iter_mut().zip(at).enumerate() {
            *q = self.interpolate(prims, r, x, y);
            if let Some(a) = areas.as_deref_mut() {
                a[k] = self.area();
            }
        }
        let DrawState { n, draw, .. } = *self.draw.as_ref().unwrap();
        let draw = &prims.draws[draw];
        let frags: [Fragment<'_>; BATCH] = std::array::from_fn(|k| {
            let (_, x, y, depth) = at.get(k).copied().unwrap_or((NONE, 0, 0, 0.0));
            qs[k].fragment(x, y, depth, n)
        });
        let frags = &frags[..at.len()];
        match draw.blend {
            Blend::Opaque => {
                let mut rgb = [Vec3::ZERO; BATCH];
                draw.shader.shade_many(frags, &mut rgb[..at.len()]);
                for (o, c) in out.iter_mut().zip(rgb) {
                    *o = c.extend(1.0);
                }
            }
            Blend::Over => draw.shader.shade_rgba_many(frags, out),
        }
    }

    /// Sets primitive `r` up (unless it is the one kept) and interpolates its varyings and
    /// their derivatives at pixel `(x, y)`; counts one shader run.
    #[inline(always)]
    fn interpolate(&mut self, prims: &Prims<'_>, r: PrimRef, x: u32, y: u32) -> Interpolated {
        self.invocations += 1;
        if self.cached.r != r {
            let (d, pos, v) = prims.fetch(r);
            let c = &mut self.cached;
            c.setup = Setup::for_interpolation(pos).expect("a kept primitive has an area");
            if self.draw.as_ref().map(|s| s.draw) != Some(d) {
                let draw = &prims.draws[d];
                let vb = draw.vertices;
                self.draw = Some(DrawState {
                    draw: d,
                    n: vb.varying_count(),
                    derivatives: draw.shader.uses_derivatives(),
                    derived: (!vb.derived.is_empty())
                        .then(|| vb.derived.lanes().map(L::from_array)),
                });
            }
            // Varyings in the setup's corner order.
            let order = c.setup.order;
            c.v = order.map(|o| L::from_array(v[o]));
            c.r = r;
        }
        let Current { setup: s, v, .. } = &self.cached;
        let DrawState {
            derived,
            derivatives,
            ..
        } = self.draw.as_ref().unwrap();
        // Edge values at the centre, stepped exactly to the quad's other column and row.
        let edges = s.edges_from(x as i32, y as i32);
        let e = edges.map(|ed| ed.origin);
        let (sgx, sgy) = (
            if x & 1 == 0 { 1 } else { -1 },
            if y & 1 == 0 { 1 } else { -1 },
        );
        let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
        // Where the plane does not reach the centre in front of the eye: keep NaN-free.
        let var = varyings_at(s, v, derived, e, cx, cy).unwrap_or(L::splat(0.0));
        if !derivatives {
            // The shader reads none: no neighbouring pixels to interpolate.
            return Interpolated {
                var: var.to_array(),
                ..Default::default()
            };
        }
        // Fine derivatives over the 2x2 quad: the other column (row) of the pair, with the
        // sign of GLSL's value at the odd column (row) minus the even one.
        let (step_x, step_y) = (edges.map(|ed| ed.step_x), edges.map(|ed| ed.step_y));
        let quad = (s, v, derived, e, var, self.scale);
        let ddx = quad_difference(quad, step_x, sgx, cx + sgx as f32, cy);
        let ddy = quad_difference(quad, step_y, sgy, cx, cy + sgy as f32);
        Interpolated {
            var: var.to_array(),
            ddx: ddx.to_array(),
            ddy: ddy.to_array(),
        }
    }
}

/// The varyings of a primitive (setup `s`, corner varyings `v`, the draw's derived ones)
/// where the edge values are `e`, at window coordinates `(fx, fy)`; `None` where its plane
/// does not reach that point in front of the eye. (Functions, not closures, here and in
/// [`quad_difference`]: a closure LLVM keeps out of line is built without the AVX2 of the
/// span that calls it.)
#[inline(always)]
fn varyings_at<L: Lane<Array = [f32; 8]>>(
    s: &Setup,
    v: &[L; 3],
    derived: &Option<[L; 4]>,
    e: [i64; 3],
    fx: f32,
    fy: f32,
) -> Option<L> {
    let (w, clip_w) = s.weights_and_w_from_edges(e)?;
    // In the scalar order: (w0 v0 + w1 v1) + w2 v2, lane by lane.
    let stored = L::splat(w[0]) * v[0] + L::splat(w[1]) * v[1] + L::splat(w[2]) * v[2];
    Some(match derived {
        // Zero in each other's lanes.
        Some([kx, ky, k1, off]) => {
            let (fx, fy) = (L::splat(fx), L::splat(fy));
            stored + ((fx * *kx + fy * *ky + *k1) * L::splat(clip_w) + *off)
        }
        None => stored,
    })
}

/// What [`quad_difference`] needs of the pixel: setup, corner and derived varyings, the
/// centre's edge values and varyings, and the derivative scale.
type Quad<'a, L> = (&'a Setup, &'a [L; 3], &'a Option<[L; 4]>, [i64; 3], L, f32);

/// The scaled difference of the varyings at the quad's other column (or row), `sign`
/// edge steps `step` away at `(fx, fy)`, and the centre's, signed as GLSL's odd minus
/// even; zero where the plane does not reach there.
#[inline(always)]
fn quad_difference<L: Lane<Array = [f32; 8]>>(
    (s, v, derived, e, var, scale): Quad<'_, L>,
    step: [i64; 3],
    sign: i64,
    fx: f32,
    fy: f32,
) -> L {
    let q = [
        e[0] + sign * step[0],
        e[1] + sign * step[1],
        e[2] + sign * step[2],
    ];
    match varyings_at(s, v, derived, q, fx, fy) {
        Some(vq) => (vq - var) * L::splat(sign as f32 * scale),
        None => L::splat(0.0),
    }
}

/// Varyings and their derivatives at one pixel.
#[derive(Clone, Copy, Default)]
struct Interpolated {
    var: [f32; MAX_VARYINGS],
    ddx: [f32; MAX_VARYINGS],
    ddy: [f32; MAX_VARYINGS],
}

impl Interpolated {
    fn fragment(&self, x: u32, y: u32, depth: f32, n: usize) -> Fragment<'_> {
        Fragment {
            x,
            y,
            depth,
            var: &self.var[..n],
            ddx: &self.ddx[..n],
            ddy: &self.ddy[..n],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`unorm_lanes`] in the AVX2 build (the CPU has AVX2: the caller checks).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn unorm_avx2(colors: &[Vec4], out: &mut [[u8; 3]]) {
        unorm_lanes::<crate::lane::F8Avx>(colors, out)
    }

    #[test]
    fn colours_in_lanes_are_the_scalar_bytes() {
        // NaN, infinities, signed zeros, out of range and values at every rounding edge,
        // in runs of 0 to 40 colours (whole groups of eight and a remainder), in both builds.
        let special = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            0.0,
            -1.0,
            2.0,
            1.0,
            0.5 / 255.0,
            0.5 / 255.0 - 1e-9,
            254.5 / 255.0,
            f32::MIN_POSITIVE,
        ];
        let mut rng = crate::geometry::rng::Rng::new(9);
        let mut values: Vec<f32> = special.to_vec();
        values.extend((0..500).map(|k| {
            // Near the midpoints between levels, and anywhere in [-0.2, 1.2].
            if k % 2 == 0 {
                ((k / 2 % 256) as f32 + 0.5) / 255.0 + rng.uniform(-1e-6, 1e-6)
            } else {
                rng.uniform(-0.2, 1.2)
            }
        }));
        let mut checked = 0;
        for len in 0..=40 {
            let colors: Vec<Vec4> = (0..len)
                .map(|k| {
                    let v = |j: usize| values[(k * 7 + j * 3 + len) % values.len()];
                    Vec4::new(v(0), v(1), v(2), v(3))
                })
                .collect();
            let want: Vec<[u8; 3]> = colors.iter().map(|c| unorm(c.truncate())).collect();
            let mut got = vec![[7; 3]; len];
            unorm_lanes::<F8>(&colors, &mut got);
            assert_eq!(got, want, "baseline, {len} colours");
            #[cfg(target_arch = "x86_64")]
            if crate::lane::has_avx2() {
                let mut got = vec![[7; 3]; len];
                // SAFETY: the CPU supports AVX2 (checked just above).
                unsafe { unorm_avx2(&colors, &mut got) };
                assert_eq!(got, want, "AVX2, {len} colours");
            }
            checked += len;
        }
        assert_eq!(checked, 820);
    }
}
