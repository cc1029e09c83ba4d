//! Triangle setup: viewport transform, snapping to fixed point, edge functions, fill rule.
//!
//! Screen space has its origin at the top-left corner, y down, pixel `(x, y)` sampled at its
//! centre `(x + 0.5, y + 0.5)`. Vertices snap to 1/256 pixel (8 sub-pixel bits, as D3D11
//! and most GPUs). Edge functions are evaluated exactly in `i64`. The fill rule is top-left:
//! a sample on an edge belongs to the triangle only if that edge is a top edge (horizontal,
//! interior below) or a left edge, so triangles that share an edge cover every sample on it
//! exactly once.
//!
//! Window depth is `z_ndc * 0.5 + 0.5` (glDepthRange 0..1), interpolated linearly in screen
//! space, as on the GPU.

use super::draw::Cull;
use crate::lane::Lane;
use glam::Vec4;

/// Sub-pixel bits of snapped coordinates.
pub const SUBPIXEL_BITS: u32 = 8;
/// One pixel in fixed point.
pub const ONE: i64 = 1 << SUBPIXEL_BITS;
/// Most rows of a [`Setup::is_narrow`] triangle's pixel box: the lane paths' bound, far above
/// the sliver triangles of wave faces (8 to 20 rows) that need it.
pub const NARROW_ROWS: i32 = 64;
const HALF: i64 = ONE / 2;

/// Where the samples of a pixel lie: the standard multisample positions (Direct3D's and
/// Vulkan's standard locations, which OpenGL implementations use), in fixed point relative
/// to the pixel's top-left corner.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SamplePattern {
    /// Sample offsets in 1/256 pixel.
    pub offsets: Vec<(i64, i64)>,
    /// Least and greatest offset in x and in y.
    lo: (i64, i64),
    hi: (i64, i64),
}

impl SamplePattern {
    /// The standard pattern for `count` samples (1, 2, 4, 8 or 16); one sample lies at the
    /// pixel centre.
    ///
    /// # Panics
    /// For other counts (scene validation allows only these).
    pub fn standard(count: u32) -> Self {
        // In 1/16 pixel from the centre (D3D11 "standard sample positions").
        let rel: &[(i64, i64)] = match count {
            1 => &[(0, 0)],
            2 => &[(4, 4), (-4, -4)],
            4 => &[(-2, -6), (6, -2), (-6, 2), (2, 6)],
            8 => &[
                (1, -3),
                (-1, 3),
                (5, 1),
                (-3, -5),
                (-5, 5),
                (-7, -1),
                (3, 7),
                (7, -7),
            ],
            16 => &[
                (1, 1),
                (-1, -3),
                (-3, 2),
                (4, -1),
                (-5, -2),
                (2, 5),
                (5, 3),
                (3, -5),
                (-2, 6),
                (0, -7),
                (-4, -6),
                (-6, 4),
                (-8, 0),
                (7, -4),
                (6, 7),
                (-7, -8),
            ],
            _ => panic!("{count} samples per pixel: 1, 2, 4, 8 or 16 only"),
        };
        let offsets: Vec<(i64, i64)> = rel
            .iter()
            .map(|&(x, y)| (HALF + x * ONE / 16, HALF + y * ONE / 16))
            .collect();
        let lo = (
            offsets.iter().map(|o| o.0).min().unwrap(),
            offsets.iter().map(|o| o.1).min().unwrap(),
        );
        let hi = (
            offsets.iter().map(|o| o.0).max().unwrap(),
            offsets.iter().map(|o| o.1).max().unwrap(),
        );
        SamplePattern { offsets, lo, hi }
    }

    pub fn count(&self) -> usize {
        self.offsets.len()
    }
}

/// A set-up triangle, ready to rasterize and interpolate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// Snapped screen positions, counter-clockwise in the y-down sense used here (area > 0).
    pub x: [i64; 3],
    pub y: [i64; 3],
    /// Window depth at each vertex.
    pub z: [f32; 3],
    /// `1/w` at each vertex, for perspective-correct interpolation.
    pub inv_w: [f32; 3],
    /// Which input vertex each corner came from (setup may swap two to fix the orientation).
    pub order: [usize; 3],
    /// Twice the signed area in fixed point squared units (> 0).
    pub area: i64,
    /// Fill rule per edge: a sample is inside edge `k` when its edge value is `>= min_edge[k]`
    /// (0 for top and left edges, 1 otherwise, so samples exactly on other edges are out).
    pub min_edge: [i64; 3],

    /// Inclusive bounds of the pixels with a sample the triangle may cover, clamped to the
    /// target.
    pub min_x: i32,
    pub min_y: i32,
    pub max_x: i32,
    pub max_y: i32,
}

/// Edge `k` runs from corner `k+1` to corner `k+2`; its function is positive inside and is
/// the barycentric weight of corner `k` (times `area`).
#[derive(Clone, Copy, Debug)]
pub struct Edge {
    /// Value at the starting sample.
    pub origin: i64,
    /// Change per pixel step in x and in y.
    pub step_x: i64,
    pub step_y: i64,
}

/// Window depth as a function of the edge values: `z = z0 + e1 * dz1 + e2 * dz2`.
#[derive(Clone, Copy, Debug)]
pub struct DepthPlane {
    z0: f64,
    dz1: f64,
    dz2: f64,
}

impl DepthPlane {
    /// Window depth from the three (unbiased) edge values at a sample.
    #[inline(always)]
    pub fn depth(&self, e: [i64; 3]) -> f32 {
        self.depth_at(e[1] as f64, e[2] as f64)
    }

    /// [`DepthPlane::depth`] from edges 1 and 2's values, already in `f64` (the rasterizer
    /// adds sample deltas to them there, exactly).
    #[inline(always)]
    pub fn depth_at(&self, e1: f64, e2: f64) -> f32 {
        (self.z0 + e1 * self.dz1 + e2 * self.dz2) as f32
    }
}

/// Why setup produced no triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reject {
    /// Zero area after snapping.
    Degenerate,
    /// Its bounding box holds no sample, or its only candidate sample is not covered.
    NoSample,
}

/// The viewport transform: clip position (`w > 0`) to window position `(x, y, z, 1/w)` with
/// x and y in pixels (origin top-left, y down) and `z = z_ndc * 0.5 + 0.5`.
#[inline(always)]
pub fn to_window(p: Vec4, width: u32, height: u32) -> Vec4 {
    Vec4::from_array(to_window_lanes::<f32>(p.to_array(), width, height))
}

/// [`to_window`] of each lane's clip position: the one formula (the scalar form is its
/// one-lane case).
#[inline(always)]
pub fn to_window_lanes<L: Lane>([x, y, z, w]: [L; 4], width: u32, height: u32) -> [L; 4] {
    let c = L::splat;
    let iw = c(1.0) / w;
    [
        (x * iw * c(0.5) + c(0.5)) * c(width as f32),
        (c(0.5) - y * iw * c(0.5)) * c(height as f32),
        z * iw * c(0.5) + c(0.5),
        iw,
    ]
}

/// The inverse of [`to_window`] (up to rounding), for the rare triangles that need clipping.
#[inline]
pub fn from_window(p: Vec4, width: u32, height: u32) -> Vec4 {
    let w = 1.0 / p.w;
    Vec4::new(
        (p.x / width as f32 * 2.0 - 1.0) * w,
        (1.0 - p.y / height as f32 * 2.0) * w,
        (p.z * 2.0 - 1.0) * w,
        w,
    )
}

/// Nearest fixed-point value of a screen coordinate (ties up), without a libm call.
///
/// Window coordinates inside the guard band are below 2^17 pixels in magnitude, so adding
/// 2^26 makes `v * ONE + 0.5` positive, where truncation is `floor`; every step is exact
/// in `f64`.
#[inline(always)]
fn snap(v: f32) -> i64 {
    const OFFSET: f64 = (1u64 << 26) as f64;
    (v as f64 * ONE as f64 + (0.5 + OFFSET)) as i64 - OFFSET as i64
}

/// The least of three values (plain compares: the slice iterator's `min` compiled to a
/// compare through references and a branch per step in the rasterizer's hot path).
#[inline(always)]
fn lowest(v: &[i64; 3]) -> i64 {
    v[0].min(v[1]).min(v[2])
}

/// The greatest of three values (see [`lowest`]).
#[inline(always)]
fn highest(v: &[i64; 3]) -> i64 {
    v[0].max(v[1]).max(v[2])
}

/// How far three values spread.
#[inline(always)]
fn span(v: &[i64; 3]) -> i64 {
    highest(v) - lowest(v)
}

/// Fixed-point screen x of the centre of pixel column `px`.
#[inline(always)]
pub fn sample_x(px: i32) -> i64 {
    px as i64 * ONE + HALF
}

impl Setup {
    /// No triangle (zero area, empty bounds): a placeholder for caches that hold none yet.
    pub const EMPTY: Setup = Setup {
        x: [0; 3],
        y: [0; 3],
        z: [0.0; 3],
        inv_w: [0.0; 3],
        order: [0, 1, 2],
        area: 0,
        min_edge: [0; 3],
        min_x: 0,
        min_y: 0,
        max_x: -1,
        max_y: -1,
    };

    /// Sets up a triangle from window positions ([`to_window`]: pixel x and y, window depth,
    /// `1/w`), all in front of the eye and inside the guard band, for one sample per pixel
    /// at its centre.
    #[inline(always)]
    pub fn new(win: [Vec4; 3], width: u32, height: u32) -> Result<Setup, Reject> {
        Self::build(win, width, height, (HALF, HALF), (HALF, HALF), |s| {
            s.covers(s.min_x, s.min_y)
        })
    }

    /// [`Setup::new`] for the samples of `pattern`: the bounds hold every pixel with a sample
    /// inside the triangle's bounding box.
    #[inline(always)]
    pub fn with_samples(
        win: [Vec4; 3],
        width: u32,
        height: u32,
        pattern: &SamplePattern,
    ) -> Result<Setup, Reject> {
        Self::build(win, width, height, pattern.lo, pattern.hi, |s| {
            let (sx, sy) = (s.min_x as i64 * ONE, s.min_y as i64 * ONE);
            pattern
                .offsets
                .iter()
                .any(|&(ox, oy)| s.covers_point(sx + ox, sy + oy))
        })
    }

    /// What shading needs of a triangle the rasterizer kept, and the first step of every
    /// setup: the snapped corners in counter-clockwise order (two swapped where the area was
    /// negative), their depths and `1/w`, the order and the area. The bounds, fill-rule
    /// biases and coverage test that only rasterization uses are left empty. `None` for a
    /// zero area (no kept triangle has one).
    #[inline(always)]
    pub fn for_interpolation(win: [Vec4; 3]) -> Option<Setup> {
        let mut x = win.map(|p| snap(p.x));
        let mut y = win.map(|p| snap(p.y));
        let mut z = win.map(|p| p.z);
        let mut inv_w = win.map(|p| p.w);
        let mut area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
        let mut order = [0, 1, 2];
        if area == 0 {
            return None;
        }
        if area < 0 {
            x.swap(1, 2);
            y.swap(1, 2);
            z.swap(1, 2);
            inv_w.swap(1, 2);
            order.swap(1, 2);
            area = -area;
        }
        Some(Setup {
            x,
            y,
            z,
            inv_w,
            order,
            area,
            min_edge: [0; 3],
            min_x: 0,
            min_y: 0,
            max_x: -1,
            max_y: -1,
        })
    }

    /// Setup with samples at offsets between `lo` and `hi` in each pixel; `covered` decides
    /// whether a one-pixel triangle covers any of its samples.
    #[inline(always)]
    fn build(
        win: [Vec4; 3],
        width: u32,
        height: u32,
        lo: (i64, i64),
        hi: (i64, i64),
        covered: impl Fn(&Setup) -> bool,
    ) -> Result<Setup, Reject> {
        let mut s = Self::for_interpolation(win).ok_or(Reject::Degenerate)?;
        let (x, y) = (s.x, s.y);
        let (lo_x, hi_x) = (lowest(&x), highest(&x));
        let (lo_y, hi_y) = (lowest(&y), highest(&y));
        // Pixels with a sample in [lo, hi]: ceil((lo - hi_off) / ONE) ..= floor((hi - lo_off) / ONE).
        let min_x = (lo_x - hi.0 + ONE - 1).div_euclid(ONE).max(0);
        let max_x = (hi_x - lo.0).div_euclid(ONE).min(width as i64 - 1);
        let min_y = (lo_y - hi.1 + ONE - 1).div_euclid(ONE).max(0);
        let max_y = (hi_y - lo.1).div_euclid(ONE).min(height as i64 - 1);
        if min_x > max_x || min_y > max_y {
            return Err(Reject::NoSample);
        }
        (s.min_x, s.min_y) = (min_x as i32, min_y as i32);
        (s.max_x, s.max_y) = (max_x as i32, max_y as i32);
        s.min_edge = [0, 1, 2].map(|k| -s.bias(k));
        if s.min_x == s.max_x && s.min_y == s.max_y && !covered(&s) {
            return Err(Reject::NoSample);
        }
        Ok(s)
    }

    /// Whether the triangle as given is counter-clockwise with y up (GL's front face). In
    /// this y-down space that is a negative area, which setup fixed by swapping corners.
    #[inline]
    pub fn front_facing(&self) -> bool {
        self.order[1] == 2
    }

    /// Top-left bias of edge `k`: 0 for top and left edges, -1 otherwise (so `E >= 0` after
    /// the bias means inside, `E == 0` on a top or left edge included).
    #[inline]
    fn bias(&self, k: usize) -> i64 {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        let dx = self.x[b] - self.x[a];
        let dy = self.y[b] - self.y[a];
        // With area > 0 in y-down space, a top edge runs in +x with dy == 0 and a left edge
        // runs upwards (dy < 0).
        let top_left = (dy == 0 && dx > 0) || dy < 0;
        if top_left {
            0
        } else {
            -1
        }
    }

    /// Unbiased edge function `k` at fixed-point point `(px, py)`.
    #[inline(always)]
    pub fn edge_at(&self, k: usize, px: i64, py: i64) -> i64 {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        (self.x[b] - self.x[a]) * (py - self.y[a]) - (self.y[b] - self.y[a]) * (px - self.x[a])
    }

    /// The three edges (unbiased values), stepping from sample `(px, py)`.
    pub fn edges_from(&self, px: i32, py: i32) -> [Edge; 3] {
        let (sx, sy) = (sample_x(px), sample_x(py));
        [0, 1, 2].map(|k| {
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            Edge {
                origin: self.edge_at(k, sx, sy),
                step_x: -(self.y[b] - self.y[a]) * ONE,
                step_y: (self.x[b] - self.x[a]) * ONE,
            }
        })
    }

    /// Whether the snapped corners span at most 7 pixels in x and in y: then the pixel box
    /// is at most 8 x 8 and every edge value at a pixel centre in it is below 2^24 in
    /// magnitude (edge vectors and offsets under 9 pixels of 256 steps each).
    #[inline(always)]
    pub fn is_small(&self) -> bool {
        span(&self.x) <= 7 * ONE && span(&self.y) <= 7 * ONE
    }

    /// Whether the snapped corners span at most 7 pixels in x and at most `NARROW_ROWS - 1`
    /// ([`NARROW_ROWS`]) in y: then the pixel box is at most 8 pixels wide and
    /// `NARROW_ROWS` tall, and every edge value at a pixel centre in it (or a sample of one)
    /// is below 2^27 in magnitude (a product of a corner difference under 8 pixels and an
    /// offset under 65, each of 256 steps, twice), so `i32` lanes hold it exactly.
    #[inline(always)]
    pub fn is_narrow(&self) -> bool {
        span(&self.x) <= 7 * ONE && span(&self.y) <= (NARROW_ROWS as i64 - 1) * ONE
    }

    /// Whether unbiased edge values `e` are inside under the fill rule.
    #[inline(always)]
    pub fn inside(&self, e: [i64; 3]) -> bool {
        e[0] >= self.min_edge[0] && e[1] >= self.min_edge[1] && e[2] >= self.min_edge[2]
    }

    /// Whether the centre of pixel `(px, py)` is covered under the fill rule.
    #[inline]
    pub fn covers(&self, px: i32, py: i32) -> bool {
        self.covers_point(sample_x(px), sample_x(py))
    }

    /// Whether fixed-point point `(fx, fy)` is covered under the fill rule.
    #[inline]
    pub fn covers_point(&self, fx: i64, fy: i64) -> bool {
        (0..3).all(|k| self.edge_at(k, fx, fy) + self.bias(k) >= 0)
    }

    /// How much edge `k`'s value changes from a pixel's centre to a sample at `offset`
    /// (fixed point, from the pixel's corner).
    #[inline(always)]
    pub fn sample_delta(&self, k: usize, offset: (i64, i64)) -> i64 {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        let (dx, dy) = (offset.0 - HALF, offset.1 - HALF);
        (self.x[b] - self.x[a]) * dy - (self.y[b] - self.y[a]) * dx
    }

    /// The depth plane, for the rasterizer (setup itself and shading do not need it).
    pub fn depth_plane(&self) -> DepthPlane {
        let inv_area = 1.0 / self.area as f64;
        DepthPlane {
            z0: self.z[0] as f64,
            dz1: (self.z[1] - self.z[0]) as f64 * inv_area,
            dz2: (self.z[2] - self.z[0]) as f64 * inv_area,
        }
    }

    /// Perspective-correct weights of the three corners at a pixel centre, from the
    /// (unbiased) edge values there ([`Setup::edge_at`]; exact integers, so neighbouring
    /// centres are found by stepping them). The centre need not be covered: derivatives
    /// evaluate neighbouring pixels, as helper invocations do. `None` where the triangle's
    /// plane does not reach that point in front of the eye. Beside them, the clip `w` of the
    /// triangle's plane there (from its linearly interpolated `1/w`).
    #[inline(always)]
    pub fn weights_and_w_from_edges(&self, e: [i64; 3]) -> Option<([f32; 3], f32)> {
        // Below 2^53 in magnitude (guard-band coordinates), so exact in f64.
        let l = e.map(|v| v as f64);
        let p = [
            l[0] * self.inv_w[0] as f64,
            l[1] * self.inv_w[1] as f64,
            l[2] * self.inv_w[2] as f64,
        ];
        let sum = p[0] + p[1] + p[2];
        if sum.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let inv = 1.0 / sum;
        // 1/w is l . inv_w / (l0 + l1 + l2), linear in the screen.
        let w = (l[0] + l[1] + l[2]) * inv;
        Some((
            [
                (p[0] * inv) as f32,
                (p[1] * inv) as f32,
                (p[2] * inv) as f32,
            ],
            w as f32,
        ))
    }
}

/// What [`eight::set_up`] decided for up to eight triangles, a bit per lane.
#[derive(Clone, Copy, Debug)]
pub struct Eight {
    /// The set-up triangles, valid in the lanes of `ok`.
    pub setups: [Setup; 8],
    /// Set up and kept.
    pub ok: u32,
    /// Set up and back-facing, where the draw culls those (not in `ok`, no setup written).
    pub back: u32,
    /// [`Reject::Degenerate`].
    pub degenerate: u32,
    /// [`Reject::NoSample`].
    pub no_sample: u32,
    /// Lanes not small enough for the lanes' `i32` arithmetic: left to [`Setup::with_samples`].
    pub scalar: u32,
}

/// What [`eight::set_up`] sets triangles up for: the target's size, its sample pattern and
/// the draw's face culling.
pub struct Rules<'a> {
    pub width: u32,
    pub height: u32,
    pub pattern: &'a SamplePattern,
    pub cull: Cull,
}

impl Default for Eight {
    fn default() -> Self {
        Eight {
            setups: [Setup::EMPTY; 8],
            ok: 0,
            back: 0,
            degenerate: 0,
            no_sample: 0,
            scalar: 0,
        }
    }
}

/// Triangle setup eight at a time in AVX2 lanes: exactly [`Setup::with_samples`]'s result
/// for every lane whose snapped corners span at most 127 pixels each way (nearly all of a
/// frame's triangles), the rest left to it. Set up one at a time, a triangle cost some 250
/// instructions, mostly the scalar `i64` work on six coordinates; in lanes the original
/// frame's setup+raster fell from 2.19 G to 1.97 G instructions at one sample (4.69 G to
/// 4.41 G at four).
#[cfg(target_arch = "x86_64")]
pub mod eight {
    use super::{Eight, Rules, Setup, ONE};
    use glam::Vec4;
    use std::arch::x86_64::*;

    /// The lanes' spans bound: 127 pixels. Every value below then fits `i32`: corner
    /// differences are under 2^15, so products of two under 2^30 and areas under 2^31; so
    /// are edge values at the samples of a one-pixel box, which lie within a pixel of the
    /// corners' box.
    const SMALL: i32 = 127 * ONE as i32;

    /// Sets up the triangles `tris` (vertex indices into `pos`, window positions inside the
    /// guard band, as [`Setup::new`] needs) in the lanes of `live` into `out` (only its
    /// lanes of `ok` are written), those that `cull` drops left out of `ok`.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    ///
    /// # Panics
    /// If an index of any lane, live or not, is out of `pos`.
    #[target_feature(enable = "avx2")]
    pub unsafe fn set_up(
        pos: &[Vec4],
        tris: &[[u32; 3]; 8],
        live: u32,
        rules: &Rules<'_>,
        out: &mut Eight,
    ) {
        let Rules {
            width,
            height,
            pattern,
            cull,
        } = *rules;
        let most = tris.as_flattened().iter().fold(0, |m, &i| m.max(i));
        assert!(
            (most as usize) < pos.len(),
            "vertex {most} of {}",
            pos.len()
        );
        // SAFETY: every index is in range (just checked).
        let [v0, v1, v2] = [0, 1, 2].map(|c| unsafe { corner(pos, tris, c) });
        let (x, y) = (
            [v0[0], v1[0], v2[0]].map(|v| snap(v)),
            [v0[1], v1[1], v2[1]].map(|v| snap(v)),
        );
        let (z, w) = ([v0[2], v1[2], v2[2]], [v0[3], v1[3], v2[3]]);
        let (sub, mul) = (_mm256_sub_epi32, _mm256_mullo_epi32);
        let lo = |v: [__m256i; 3]| _mm256_min_epi32(_mm256_min_epi32(v[0], v[1]), v[2]);
        let hi = |v: [__m256i; 3]| _mm256_max_epi32(_mm256_max_epi32(v[0], v[1]), v[2]);
        let splat = _mm256_set1_epi32;
        let mask = |v: __m256i| _mm256_movemask_ps(_mm256_castsi256_ps(v)) as u32;
        let (lo_x, hi_x, lo_y, hi_y) = (lo(x), hi(x), lo(y), hi(y));
        let large = mask(_mm256_or_si256(
            _mm256_cmpgt_epi32(sub(hi_x, lo_x), splat(SMALL)),
            _mm256_cmpgt_epi32(sub(hi_y, lo_y), splat(SMALL)),
        ));
        let area = sub(
            mul(sub(x[1], x[0]), sub(y[2], y[0])),
            mul(sub(y[1], y[0]), sub(x[2], x[0])),
        );
        let zero = _mm256_setzero_si256();
        let degenerate = mask(_mm256_cmpeq_epi32(area, zero));
        // Counter-clockwise: corners 1 and 2 swapped where the area is negative.
        let neg = _mm256_cmpgt_epi32(zero, area);
        let swap = |v: [__m256i; 3]| {
            [
                v[0],
                _mm256_blendv_epi8(v[1], v[2], neg),
                _mm256_blendv_epi8(v[2], v[1], neg),
            ]
        };
        let negf = _mm256_castsi256_ps(neg);
        let swapf = |v: [__m256; 3]| {
            [
                v[0],
                _mm256_blendv_ps(v[1], v[2], negf),
                _mm256_blendv_ps(v[2], v[1], negf),
            ]
        };
        let (x, y, z, w) = (swap(x), swap(y), swapf(z), swapf(w));
        let area = _mm256_abs_epi32(area);
        // Pixels with a sample in the box (`build`'s bounds; `>> 8` is its `div_euclid`).
        let (plo, phi) = (pattern.lo, pattern.hi);
        let shr = |v: __m256i| _mm256_srai_epi32::<{ super::SUBPIXEL_BITS as i32 }>(v);
        let min_x = _mm256_max_epi32(
            shr(_mm256_add_epi32(lo_x, splat(ONE as i32 - 1 - phi.0 as i32))),
            zero,
        );
        let min_y = _mm256_max_epi32(
            shr(_mm256_add_epi32(lo_y, splat(ONE as i32 - 1 - phi.1 as i32))),
            zero,
        );
        let max_x = _mm256_min_epi32(shr(sub(hi_x, splat(plo.0 as i32))), splat(width as i32 - 1));
        let max_y = _mm256_min_epi32(
            shr(sub(hi_y, splat(plo.1 as i32))),
            splat(height as i32 - 1),
        );
        let empty = mask(_mm256_or_si256(
            _mm256_cmpgt_epi32(min_x, max_x),
            _mm256_cmpgt_epi32(min_y, max_y),
        ));
        // Edge k runs from corner k + 1 to corner k + 2; the fill rule's bound is 0 for top
        // and left edges (`bias`), 1 otherwise.
        let edge = |k: usize| {
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            let (dx, dy) = (sub(x[b], x[a]), sub(y[b], y[a]));
            let top = _mm256_and_si256(_mm256_cmpeq_epi32(dy, zero), _mm256_cmpgt_epi32(dx, zero));
            let top_left = _mm256_or_si256(top, _mm256_cmpgt_epi32(zero, dy));
            (dx, dy, a, _mm256_add_epi32(splat(1), top_left))
        };
        let edges = [edge(0), edge(1), edge(2)];
        // A one-pixel box is kept only where one of its samples is covered.
        let one = mask(_mm256_and_si256(
            _mm256_cmpeq_epi32(min_x, max_x),
            _mm256_cmpeq_epi32(min_y, max_y),
        ));
        let mut uncovered = 0;
        let open = live & !(large | degenerate | empty);
        if one & open != 0 {
            let (px, py) = (_mm256_slli_epi32::<8>(min_x), _mm256_slli_epi32::<8>(min_y));
            let mut covered = zero;
            for &(ox, oy) in &pattern.offsets {
                let (sx, sy) = (
                    _mm256_add_epi32(px, splat(ox as i32)),
                    _mm256_add_epi32(py, splat(oy as i32)),
                );
                let mut out = zero;
                for &(dx, dy, a, m) in &edges {
                    let e = sub(mul(dx, sub(sy, y[a])), mul(dy, sub(sx, x[a])));
                    out = _mm256_or_si256(out, _mm256_cmpgt_epi32(m, e));
                }
                covered = _mm256_or_si256(covered, _mm256_andnot_si256(out, splat(-1)));
            }
            uncovered = one & !mask(covered);
        }
        let scalar = live & large;
        let degenerate = live & !large & degenerate;
        let no_sample = (live & !large & !degenerate & empty) | (open & uncovered);
        let negs = mask(neg);
        // Front-facing (`Setup::front_facing`) where corners were swapped.
        let back = if cull.drops(false) { !negs } else { 0 } & open & !uncovered;
        let ok = open & !uncovered & !back;
        (out.ok, out.back) = (ok, back);
        (out.degenerate, out.no_sample, out.scalar) = (degenerate, no_sample, scalar);
        if ok == 0 {
            return;
        }
        let ints = |v: __m256i| {
            let mut a = [0i32; 8];
            // SAFETY: a store of eight 32-bit lanes into an array of eight.
            unsafe { _mm256_storeu_si256(a.as_mut_ptr().cast(), v) };
            a
        };
        let floats = |v: __m256| {
            let mut a = [0f32; 8];
            // SAFETY: as above.
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), v) };
            a
        };
        let (x, y, me) = (x.map(ints), y.map(ints), edges.map(|e| ints(e.3)));
        let (z, w, area) = (z.map(floats), w.map(floats), ints(area));
        let bounds = [min_x, min_y, max_x, max_y].map(ints);
        let mut rest = ok;
        while rest != 0 {
            let k = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            out.setups[k] = Setup {
                x: [0, 1, 2].map(|c| x[c][k] as i64),
                y: [0, 1, 2].map(|c| y[c][k] as i64),
                z: [0, 1, 2].map(|c| z[c][k]),
                inv_w: [0, 1, 2].map(|c| w[c][k]),
                order: if negs >> k & 1 != 0 {
                    [0, 2, 1]
                } else {
                    [0, 1, 2]
                },
                area: area[k] as i64,
                min_edge: [0, 1, 2].map(|c| me[c][k] as i64),
                min_x: bounds[0][k],
                min_y: bounds[1][k],
                max_x: bounds[2][k],
                max_y: bounds[3][k],
            };
        }
    }

    /// Corner `c`'s window x, y, z and `1/w` of each lane's triangle (the positions loaded
    /// whole and transposed; the front end's coarse test reads them too).
    ///
    /// # Safety
    /// Every index of `tris` must address a position of `pos`.
    #[target_feature(enable = "avx2")]
    pub(in crate::pipeline) unsafe fn corner(
        pos: &[Vec4],
        tris: &[[u32; 3]; 8],
        c: usize,
    ) -> [__m256; 4] {
        // SAFETY: the index is in range (the caller's contract).
        let at = |k: usize| __m128::from(unsafe { *pos.get_unchecked(tris[k][c] as usize) });
        // Lanes k and k + 4 share a register: [v0 | v4], [v1 | v5], ...
        let a = [0, 1, 2, 3].map(|k| _mm256_set_m128(at(k + 4), at(k)));
        let (t0, t1) = (
            _mm256_unpacklo_ps(a[0], a[1]),
            _mm256_unpackhi_ps(a[0], a[1]),
        );
        let (t2, t3) = (
            _mm256_unpacklo_ps(a[2], a[3]),
            _mm256_unpackhi_ps(a[2], a[3]),
        );
        [
            _mm256_shuffle_ps::<0x44>(t0, t2),
            _mm256_shuffle_ps::<0xee>(t0, t2),
            _mm256_shuffle_ps::<0x44>(t1, t3),
            _mm256_shuffle_ps::<0xee>(t1, t3),
        ]
    }

    /// [`super::snap`] of eight coordinates (the same `f64` operations; the guard band keeps
    /// the results below 2^25 in magnitude).
    #[target_feature(enable = "avx2")]
    fn snap(v: __m256) -> __m256i {
        const OFFSET: f64 = (1u64 << 26) as f64;
        let half = |h: __m128| {
            let d = _mm256_add_pd(
                _mm256_mul_pd(_mm256_cvtps_pd(h), _mm256_set1_pd(ONE as f64)),
                _mm256_set1_pd(0.5 + OFFSET),
            );
            _mm256_cvttpd_epi32(d)
        };
        let t = _mm256_set_m128i(
            half(_mm256_extractf128_ps::<1>(v)),
            half(_mm256_castps256_ps128(v)),
        );
        _mm256_sub_epi32(t, _mm256_set1_epi32(OFFSET as i32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_setup_is_the_rasterizers_where_shading_reads_it() {
        // Random triangles of every size and winding: wherever rasterization sets one up
        // (any sample count), shading's lean setup has the same corners, depths, 1/w,
        // corner order and area.
        let mut rng = crate::geometry::rng::Rng::new(5);
        let mut kept = 0;
        for k in 0..40_000 {
            let size = if k % 5 == 0 { 60.0 } else { 3.0 };
            let (cx, cy) = (rng.uniform(-10.0, 74.0), rng.uniform(-10.0, 58.0));
            let win = [0; 3].map(|_| {
                Vec4::new(
                    cx + rng.uniform(-size, size),
                    cy + rng.uniform(-size, size),
                    rng.uniform(0.0, 1.0),
                    rng.uniform(0.01, 2.0),
                )
            });
            for count in [1, 4] {
                let pattern = SamplePattern::standard(count);
                let Ok(s) = Setup::with_samples(win, 64, 48, &pattern) else {
                    continue;
                };
                kept += 1;
                let i = Setup::for_interpolation(win).expect("a set-up triangle has an area");
                assert_eq!(
                    (i.x, i.y, i.z, i.inv_w, i.order, i.area),
                    (s.x, s.y, s.z, s.inv_w, s.order, s.area)
                );
            }
        }
        assert!(kept > 20_000, "{kept}");
        let flat = [Vec4::new(1.0, 1.0, 0.5, 1.0); 3];
        assert!(Setup::for_interpolation(flat).is_none());
    }
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_lanes_set_up_as_one_triangle_at_a_time() {
        // Random triangles (most under 3 pixels, on the 1/256 grid or at pixel centres so
        // that samples fall on edges, some degenerate, some large, either winding) in random
        // live lanes: each lane has `with_samples`'s result exactly, large ones left to it.
        if !crate::lane::has_avx2() {
            return;
        }
        let mut rng = crate::geometry::rng::Rng::new(11);
        let (w, h) = (40u32, 30u32);
        let mut seen = [0usize; 4];
        for round in 0..6000 {
            let count = [1, 2, 4, 8, 16][round % 5];
            let pattern = SamplePattern::standard(count);
            let mut pos = Vec::new();
            let mut tris = [[0u32; 3]; 8];
            for tri in tris.iter_mut() {
                let size = match rng.uniform(0.0, 10.0) as u32 {
                    0 => [12.0, 80.0, 200.0][rng.uniform(0.0, 3.0) as usize % 3],
                    1 => 0.0,
                    2..=4 => 0.5,
                    _ => 2.0,
                };
                let (cx, cy) = (
                    rng.uniform(-4.0, w as f32 + 4.0),
                    rng.uniform(-4.0, h as f32 + 4.0),
                );
                let grid = rng.uniform(0.0, 3.0) as u32;
                for c in tri.iter_mut() {
                    let mut v = |o: f32| {
                        let t = o + rng.uniform(-size, size);
                        match grid {
                            0 => (t * 256.0).round() / 256.0,
                            1 => t.floor() + 0.5,
                            _ => t,
                        }
                    };
                    let (x, y) = (v(cx), v(cy));
                    *c = pos.len() as u32;
                    pos.push(Vec4::new(
                        x,
                        y,
                        rng.uniform(0.0, 1.0),
                        rng.uniform(0.01, 2.0),
                    ));
                }
                if rng.uniform(0.0, 8.0) < 1.0 {
                    tri[2] = tri[1]; // degenerate
                }
            }
            let live = rng.uniform(0.0, 256.0) as u32 & 0xff;
            let mut e = Eight::default();
            let cull = [Cull::None, Cull::Back][round / 5 % 2];
            let rules = Rules {
                width: w,
                height: h,
                pattern: &pattern,
                cull,
            };
            // SAFETY: the CPU supports AVX2 (checked above).
            unsafe { eight::set_up(&pos, &tris, live, &rules, &mut e) };
            for (k, tri) in tris.iter().enumerate() {
                let bit = 1 << k;
                let bits =
                    [e.ok | e.back, e.degenerate, e.no_sample, e.scalar].map(|b| b & bit != 0);
                if live & bit == 0 {
                    assert_eq!(bits, [false; 4], "dead lane {k}");
                    assert_eq!(e.back & bit, 0);
                    continue;
                }
                assert_eq!(bits.iter().filter(|&&b| b).count(), 1, "lane {k}: {bits:?}");
                let win = tri.map(|i| pos[i as usize]);
                let want = Setup::with_samples(win, w, h, &pattern);
                let small = {
                    let (x, y) = (win.map(|p| snap(p.x)), win.map(|p| snap(p.y)));
                    span(&x) <= 127 * ONE && span(&y) <= 127 * ONE
                };
                if !small {
                    assert!(bits[3], "lane {k}: large, so left to the scalar setup");
                    seen[3] += 1;
                    continue;
                }
                match want {
                    Ok(s) => {
                        assert!(bits[0], "lane {k}: {win:?}");
                        assert_eq!(e.back & bit != 0, cull.drops(s.front_facing()), "lane {k}");
                        if e.ok & bit != 0 {
                            assert_eq!(e.setups[k], s, "lane {k}: {win:?}");
                        }
                        seen[0] += 1;
                    }
                    Err(Reject::Degenerate) => {
                        assert!(bits[1], "lane {k}: {win:?}");
                        seen[1] += 1;
                    }
                    Err(Reject::NoSample) => {
                        assert!(bits[2], "lane {k}: {win:?} with {count} samples");
                        seen[2] += 1;
                    }
                }
            }
        }
        assert!(seen.iter().all(|&n| n > 500), "{seen:?}");
    }
}
