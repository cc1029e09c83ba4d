//! Hash value noise of the GLSL shaders: `smoothNoise` (ocean.vert) and `fbm` (ocean.frag).
//!
//! Both blend a hash of the four integer lattice corners of `floor(p)` with weights
//! `f*f*(3-2f)`. The hash is either the shaders' `fract(sin(dot(p, k)) * 43758.5453)` ([`HashMode::Sin`],
//! whose value at large arguments depends on how a platform evaluates `sin`) or an integer
//! mixer that gives the same bits on every platform ([`HashMode::Integer`]).
//!
//! Because the hash only ever sees whole-number corners, [`Lattice`] can tabulate it once per
//! frame over the range a call site can reach; a table lookup returns exactly the value the
//! direct formula gives (the `table_matches_direct` test holds it to bit equality).

use crate::lane::Lane;
use crate::math::floor;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// Which corner hash the value noise uses (scene key `noise.hash`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HashMode {
    /// The GLSL formula `fract(sin(dot(p, k)) * m)`, evaluated in `f32` on this CPU.
    Sin,
    /// A 32-bit integer mixer of the corner coordinates: identical on every platform.
    Integer,
}

/// The two hashes of the GPU path: `k` and `m` of `fract(sin(dot(p, k)) * m)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HashKey {
    pub k: Vec2,
    pub m: f32,
    /// Distinguishes the two shaders' hashes in integer mode.
    pub salt: u32,
}

/// ocean.vert: `fract(sin(dot(p, vec2(12.9898, 78.233))) * 43758.5453)`.
pub const VERTEX_HASH: HashKey = HashKey {
    k: Vec2::new(12.9898, 78.233),
    m: 43758.547,
    salt: 0x68e3_1da4,
};

/// ocean.frag: `fract(sin(dot(p, vec2(127.1, 311.7))) * 43758.5453123)`.
pub const FRAGMENT_HASH: HashKey = HashKey {
    k: Vec2::new(127.1, 311.7),
    m: 43758.547,
    salt: 0xb529_7a4d,
};

/// GLSL `fract`: `x - floor(x)`.
#[inline(always)]
pub fn fract(x: f32) -> f32 {
    x - floor(x)
}

#[inline(always)]
fn floor2(p: Vec2) -> Vec2 {
    Vec2::new(floor(p.x), floor(p.y))
}

/// Hash of the integer corner `(ix, iy)` in `[0, 1)`.
#[inline]
pub fn corner_hash(mode: HashMode, key: HashKey, ix: i32, iy: i32) -> f32 {
    match mode {
        HashMode::Sin => {
            let d = ix as f32 * key.k.x + iy as f32 * key.k.y;
            fract(d.sin() * key.m)
        }
        HashMode::Integer => {
            // lowbias32 (Chris Wellons' hash-prospector), applied to a mix of both axes.
            let mut h = (ix as u32)
                .wrapping_mul(0x8da6_b343)
                .wrapping_add((iy as u32).wrapping_mul(0xd816_3841))
                ^ key.salt;
            h ^= h >> 16;
            h = h.wrapping_mul(0x7feb_352d);
            h ^= h >> 15;
            h = h.wrapping_mul(0x846c_a68b);
            h ^= h >> 16;
            (h >> 8) as f32 * (1.0 / 16_777_216.0)
        }
    }
}

#[inline(always)]
fn blend(a: f32, b: f32, c: f32, d: f32, f: Vec2) -> f32 {
    // The y blend first, then x: the same bilinear value as the GLSL's x-then-y `mix`es up to
    // rounding, and the order that lets [`LatticeRow`] share the y blend along a row.
    let uy = smooth(f.y);
    lerp(lerp(a, c, uy), lerp(b, d, uy), smooth(f.x))
}

/// The blend weight `f*f*(3-2f)`.
#[inline(always)]
fn smooth<L: Lane>(f: L) -> L {
    f * f * (L::splat(3.0) - L::splat(2.0) * f)
}

#[inline(always)]
fn lerp<L: Lane>(a: L, b: L, t: L) -> L {
    a + (b - a) * t
}

/// Value noise at `p` from the hash directly (no table): GLSL `noise(p)` / `smoothNoise(p)`.
pub fn value_noise(mode: HashMode, key: HashKey, p: Vec2) -> f32 {
    let i = floor2(p);
    let f = p - i;
    let (ix, iy) = (i.x as i32, i.y as i32);
    blend(
        corner_hash(mode, key, ix, iy),
        corner_hash(mode, key, ix + 1, iy),
        corner_hash(mode, key, ix, iy + 1),
        corner_hash(mode, key, ix + 1, iy + 1),
        f,
    )
}

/// ocean.frag `fbm(p)`: 4 octaves, amplitude 0.5 halving, frequency doubling.
pub fn fbm(mode: HashMode, key: HashKey, mut p: Vec2) -> f32 {
    let mut sum = 0.0;
    let mut amp = 0.5;
    for _ in 0..4 {
        sum += amp * value_noise(mode, key, p);
        p *= 2.0;
        amp *= 0.5;
    }
    sum
}

/// [`fbm`] at each point of a run (neighbouring pixels, in order), into `out`: bit-identical
/// to calling it per point, but an octave whose lattice cell is the previous point's reuses
/// that cell's four corner hashes (with the `sin` hash each is a `sin` of a large argument,
/// most of the cost, and neighbouring pixels mostly share the coarse octaves' cells).
pub fn fbm_run(mode: HashMode, key: HashKey, points: &[Vec2], out: &mut [f32]) {
    let mut last: [Option<(i32, i32, [f32; 4])>; 4] = [None; 4];
    for (&p0, o) in points.iter().zip(out.iter_mut()) {
        let (mut p, mut sum, mut amp) = (p0, 0.0, 0.5);
        for cell in &mut last {
            let i = floor2(p);
            let f = p - i;
            let (ix, iy) = (i.x as i32, i.y as i32);
            let corners = match *cell {
                Some((jx, jy, c)) if (jx, jy) == (ix, iy) => c,
                _ => {
                    let h = |x, y| corner_hash(mode, key, x, y);
                    let c = [h(ix, iy), h(ix + 1, iy), h(ix, iy + 1), h(ix + 1, iy + 1)];
                    *cell = Some((ix, iy, c));
                    c
                }
            };
            let [a, b, c, d] = corners;
            sum += amp * blend(a, b, c, d, f);
            p *= 2.0;
            amp *= 0.5;
        }
        *o = sum;
    }
}

/// The corner hash tabulated over a rectangle of lattice points.
///
/// Points outside the rectangle fall back to the direct hash, so a lookup is always right;
/// the table only makes it cheap.
#[derive(Clone, Debug)]
pub struct Lattice {
    mode: HashMode,
    key: HashKey,
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
    values: Vec<f32>,
}

/// Tables larger than this many corners are not built (lookups then hash directly).
const MAX_TABLE: i64 = 1 << 22;

impl Lattice {
    /// A table covering every corner that `value_noise` can touch for `p` in `[lo, hi]`.
    pub fn covering(mode: HashMode, key: HashKey, lo: Vec2, hi: Vec2) -> Self {
        let finite = lo.is_finite() && hi.is_finite();
        let (x0, y0) = (lo.x.floor() as i32, lo.y.floor() as i32);
        let (x1, y1) = (hi.x.floor() as i32 + 1, hi.y.floor() as i32 + 1);
        let (w, h) = ((x1 - x0 + 1).max(0), (y1 - y0 + 1).max(0));
        if !finite || w as i64 * h as i64 > MAX_TABLE {
            return Self {
                mode,
                key,
                x0: 0,
                y0: 0,
                w: 0,
                h: 0,
                values: Vec::new(),
            };
        }
        let mut values = Vec::with_capacity((w * h) as usize);
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                values.push(corner_hash(mode, key, x, y));
            }
        }
        Self {
            mode,
            key,
            x0,
            y0,
            w,
            h,
            values,
        }
    }

    #[inline(always)]
    fn corner(&self, ix: i32, iy: i32) -> f32 {
        let (dx, dy) = (ix.wrapping_sub(self.x0), iy.wrapping_sub(self.y0));
        if (dx as u32) < self.w as u32 && (dy as u32) < self.h as u32 {
            self.values[(dy * self.w + dx) as usize]
        } else {
            self.outside(ix, iy)
        }
    }

    /// Corners outside the table (rare: only when a call site leaves its precomputed range).
    #[cold]
    #[inline(never)]
    fn outside(&self, ix: i32, iy: i32) -> f32 {
        corner_hash(self.mode, self.key, ix, iy)
    }

    /// Prepares `row` for lookups at `y`: the y blend of every tabulated column, done once
    /// (the buffers are reused from row to row).
    pub fn row(&self, y: f32, row: &mut LatticeRow) {
        let fy = floor(y);
        let iy = fy as i32;
        let uy = smooth(y - fy);
        row.iy = iy;
        row.uy = uy;
        row.x0 = self.x0;
        row.values.clear();
        for ix in self.x0..self.x0 + self.w {
            row.values
                .push(lerp(self.corner(ix, iy), self.corner(ix, iy + 1), uy));
        }
    }

    /// Value noise at `p`, bit-identical to [`value_noise`] with the same mode and key.
    #[inline(always)]
    pub fn noise(&self, p: Vec2) -> f32 {
        let i = floor2(p);
        let f = p - i;
        let (ix, iy) = (i.x as i32, i.y as i32);
        blend(
            self.corner(ix, iy),
            self.corner(ix + 1, iy),
            self.corner(ix, iy + 1),
            self.corner(ix + 1, iy + 1),
            f,
        )
    }

    /// [`Lattice::noise`] at `(x, y)` for every lane of `y` with one `x` (ocean.vert's phase
    /// noise): the four corners splatted when every lane lies in one lattice row, else
    /// gathered lane by lane, and blended in lanes; bit-identical to the scalar lookup.
    #[inline(always)]
    pub fn column_lanes<L: Lane>(&self, x: f32, y: L) -> L {
        let fx = floor(x);
        let ix = fx as i32;
        let ux = smooth(x - fx);
        let fy = y.floor();
        let f = fy.to_array();
        let uy = smooth(y - fy);
        let lo = f.as_ref()[0];
        if fy.all_in(L::splat(lo), L::splat(lo)) {
            // One lattice row for every lane (the phase noise's y is in [0, 1]): four
            // corners, splatted.
            let iy = lo as i32;
            let [a, b, c, d] = [(ix, iy), (ix + 1, iy), (ix, iy + 1), (ix + 1, iy + 1)]
                .map(|(i, j)| L::splat(self.corner(i, j)));
            return lerp(lerp(a, c, uy), lerp(b, d, uy), L::splat(ux));
        }
        let mut col = [
            L::Array::default(),
            L::Array::default(),
            L::Array::default(),
            L::Array::default(),
        ];
        for k in 0..L::LANES {
            let iy = f.as_ref()[k] as i32;
            col[0].as_mut()[k] = self.corner(ix, iy);
            col[1].as_mut()[k] = self.corner(ix + 1, iy);
            col[2].as_mut()[k] = self.corner(ix, iy + 1);
            col[3].as_mut()[k] = self.corner(ix + 1, iy + 1);
        }
        let [a, b, c, d] = col.map(L::from_array);
        lerp(lerp(a, c, uy), lerp(b, d, uy), L::splat(ux))
    }
}

/// [`Lattice::column_lanes`] at one `x` for lanes of `y` that all lie in one lattice row:
/// its four corners and the x blend, looked up once ([`Lattice::column`]). ocean.vert's
/// phase noise asks this of every wave at every vertex, with `y` in `[0, 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatticeColumn {
    corners: [f32; 4],
    ux: f32,
}

impl Lattice {
    /// The corners of the cell column at `x` in lattice row `row` (a whole number).
    pub fn column(&self, x: f32, row: f32) -> LatticeColumn {
        let fx = floor(x);
        let (ix, iy) = (fx as i32, row as i32);
        LatticeColumn {
            corners: [
                self.corner(ix, iy),
                self.corner(ix + 1, iy),
                self.corner(ix, iy + 1),
                self.corner(ix + 1, iy + 1),
            ],
            ux: smooth(x - fx),
        }
    }
}

impl LatticeColumn {
    /// [`Lattice::column_lanes`]`(x, y)` where every lane of `floor(y)` is the row the
    /// column was made for (the caller checks, [`row_blend`]) and `uy = smooth(y -
    /// floor(y))`: the same operations on the same values.
    #[inline(always)]
    pub fn blend<L: Lane>(&self, uy: L) -> L {
        let [a, b, c, d] = self.corners.map(L::splat);
        lerp(lerp(a, c, uy), lerp(b, d, uy), L::splat(self.ux))
    }
}

/// For lanes of `y`: `floor(y)` and the y blend weight `smooth(y - floor(y))` that
/// [`Lattice::column_lanes`] starts from, and whether every lane's floor is `row`.
#[inline(always)]
pub fn row_blend<L: Lane>(y: L, row: f32) -> (bool, L) {
    let fy = y.floor();
    (fy.all_in(L::splat(row), L::splat(row)), smooth(y - fy))
}

/// One row (constant y) of a [`Lattice`] with the y blend of each column done, so that a
/// lookup costs one `floor`, two loads and one blend. Bit-identical to [`Lattice::noise`].
#[derive(Clone, Debug, Default)]
pub struct LatticeRow {
    x0: i32,
    iy: i32,
    uy: f32,
    values: Vec<f32>,
}

impl LatticeRow {
    /// Value noise at `(x, y)` for the `y` this row was prepared for.
    #[inline(always)]
    pub fn noise(&self, lattice: &Lattice, x: f32) -> f32 {
        self.noise_lanes(lattice, x)
    }

    /// [`LatticeRow::noise`] for every lane of `x` (the same operations lane by lane).
    #[inline(always)]
    pub fn noise_lanes<L: Lane>(&self, lattice: &Lattice, x: L) -> L {
        let fx = x.floor();
        let f = fx.to_array();
        let lo = f.as_ref()[0];
        let i = (lo as i32).wrapping_sub(self.x0) as u32 as usize;
        // All in one cell (most lane groups at the low-frequency sites, whose cells span
        // 100 to 300 vertices): its two columns, splatted, and no pick.
        if fx.all_in(L::splat(lo), L::splat(lo)) {
            if let Some(&[v0, v1]) = self.values.get(i..i.wrapping_add(2)) {
                return lerp(L::splat(v0), L::splat(v1), smooth(x - fx));
            }
        }
        // Neighbouring vertices of a row fall in at most three lattice cells: then four
        // tabulated columns, splatted and selected lane by lane, replace the per-lane loads.
        if fx.all_in(L::splat(lo), L::splat(lo + 2.0)) {
            if let Some(&[v0, v1, v2, v3]) = self.values.get(i..i.wrapping_add(4)) {
                let d = fx - L::splat(lo);
                let (one, two) = (L::splat(1.0), L::splat(2.0));
                let pick = |p: f32, q: f32, r: f32| {
                    d.ge_select(two, L::splat(r), d.ge_select(one, L::splat(q), L::splat(p)))
                };
                return lerp(pick(v0, v1, v2), pick(v1, v2, v3), smooth(x - fx));
            }
        }
        // The gathers as a loop in this function, not a closure through Lane::map2: that
        // closure was not inlined (a call per lane).
        let mut a = L::Array::default();
        let mut b = L::Array::default();
        for k in 0..L::LANES {
            let ix = f.as_ref()[k] as i32;
            let i = ix.wrapping_sub(self.x0) as u32 as usize;
            (a.as_mut()[k], b.as_mut()[k]) = match self.values.get(i..i.wrapping_add(2)) {
                Some(&[a, b]) => (a, b),
                _ => self.outside(lattice, ix),
            };
        }
        lerp(L::from_array(a), L::from_array(b), smooth(x - fx))
    }

    #[cold]
    #[inline(never)]
    fn outside(&self, lattice: &Lattice, ix: i32) -> (f32, f32) {
        let col = |ix| {
            lerp(
                lattice.corner(ix, self.iy),
                lattice.corner(ix, self.iy + 1),
                self.uy,
            )
        };
        (col(ix), col(ix + 1))
    }
}
