//! Vertex stage: runs a vertex shader over every vertex of a draw, in parallel, into a
//! [`VertexBuffer`] of clip positions and varyings; the viewport transform projects each
//! position once, for setup, and records where it lies in an outcode. Given a [`Viewport`],
//! the runners apply it to each worker's vertices as soon as they are shaded (while they are
//! in cache); [`viewport_transform`] does the same to a buffer afterwards.
//!
//! A shader returns `None` for a vertex it culls (for example one that only feeds triangles
//! wholly outside the frustum); its clip position is stored as NaN and setup drops every
//! triangle that uses it.

use super::probe::{Probe, Span};
use crate::lane::{gather, Lane};
use glam::{Mat4, Vec4};
use rayon::prelude::*;

/// Most varyings (floats) a vertex may carry.
pub const MAX_VARYINGS: usize = 8;

/// Post-transform vertices: positions, `stride` stored varyings per vertex, and the
/// [`Derived`] varyings that follow them, which shading evaluates at each pixel.
///
/// `pos` holds clip positions as the vertex stage writes them. After [`viewport_transform`],
/// `code` has one [`outcode`](super::clip::outcode) per vertex and every vertex whose code has
/// [`WINDOW`](super::clip::WINDOW) holds its
/// window position instead (`x, y` in pixels, window depth, `1/w`); the others keep their clip
/// position.
#[derive(Clone, Debug, Default)]
pub struct VertexBuffer {
    pub pos: Vec<Vec4>,
    pub varyings: Vec<f32>,
    pub stride: usize,
    pub code: Vec<u8>,
    /// The viewport `code` and the window-form positions are for, once projected.
    pub viewport: Option<Viewport>,
    /// Varyings after the stored ones, as affine functions of the position.
    pub derived: Derived,
}

/// Varyings a vertex shader need not store because they are affine functions of the clip
/// position's x, y and w (a view-space position, a world height under a perspective
/// projection): each one is `coef . clip + offset`, with no term in clip z.
///
/// Shading evaluates them at each pixel from the pixel's window position and `w` (which
/// interpolation has at hand) instead of interpolating per-vertex values: an affine function
/// of the position interpolates, perspective-correctly, to the same function of the
/// interpolated position, so the fragment shader sees what a stored varying would give it,
/// up to rounding. Storing them cost the ocean 4 of its 7 floats per vertex, 38 MB of memory
/// written once and mostly never read; clipping need not carry them either.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Derived {
    /// How many (at most [`Derived::MAX`]).
    len: usize,
    /// Row `k`: varying `k`'s coefficients on the clip position.
    clip: Mat4,
    /// The constant terms.
    offset: Vec4,
    /// The same over window coordinates, placed in the lanes the varyings take after the
    /// `stride` stored ones (the other lanes zero): varying lane `k` at window `(x, y)` is
    /// `(x lanes[0][k] + y lanes[1][k] + lanes[2][k]) w + lanes[3][k]` (see
    /// [`Derived::lanes`]). All zero until the buffer has a viewport.
    lanes: [[f32; MAX_VARYINGS]; 4],
}

impl Derived {
    /// Most varyings one buffer derives.
    pub const MAX: usize = 4;

    /// Varyings `coef . clip + offset`, in this order.
    ///
    /// # Panics
    /// With more than [`Derived::MAX`] of them, or a coefficient on clip z.
    pub fn new(rows: &[(Vec4, f32)]) -> Self {
        assert!(
            rows.len() <= Self::MAX,
            "at most {} derived varyings",
            Self::MAX
        );
        assert!(
            rows.iter().all(|r| r.0.z == 0.0),
            "derived varyings depend on clip x, y and w only"
        );
        let row = |k: usize| rows.get(k).map_or(Vec4::ZERO, |r| r.0);
        Derived {
            len: rows.len(),
            clip: Mat4::from_cols(row(0), row(1), row(2), row(3)).transpose(),
            offset: Vec4::from_array(std::array::from_fn(|k| rows.get(k).map_or(0.0, |r| r.1))),
            lanes: [[0.0; MAX_VARYINGS]; 4],
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Prepares [`Derived::lanes`] for viewport `vp` ([`super::setup::to_window`]) and
    /// `stride` stored varyings.
    fn set_viewport(&mut self, vp: Viewport, stride: usize) {
        let (sx, sy) = (2.0 / vp.width as f32, 2.0 / vp.height as f32);
        // clip = ((x sx - 1) w, (1 - y sy) w, _, w): in terms of (x, y, 1), times w.
        let to_clip = Mat4::from_cols(
            Vec4::new(sx, 0.0, 0.0, 0.0),
            Vec4::new(0.0, -sy, 0.0, 0.0),
            Vec4::ZERO,
            Vec4::new(-1.0, 1.0, 0.0, 1.0),
        );
        let m = self.clip * to_clip;
        let cols = [m.x_axis, m.y_axis, m.w_axis, self.offset];
        for (lane, col) in self.lanes.iter_mut().zip(cols) {
            *lane = [0.0; MAX_VARYINGS];
            lane[stride..stride + self.len].copy_from_slice(&col.to_array()[..self.len]);
        }
    }

    /// The derived varyings at clip position `p` (lanes past [`Derived::len`] are zero).
    #[inline(always)]
    pub fn at_clip(&self, p: Vec4) -> Vec4 {
        self.clip * p + self.offset
    }

    /// Window-coordinate coefficients `[x, y, 1, offset]` by varying lane, for a buffer
    /// with a viewport: the varyings at window `(x, y)` (pixels) where the clip w is `w` are
    /// `(x c[0] + y c[1] + c[2]) w + c[3]` in the lanes after the stored ones, zero elsewhere.
    #[inline(always)]
    pub fn lanes(&self) -> &[[f32; MAX_VARYINGS]; 4] {
        &self.lanes
    }
}

/// The target size the viewport transform maps into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Viewport {
    pub width: u32,
    pub height: u32,
}

impl Viewport {
    /// Outcodes of `pos` into `code`, and window positions in place for the vertices that
    /// have them: [`Viewport::project_lanes`] on whole groups of lanes (one by one, it
    /// compiled to a compare and branch per plane and vertex), the rest one at a time.
    #[inline]
    pub fn project(self, pos: &mut [Vec4], code: &mut [u8]) {
        project_in_lanes(self, pos, code)
    }

    /// [`Viewport::project`] one vertex at a time.
    #[inline]
    pub fn project_each(self, pos: &mut [Vec4], code: &mut [u8]) {
        for (p, c) in pos.iter_mut().zip(code) {
            *c = super::clip::outcode(*p);
            if *c & super::clip::WINDOW != 0 {
                *p = super::setup::to_window(*p, self.width, self.height);
            }
        }
    }

    /// [`Viewport::project`] of each lane's clip position: the position to store (window
    /// form where the code has [`WINDOW`](super::clip::WINDOW)) and the outcode as a whole
    /// number, bit for bit what `project` stores.
    #[inline(always)]
    pub fn project_lanes<L: Lane>(self, clip: [L; 4]) -> ([L; 4], L) {
        let code = super::clip::outcode_lanes(clip);
        let win = super::setup::to_window_lanes(clip, self.width, self.height);
        // WINDOW (64) is the highest bit a code holds besides INVALID (128), which comes
        // alone: codes 64..=127 have it.
        let (lo, hi) = (L::splat(64.0), L::splat(127.0));
        let is_window = code.ge_select(
            lo,
            hi.ge_select(code, L::splat(1.0), L::splat(0.0)),
            L::splat(0.0),
        );
        let pos = std::array::from_fn(|k| is_window.gt_select(L::splat(0.0), win[k], clip[k]));
        (pos, code)
    }
}

crate::lane::simd_kernel_avx512! {
    /// [`Viewport::project`]'s body.
    fn project_in_lanes(vp: Viewport, pos: &mut [Vec4], code: &mut [u8]) => project_kernel
}

#[inline(always)]
fn project_kernel<L: Lane>(vp: Viewport, pos: &mut [Vec4], code: &mut [u8]) {
    let n = pos.len().min(code.len());
    let whole = n - n % L::LANES;
    let (pos, rest) = pos[..n].split_at_mut(whole);
    let (code, code_rest) = code[..n].split_at_mut(whole);
    for (ps, cs) in pos
        .chunks_exact_mut(L::LANES)
        .zip(code.chunks_exact_mut(L::LANES))
    {
        // Component `c` of each position of the group, as lanes.
        let clip: [L; 4] = std::array::from_fn(|c| gather::<L>(|j| ps[j][c]));
        let (p, k) = vp.project_lanes(clip);
        store_positions::<L>(&p.map(L::to_array), ps);
        store_codes::<L>(&k.to_i32_array(), cs);
    }
    vp.project_each(rest, code_rest);
}

/// The first `out.len()` lanes of positions `p` (x, y, z, w lanes) into `out`.
#[inline(always)]
pub(crate) fn store_positions<L: Lane>(p: &[L::Array; 4], out: &mut [Vec4]) {
    for (j, d) in out.iter_mut().enumerate() {
        *d = Vec4::new(
            p[0].as_ref()[j],
            p[1].as_ref()[j],
            p[2].as_ref()[j],
            p[3].as_ref()[j],
        );
    }
}

/// The first `out.len()` lanes of outcodes `code` ([`Viewport::project_lanes`]' whole
/// numbers 0..=128, converted in lanes) into `out` as bytes.
#[inline(always)]
pub(crate) fn store_codes<L: Lane>(code: &L::IArray, out: &mut [u8]) {
    for (d, &s) in out.iter_mut().zip(code.as_ref()) {
        *d = s as u8;
    }
}

/// The viewport transform, in place and in parallel: outcodes, and window positions for the
/// vertices that have them.
pub fn viewport_transform(vb: &mut VertexBuffer, width: u32, height: u32) {
    let vp = Viewport { width, height };
    vb.derived.set_viewport(vp, vb.stride);
    vb.viewport = Some(vp);
    vb.code = vec![0; vb.pos.len()];
    vb.pos
        .par_chunks_mut(4096)
        .zip(vb.code.par_chunks_mut(4096))
        .for_each(|(pos, code)| vp.project(pos, code));
}

impl VertexBuffer {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The clip position of vertex `i` (after [`viewport_transform`], rebuilt from window
    /// form where needed, up to rounding).
    #[inline]
    pub fn clip_position(&self, i: usize, width: u32, height: u32) -> Vec4 {
        if self
            .code
            .get(i)
            .is_some_and(|&c| c & super::clip::WINDOW != 0)
        {
            super::setup::from_window(self.pos[i], width, height)
        } else {
            self.pos[i]
        }
    }

    /// Frees the outcodes, which only rasterization reads: for a frame that has been
    /// rasterized and will rasterize nothing again ([`all_opaque`](super::all_opaque)
    /// draws; shading reads positions and varyings alone). 2.4 MB for the 1080p ocean.
    pub fn release_codes(&mut self) {
        self.code = Vec::new();
    }

    /// Vertex `i`'s stored varyings.
    #[inline]
    pub fn varyings(&self, i: usize) -> &[f32] {
        &self.varyings[i * self.stride..(i + 1) * self.stride]
    }

    /// Varyings per vertex as shaders see them: the stored ones, then the derived ones.
    pub fn varying_count(&self) -> usize {
        self.stride + self.derived.len()
    }

    /// Attaches the varyings that follow the stored ones (see [`Derived`]).
    pub fn with_derived(mut self, derived: Derived) -> Self {
        assert!(
            self.stride + derived.len() <= MAX_VARYINGS,
            "at most {MAX_VARYINGS} varyings"
        );
        self.derived = derived;
        if let Some(vp) = self.viewport {
            self.derived.set_viewport(vp, self.stride);
        }
        self
    }

    /// Vertex `i`'s stored varyings padded with zeros to [`MAX_VARYINGS`]. One fixed-width
    /// read and a select where the buffer allows it: copying a run-time-length slice went
    /// through `memmove` and stalled the wide load that followed (15 % of shading's fetch in
    /// perf).
    #[inline(always)]
    pub fn varyings_padded(&self, i: usize) -> [f32; MAX_VARYINGS] {
        let start = i * self.stride;
        match self.varyings.get(start..start + MAX_VARYINGS) {
            Some(w) => {
                let w: &[f32; MAX_VARYINGS] = w.try_into().expect("a slice of MAX_VARYINGS");
                // The lanes past the stride cleared by a mask from a table: whole-register
                // ANDs, where choosing lane by lane compiled to a load and a store per lane.
                const KEEP: [[u32; MAX_VARYINGS]; MAX_VARYINGS + 1] = {
                    let mut t = [[0; MAX_VARYINGS]; MAX_VARYINGS + 1];
                    let mut s = 0;
                    while s <= MAX_VARYINGS {
                        let mut k = 0;
                        while k < s {
                            t[s][k] = !0;
                            k += 1;
                        }
                        s += 1;
                    }
                    t
                };
                let keep = &KEEP[self.stride.min(MAX_VARYINGS)];
                std::array::from_fn(|k| f32::from_bits(w[k].to_bits() & keep[k]))
            }
            None => super::draw::padded(self.varyings(i)),
        }
    }
}

/// Outcodes for `count` vertices if the stage projects them (`viewport`), else none.
fn codes_for(viewport: Option<Viewport>, count: usize) -> Vec<u8> {
    if viewport.is_some() {
        vec![0; count]
    } else {
        Vec::new()
    }
}

/// Shades `count` vertices with `shader(i, varyings_out)` in parallel, then (with a
/// `viewport`) applies [`viewport_transform`] to each worker's share.
pub fn run<F>(count: usize, stride: usize, viewport: Option<Viewport>, shader: F) -> VertexBuffer
where
    F: Fn(usize, &mut [f32]) -> Option<Vec4> + Sync,
{
    assert!(stride <= MAX_VARYINGS, "at most {MAX_VARYINGS} varyings");
    let mut clip = zeroed_positions(count);
    let mut varyings = vec![0.0f32; count * stride];
    let mut code = codes_for(viewport, count);
    const CHUNK: usize = 4096;
    let st = stride.max(1);
    let chunk_lens = (0..count).step_by(CHUNK).map(|s| (count - s).min(CHUNK));
    let codes = split_by_lens(
        &mut code,
        chunk_lens.map(|l| l * viewport.is_some() as usize),
    );
    clip.par_chunks_mut(CHUNK)
        .zip(varyings.par_chunks_mut(CHUNK * st))
        .zip(codes)
        .enumerate()
        .for_each(|(c, ((clip, var), code))| {
            for (k, out) in clip.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                let v = &mut var[k * stride..(k + 1) * stride];
                *out = shader(i, v).unwrap_or(Vec4::NAN);
            }
            if let Some(vp) = viewport {
                vp.project(clip, code);
            }
        });
    VertexBuffer {
        pos: clip,
        varyings,
        stride,
        code,
        viewport,
        derived: Derived::default(),
    }
}

/// `count` zero clip positions, from zeroed memory: `vec![Vec4::ZERO; count]` writes every
/// element on one thread (45 MB and its page faults for the 1080p ocean, some 20 ms), whereas
/// zeroed allocation leaves the pages to fault in the workers that write them.
pub fn zeroed_positions(count: usize) -> Vec<Vec4> {
    let zeroed = Box::<[Vec4]>::new_zeroed_slice(count);
    // SAFETY: a Vec4 is four f32, and all-zero bits are the f32 0.0, so the zeroed memory
    // holds `count` valid (zero) values.
    Vec::from(unsafe { zeroed.assume_init() })
}

/// Cuts `buf` into consecutive slices of the given lengths (their sum must not exceed it).
pub fn split_by_lens<T>(buf: &mut [T], lens: impl Iterator<Item = usize>) -> Vec<&mut [T]> {
    let mut out = Vec::with_capacity(lens.size_hint().0);
    let mut rest = buf;
    for len in lens {
        let (row, tail) = std::mem::take(&mut rest).split_at_mut(len);
        out.push(row);
        rest = tail;
    }
    out
}

/// One row of a [`run_rows`] stage's output, for its shader to fill.
pub struct RowOut<'a> {
    /// Clip positions; with a viewport, what [`Viewport::project`] makes of them.
    pub pos: &'a mut [Vec4],
    /// `stride` varyings per vertex.
    pub var: &'a mut [f32],
    /// With a viewport, each vertex's outcode (empty without one).
    pub code: &'a mut [u8],
    pub viewport: Option<Viewport>,
}

/// Shades vertices in consecutive rows of the given lengths (the buffer holds their sum):
/// the shader gets the row's number and its [`RowOut`] to fill, so it can shade several
/// vertices at once and project them into the `viewport` (if any) while they are in
/// registers. Rows run in parallel, each worker with its own `init()` state; a shader marks
/// a culled vertex by writing a NaN clip position. A tracing probe gets one span per row.
pub fn run_rows<S, I, F>(
    lens: &[usize],
    stride: usize,
    viewport: Option<Viewport>,
    init: I,
    shader: F,
    probe: &Probe,
) -> VertexBuffer
where
    I: Fn() -> S + Sync,
    F: Fn(&mut S, usize, RowOut<'_>) + Sync,
{
    assert!(stride <= MAX_VARYINGS, "at most {MAX_VARYINGS} varyings");
    let count: usize = lens.iter().sum();
    let mut clip = zeroed_positions(count);
    let mut varyings = vec![0.0f32; count * stride];
    let mut code = codes_for(viewport, count);
    let c_rows = split_by_lens(&mut clip, lens.iter().copied());
    let v_rows = split_by_lens(&mut varyings, lens.iter().map(|&l| l * stride));
    let o_rows = split_by_lens(
        &mut code,
        lens.iter().map(|&l| l * viewport.is_some() as usize),
    );
    let spans: Vec<Span> = c_rows
        .into_par_iter()
        .zip(v_rows)
        .zip(o_rows)
        .enumerate()
        .map_init(&init, |state, (r, ((pos, var), code))| {
            let t = std::time::Instant::now();
            let out = RowOut {
                pos,
                var,
                code,
                viewport,
            };
            shader(state, r, out);
            probe.trace.then(|| Span::since("vertex row", t, None))
        })
        .flatten()
        .collect();
    probe.record(spans);
    VertexBuffer {
        pos: clip,
        varyings,
        stride,
        code,
        viewport,
        derived: Derived::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_positions_are_zero_vectors() {
        // Empty, small and large enough to come from fresh zeroed pages.
        for n in [0, 1, 3, 1 << 20] {
            let v = zeroed_positions(n);
            assert_eq!(v.len(), n);
            assert!(v.iter().all(|&p| p == Vec4::ZERO && p.x.to_bits() == 0));
        }
    }

    #[test]
    fn projection_in_lanes_is_the_scalar_projection_bit_for_bit() {
        // Random clip positions in and around the frustum and guard band, points exactly on
        // their planes, w of either sign or zero, and non-finite components: eight lanes
        // store the outcodes and positions the scalar transform stores.
        use crate::lane::F8;
        let vp = Viewport {
            width: 1920,
            height: 1080,
        };
        let mut rng = crate::geometry::rng::Rng::new(3);
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            8.0,
            -8.0,
            f32::INFINITY,
            f32::NAN,
            1e-30,
        ];
        let mut points = Vec::new();
        for k in 0..40_000 {
            let w = match k % 5 {
                0 => 0.0,
                1 => -rng.uniform(0.0, 10.0),
                _ => rng.uniform(0.0, 10.0),
            };
            // z mostly between near and far, so that many are in window form.
            let s = w.abs().max(1.0);
            let mut p = [10.0, 10.0, 1.2].map(|r| rng.uniform(-r, r) * s);
            if k % 3 == 0 {
                // On a plane: a component at a multiple of w (1, -1, GUARD, ...).
                let j = (rng.uniform(0.0, 3.0) as usize).min(2);
                let m = special[(rng.uniform(0.0, 6.0) as usize).min(5)];
                p[j] = m * w;
            }
            if k % 97 == 0 {
                let j = (rng.uniform(0.0, 3.0) as usize).min(2);
                p[j] = special[(rng.uniform(0.0, 9.0) as usize).min(8)];
            }
            points.push(Vec4::new(p[0], p[1], p[2], w));
        }
        let mut seen_window = 0;
        for group in points.chunks_exact(8) {
            let lane = |c: usize| F8::from_array(std::array::from_fn(|j| group[j][c]));
            let (pos, code) = vp.project_lanes([lane(0), lane(1), lane(2), lane(3)]);
            let (pos, code) = (pos.map(F8::to_array), code.to_array());
            let mut want = group.to_vec();
            let mut want_code = [0u8; 8];
            vp.project_each(&mut want, &mut want_code);
            for j in 0..8 {
                assert_eq!(code[j] as u8, want_code[j], "code of {:?}", group[j]);
                assert_eq!(code[j], want_code[j] as f32, "code of {:?}", group[j]);
                let got = Vec4::new(pos[0][j], pos[1][j], pos[2][j], pos[3][j]);
                assert_eq!(
                    got.to_array().map(f32::to_bits),
                    want[j].to_array().map(f32::to_bits),
                    "position of {:?}",
                    group[j]
                );
                seen_window += (want_code[j] & super::super::clip::WINDOW != 0) as u32;
            }
        }
        assert!(seen_window > 5_000, "{seen_window} in window form");
        // `project` (this CPU's widest lanes, whole groups then the rest one by one) over
        // runs of every length up to three groups of sixteen and more, from three offsets.
        for len in (0..50).chain([997]) {
            for start in [0, 3, 13] {
                let src = &points[start..start + len];
                let (mut got, mut want) = (src.to_vec(), src.to_vec());
                let (mut got_code, mut want_code) = (vec![7u8; len], vec![9u8; len]);
                vp.project(&mut got, &mut got_code);
                vp.project_each(&mut want, &mut want_code);
                assert_eq!(got_code, want_code, "codes, {len} from {start}");
                let bits = |v: &[Vec4]| -> Vec<[u32; 4]> {
                    v.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
                };
                assert_eq!(bits(&got), bits(&want), "positions, {len} from {start}");
            }
        }
    }

    #[test]
    fn padded_varyings_are_the_vertex_own_then_zeros() {
        // Every stride, and the last vertices, where no full-width read fits.
        for stride in 0..=MAX_VARYINGS {
            let vb = run(11, stride, None, |i, out| {
                for (k, v) in out.iter_mut().enumerate() {
                    *v = (i * 10 + k) as f32 + 0.5;
                }
                Some(Vec4::ONE)
            });
            for i in 0..11 {
                let p = vb.varyings_padded(i);
                let want: [f32; MAX_VARYINGS] = std::array::from_fn(|k| {
                    if k < stride {
                        (i * 10 + k) as f32 + 0.5
                    } else {
                        0.0
                    }
                });
                assert_eq!(p, want, "stride {stride}, vertex {i}");
                assert_eq!(p, super::super::draw::padded(vb.varyings(i)));
            }
        }
    }
}
