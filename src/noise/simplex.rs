//! `ofNoise`: Stefan Gustavson's simplex noise (SimplexNoise1234) in 1D, 2D and 3D with Ken
//! Perlin's reference permutation, as openFrameworks ships it (SCENE.md, "Noise functions").
//!
//! Raw noise is scaled by 0.25 (1D), 40 (2D) and 32 (3D), then mapped to `[0, 1]` as
//! `0.5 + 0.5 * n`. Lattice indices wrap with `& 255`. All arithmetic is `f32`, as in the C++.

use crate::lane::Lane;

/// Ken Perlin's reference permutation ("Improved Noise", 2002), doubled so that
/// `PERM[i + PERM[j]]` never needs a second wrap.
static PERM: [u8; 512] = {
    const P: [u8; 256] = [
        151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30,
        69, 142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94,
        252, 219, 203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171,
        168, 68, 175, 74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122, 60,
        211, 133, 230, 220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1,
        216, 80, 73, 209, 76, 132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86,
        164, 100, 109, 198, 173, 186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118,
        126, 255, 82, 85, 212, 207, 206, 59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170,
        213, 119, 248, 152, 2, 44, 154, 163, 70, 221, 153, 101, 155, 167, 43, 172, 9, 129, 22, 39,
        253, 19, 98, 108, 110, 79, 113, 224, 232, 178, 185, 112, 104, 218, 246, 97, 228, 251, 34,
        242, 193, 238, 210, 144, 12, 191, 179, 162, 241, 81, 51, 145, 235, 249, 14, 239, 107, 49,
        192, 214, 31, 181, 199, 106, 157, 184, 84, 204, 176, 115, 121, 50, 45, 127, 4, 150, 254,
        138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141, 128, 195, 78, 66, 215, 61, 156, 180,
    ];
    let mut out = [0u8; 512];
    let mut i = 0;
    while i < 512 {
        out[i] = P[i & 255];
        i += 1;
    }
    out
};

#[inline(always)]
fn perm(i: i32) -> i32 {
    PERM[(i & 511) as usize] as i32
}

#[inline(always)]
fn fast_floor(x: f32) -> i32 {
    let i = x as i32;
    if x < i as f32 {
        i - 1
    } else {
        i
    }
}

#[inline(always)]
fn grad1(hash: i32, x: f32) -> f32 {
    let h = hash & 15;
    let g = 1.0 + (h & 7) as f32;
    if h & 8 != 0 {
        -g * x
    } else {
        g * x
    }
}

/// SimplexNoise1234's `grad2`, the oracle for [`GRAD2`].
#[cfg(test)]
fn grad2(hash: i32, x: f32, y: f32) -> f32 {
    let h = hash & 7;
    let (u, v) = if h < 4 { (x, y) } else { (y, x) };
    let u = if h & 1 != 0 { -u } else { u };
    let v = if h & 2 != 0 { -2.0 * v } else { 2.0 * v };
    u + v
}

/// SimplexNoise1234's `grad3`, the oracle for [`GRAD3`].
#[cfg(test)]
fn grad3(hash: i32, x: f32, y: f32, z: f32) -> f32 {
    let h = hash & 15;
    let u = if h < 8 { x } else { y };
    let v = if h < 4 {
        y
    } else if h == 12 || h == 14 {
        x
    } else {
        z
    };
    (if h & 1 != 0 { -u } else { u }) + (if h & 2 != 0 { -v } else { v })
}

/// Raw 1D simplex noise, roughly in `[-1, 1]`.
pub fn simplex1(x: f32) -> f32 {
    let i0 = fast_floor(x);
    let x0 = x - i0 as f32;
    let x1 = x0 - 1.0;
    let mut t0 = 1.0 - x0 * x0;
    t0 *= t0;
    let n0 = t0 * t0 * grad1(perm(i0 & 255), x0);
    let mut t1 = 1.0 - x1 * x1;
    t1 *= t1;
    let n1 = t1 * t1 * grad1(perm((i0 + 1) & 255), x1);
    0.25 * (n0 + n1)
}

/// `grad2` as gradient vectors: hash `h & 7` gives `(±1, ±2)` or `(±2, ±1)`, so that
/// `grad2(h, x, y) == g.0 * x + g.1 * y` exactly.
const GRAD2: [(f32, f32); 8] = {
    let mut g = [(0.0, 0.0); 8];
    let mut h = 0;
    while h < 8 {
        let su = if h & 1 != 0 { -1.0 } else { 1.0 };
        let sv = if h & 2 != 0 { -2.0 } else { 2.0 };
        g[h] = if h < 4 { (su, sv) } else { (sv, su) };
        h += 1;
    }
    g
};

/// `grad3` as gradient vectors (two of the three components are ±1, one is 0).
const GRAD3: [(f32, f32, f32); 16] = {
    let mut g = [(0.0, 0.0, 0.0); 16];
    let mut h = 0;
    while h < 16 {
        let su = if h & 1 != 0 { -1.0 } else { 1.0 };
        let sv = if h & 2 != 0 { -1.0 } else { 1.0 };
        // u is x for h < 8, else y; v is y for h < 4, x for h = 12 or 14, else z.
        let (mut gx, mut gy, mut gz) = (0.0, 0.0, 0.0);
        if h < 8 {
            gx = su;
        } else {
            gy = su;
        }
        if h < 4 {
            gy = sv;
        } else if h == 12 || h == 14 {
            gx = sv;
        } else {
            gz = sv;
        }
        g[h] = (gx, gy, gz);
        h += 1;
    }
    g
};

/// [`GRAD3`]'s x, y and z components as tables, for [`Lane::lookup16`].
const GRAD3_COMPONENTS: [[f32; 16]; 3] = {
    let mut t = [[0.0; 16]; 3];
    let mut h = 0;
    while h < 16 {
        t[0][h] = GRAD3[h].0;
        t[1][h] = GRAD3[h].1;
        t[2][h] = GRAD3[h].2;
        h += 1;
    }
    t
};

/// Raw 2D simplex noise, roughly in `[-1, 1]`.
pub fn simplex2(x: f32, y: f32) -> f32 {
    simplex2_lanes(x, y)
}

/// [`simplex2`] lane by lane: float work in lanes, permutation lookups per lane.
#[inline(always)]
pub fn simplex2_lanes<L: Lane>(x: L, y: L) -> L {
    const F2: f32 = 0.366_025_4; // 0.5 * (sqrt(3) - 1)
    const G2: f32 = 0.211_324_87; // (3 - sqrt(3)) / 6
    let c = L::splat;
    let s = (x + y) * c(F2);
    let i = (x + s).floor();
    let j = (y + s).floor();
    let t = (i + j) * c(G2);
    let x0 = x - (i - t);
    let y0 = y - (j - t);
    let i1 = x0.gt_select(y0, c(1.0), c(0.0));
    let j1 = c(1.0) - i1;
    let x1 = x0 - i1 + c(G2);
    let y1 = y0 - j1 + c(G2);
    let x2 = x0 - c(1.0) + c(2.0 * G2);
    let y2 = y0 - c(1.0) + c(2.0 * G2);
    let zero = c(0.0).to_array();
    let mut gx = [zero; 3];
    let mut gy = [zero; 3];
    let (ia, ja, i1a) = (i.to_i32_array(), j.to_i32_array(), i1.to_i32_array());
    let (i0, j0) = (ia.as_ref()[0], ja.as_ref()[0]);
    // (One lane hashes its three corners directly: the shared cell would cost it a fourth.)
    let only = |v: i32| L::splat(v as f32);
    if L::LANES > 1 && i.all_in(only(i0), only(i0)) && j.all_in(only(j0), only(j0)) {
        // Neighbouring vertices mostly share one skewed cell: its four corners hashed once,
        // the middle corner picked lane by lane (the same gradients as below).
        let [g0, g10, g01, g2] = cell_gradients(i0, j0);
        let gx1 = i1.gt_select(c(0.5), c(g10.0), c(g01.0));
        let gy1 = i1.gt_select(c(0.5), c(g10.1), c(g01.1));
        let n0 = corner(c(0.5) - x0 * x0 - y0 * y0, c(g0.0), c(g0.1), x0, y0);
        let n1 = corner(c(0.5) - x1 * x1 - y1 * y1, gx1, gy1, x1, y1);
        let n2 = corner(c(0.5) - x2 * x2 - y2 * y2, c(g2.0), c(g2.1), x2, y2);
        return c(40.0) * (n0 + n1 + n2);
    }
    if L::LANES > 1 {
        // Or two cells, the first lane's and the last's (a row's vertices crossing a cell
        // edge): both cells' corners hashed once, each lane picking its cell's. `da` and
        // `db` are 0 exactly in lanes of the first and last cell (NaN lanes fail the test).
        let (il, jl) = (ia.as_ref()[L::LANES - 1], ja.as_ref()[L::LANES - 1]);
        let da = (i - only(i0)).abs() + (j - only(j0)).abs();
        let db = (i - only(il)).abs() + (j - only(jl)).abs();
        if (da * db).all_in(c(0.0), c(0.0)) {
            let (a, b) = (cell_gradients(i0, j0), cell_gradients(il, jl));
            // (A function per corner, not a closure through `map`: see `corner`.)
            let (g0, g10) = (pick(da, a[0], b[0]), pick(da, a[1], b[1]));
            let (g01, g2) = (pick(da, a[2], b[2]), pick(da, a[3], b[3]));
            let gx1 = i1.gt_select(c(0.5), g10.0, g01.0);
            let gy1 = i1.gt_select(c(0.5), g10.1, g01.1);
            let n0 = corner(c(0.5) - x0 * x0 - y0 * y0, g0.0, g0.1, x0, y0);
            let n1 = corner(c(0.5) - x1 * x1 - y1 * y1, gx1, gy1, x1, y1);
            let n2 = corner(c(0.5) - x2 * x2 - y2 * y2, g2.0, g2.1, x2, y2);
            return c(40.0) * (n0 + n1 + n2);
        }
    }
    for k in 0..L::LANES {
        let ii = ia.as_ref()[k] & 255;
        let jj = ja.as_ref()[k] & 255;
        let o = i1a.as_ref()[k];
        let h = [
            perm(ii + perm(jj)),
            perm(ii + o + perm(jj + 1 - o)),
            perm(ii + 1 + perm(jj + 1)),
        ];
        for (c, &h) in h.iter().enumerate() {
            let g = GRAD2[(h & 7) as usize];
            gx[c].as_mut()[k] = g.0;
            gy[c].as_mut()[k] = g.1;
        }
    }
    let a = |k: usize| (L::from_array(gx[k]), L::from_array(gy[k]));
    let ((gx0, gy0), (gx1, gy1), (gx2, gy2)) = (a(0), a(1), a(2));
    let n0 = corner(c(0.5) - x0 * x0 - y0 * y0, gx0, gy0, x0, y0);
    let n1 = corner(c(0.5) - x1 * x1 - y1 * y1, gx1, gy1, x1, y1);
    let n2 = corner(c(0.5) - x2 * x2 - y2 * y2, gx2, gy2, x2, y2);
    c(40.0) * (n0 + n1 + n2)
}

/// The gradients of skewed cell `(i, j)`'s corners `(0, 0)`, `(1, 0)`, `(0, 1)`, `(1, 1)`
/// (lattice indices wrapped as [`simplex2_lanes`] wraps them).
#[inline(always)]
fn cell_gradients(i: i32, j: i32) -> [(f32, f32); 4] {
    let (ii, jj) = (i & 255, j & 255);
    let g = |h: i32| GRAD2[(h & 7) as usize];
    [
        g(perm(ii + perm(jj))),
        g(perm(ii + 1 + perm(jj))),
        g(perm(ii + perm(jj + 1))),
        g(perm(ii + 1 + perm(jj + 1))),
    ]
}

/// Lane by lane gradient `a` where `da` is 0 (the first cell), `b` elsewhere.
#[inline(always)]
fn pick<L: Lane>(da: L, a: (f32, f32), b: (f32, f32)) -> (L, L) {
    let c = L::splat;
    (
        da.gt_select(c(0.5), c(b.0), c(a.0)),
        da.gt_select(c(0.5), c(b.1), c(a.1)),
    )
}

/// The hashes of the eight corners of the cube at lattice cell `(i, j, k)`, corner
/// `(di, dj, dk)` at `di | dj << 1 | dk << 2`: the hash [`simplex3_lanes`] takes for that
/// corner of a lane in the cell.
#[inline(always)]
fn cube_of((i, j, k): (i32, i32, i32)) -> [i32; 8] {
    let (ii, jj, kk) = (i & 255, j & 255, k & 255);
    let mut out = [0; 8];
    for (b, h) in out.iter_mut().enumerate() {
        let (di, dj, dk) = ((b & 1) as i32, (b >> 1 & 1) as i32, (b >> 2) as i32);
        *h = perm(ii + di + perm(jj + dj + perm(kk + dk)));
    }
    out
}

/// [`simplex3_lanes`]' four corner hashes per lane where the lanes lie in at most three
/// cells, the first lane's, the last lane's and one more (a row's neighbouring vertices
/// mostly do: the 3D chop noise's cells span about ten of them): each cube hashed once and
/// each lane's corners picked in lanes from the table of them, by cell and offsets (`o`, the
/// corners' 0/1 offsets). `None` for one lane, more cells or NaN lanes, which hash lane by
/// lane.
#[inline(always)]
fn few_cubes<L: Lane>(
    (i, j, k): (L, L, L),
    (ia, ja, ka): (&L::IArray, &L::IArray, &L::IArray),
    o: &[L; 6],
) -> Option<[L::IArray; 4]> {
    let c = L::splat;
    let last = L::LANES - 1;
    if last == 0 {
        return None;
    }
    let cell = |l: usize| (ia.as_ref()[l], ja.as_ref()[l], ka.as_ref()[l]);
    // 0 exactly in the lanes of cell `(a, b, d)`, a whole number elsewhere.
    #[inline(always)]
    fn off<L: Lane>((i, j, k): (L, L, L), (a, b, d): (i32, i32, i32)) -> L {
        let c = L::splat;
        (i - c(a as f32)).abs() + (j - c(b as f32)).abs() + (k - c(d as f32)).abs()
    }
    let (first, end) = (cell(0), cell(last));
    let (da, db) = (off((i, j, k), first), off((i, j, k), end));
    let both = da * db;
    // The third cell: the first lane's in neither (a NaN lane's: it fails the test).
    let rest = both.to_array();
    let mid = match rest.as_ref().iter().position(|&v| v != 0.0) {
        None => None,
        Some(l) => {
            let m = cell(l);
            if !(both * off((i, j, k), m)).all_in(c(0.0), c(0.0)) {
                return None;
            }
            Some(m)
        }
    };
    // The cubes' hashes, as floats (whole numbers below 256, exact) for `lookup16`: a lane's
    // entry is its cell's eight (first, last, third) plus `di | dj << 1 | dk << 2`.
    let mut table = [0.0f32; 32];
    let cubes = [Some(first), Some(end), mid];
    for (eight, cube) in table.chunks_exact_mut(8).zip(cubes) {
        if let Some(cube) = cube {
            for (t, h) in eight.iter_mut().zip(cube_of(cube)) {
                *t = h as f32;
            }
        }
    }
    let (lo, hi) = table.split_at(16);
    let (lo, hi): (&[f32; 16], &[f32; 16]) = (lo.try_into().unwrap(), hi.try_into().unwrap());
    // (A function, not a closure: see `corner`.)
    #[inline(always)]
    fn at<L: Lane>(lo: &[f32; 16], hi: Option<&[f32; 16]>, entry: L) -> L::IArray {
        let idx = entry.to_i32_array();
        let h = L::lookup16(lo, &idx);
        let h = match hi {
            Some(hi) => entry.ge_select(L::splat(16.0), L::lookup16(hi, &idx), h),
            None => h,
        };
        h.to_i32_array()
    }
    let hi = mid.map(|_| hi);
    let base = da.gt_select(c(0.5), db.gt_select(c(0.5), c(16.0), c(8.0)), c(0.0));
    Some([
        at(lo, hi, base),
        at(lo, hi, base + o[0] + c(2.0) * o[1] + c(4.0) * o[2]),
        at(lo, hi, base + o[3] + c(2.0) * o[4] + c(4.0) * o[5]),
        at(lo, hi, base + c(7.0)),
    ])
}

/// One corner's contribution to 2D simplex noise. A function, not a closure: closures called
/// three times are not inlined, and kernels compiled for AVX2 need every lane operation
/// inlined (see lane::simd_kernel!).
#[inline(always)]
fn corner<L: Lane>(t: L, gx: L, gy: L, x: L, y: L) -> L {
    let t2 = t * t;
    let v = t2 * t2 * (gx * x + gy * y);
    t.ge_select(L::splat(0.0), v, L::splat(0.0))
}

/// Raw 3D simplex noise, roughly in `[-1, 1]`.
pub fn simplex3(x: f32, y: f32, z: f32) -> f32 {
    simplex3_lanes(x, y, z)
}

/// [`simplex3`] lane by lane: float work in lanes, the simplex ordering and permutation
/// lookups per lane.
#[inline(always)]
pub fn simplex3_lanes<L: Lane>(x: L, y: L, z: L) -> L {
    const F3: f32 = 0.333_333_34;
    const G3: f32 = 0.166_666_67;
    let c = L::splat;
    let s = (x + y + z) * c(F3);
    let i = (x + s).floor();
    let j = (y + s).floor();
    let k = (z + s).floor();
    let t = (i + j + k) * c(G3);
    let x0 = x - (i - t);
    let y0 = y - (j - t);
    let z0 = z - (k - t);
    let (ia, ja, ka) = (i.to_i32_array(), j.to_i32_array(), k.to_i32_array());
    // The second and third corners' offsets, from SimplexNoise1234's ordering of x0, y0, z0,
    // as 0/1 lanes without branches (the six orderings of the reference's if-chain; a NaN
    // lane may pick others, but every corner of a NaN lane contributes 0 either way).
    let (one, nil) = (c(1.0), c(0.0));
    let xy = x0.ge_select(y0, one, nil);
    let yz = y0.ge_select(z0, one, nil);
    let xz = x0.ge_select(z0, one, nil);
    let o = [
        xy * xz,
        (one - xy) * yz,
        (one - xz) * (one - yz),
        xy.max(xz),
        (one - xy).max(yz),
        one - xz * yz,
    ];
    // Per lane, the four corners' hashes.
    let hash = match few_cubes::<L>((i, j, k), (&ia, &ja, &ka), &o) {
        Some(hash) => hash,
        None => {
            // Not `o.map(..)`: the closure handed to it was compiled as a function of its own,
            // without AVX2, so the conversion's intrinsics stayed calls (tests/simd.rs checks).
            let off = [
                o[0].to_i32_array(),
                o[1].to_i32_array(),
                o[2].to_i32_array(),
                o[3].to_i32_array(),
                o[4].to_i32_array(),
                o[5].to_i32_array(),
            ];
            // Otherwise lane by lane. With several lanes, the eight corners of a lane's cube
            // are hashed once per run of lanes in that cell, and each lane picks its four; one
            // lane hashes its four directly (a cube would cost it eight).
            let mut cell = (ia.as_ref()[0], ja.as_ref()[0], ka.as_ref()[0]);
            let mut cube = if L::LANES > 1 { cube_of(cell) } else { [0; 8] };
            let mut hash = [L::IArray::default(); 4];
            for l in 0..L::LANES {
                let [i1, j1, k1, i2, j2, k2] = off.map(|v| v.as_ref()[l]);
                let h = if L::LANES > 1 {
                    let here = (ia.as_ref()[l], ja.as_ref()[l], ka.as_ref()[l]);
                    if here != cell {
                        cell = here;
                        cube = cube_of(cell);
                    }
                    // The offsets are 0 or 1 (selects of 1.0 and 0.0, even for NaN lanes).
                    let at = |i: i32, j: i32, k: i32| cube[((i | j << 1 | k << 2) & 7) as usize];
                    [at(0, 0, 0), at(i1, j1, k1), at(i2, j2, k2), at(1, 1, 1)]
                } else {
                    let ii = ia.as_ref()[l] & 255;
                    let jj = ja.as_ref()[l] & 255;
                    let kk = ka.as_ref()[l] & 255;
                    [
                        perm(ii + perm(jj + perm(kk))),
                        perm(ii + i1 + perm(jj + j1 + perm(kk + k1))),
                        perm(ii + i2 + perm(jj + j2 + perm(kk + k2))),
                        perm(ii + 1 + perm(jj + 1 + perm(kk + 1))),
                    ]
                };
                for (hc, v) in hash.iter_mut().zip(h) {
                    hc.as_mut()[l] = v;
                }
            }
            hash
        }
    };
    // A corner's gradients from its hashes, component by component (`GRAD3[h & 15]`). (A
    // function, not a closure handed to `map`: see above.)
    #[inline(always)]
    fn grad<L: Lane>(h: &L::IArray) -> [L; 3] {
        let [x, y, z] = &GRAD3_COMPONENTS;
        [L::lookup16(x, h), L::lookup16(y, h), L::lookup16(z, h)]
    }
    let x1 = x0 - o[0] + c(G3);
    let y1 = y0 - o[1] + c(G3);
    let z1 = z0 - o[2] + c(G3);
    let x2 = x0 - o[3] + c(2.0 * G3);
    let y2 = y0 - o[4] + c(2.0 * G3);
    let z2 = z0 - o[5] + c(2.0 * G3);
    let x3 = x0 - c(1.0) + c(3.0 * G3);
    let y3 = y0 - c(1.0) + c(3.0 * G3);
    let z3 = z0 - c(1.0) + c(3.0 * G3);
    // A function, not a closure (see simplex2_lanes).
    #[inline(always)]
    fn corner<L: Lane>(gr: [L; 3], x: L, y: L, z: L) -> L {
        let c = L::splat;
        let t = c(0.6) - x * x - y * y - z * z;
        let t2 = t * t;
        let v = t2 * t2 * (gr[0] * x + gr[1] * y + gr[2] * z);
        t.ge_select(c(0.0), v, c(0.0))
    }
    let n0 = corner(grad::<L>(&hash[0]), x0, y0, z0);
    let n1 = corner(grad::<L>(&hash[1]), x1, y1, z1);
    let n2 = corner(grad::<L>(&hash[2]), x2, y2, z2);
    let n3 = corner(grad::<L>(&hash[3]), x3, y3, z3);
    c(32.0) * (n0 + n1 + n2 + n3)
}

/// `ofNoise(x)`, in `[0, 1]`.
pub fn of_noise1(x: f32) -> f32 {
    0.5 + 0.5 * simplex1(x)
}

/// `ofNoise(x, y)`, in about `[0, 1]`.
pub fn of_noise2(x: f32, y: f32) -> f32 {
    0.5 + 0.5 * simplex2(x, y)
}

/// `ofNoise(x, y, z)`, in about `[0, 1]`.
pub fn of_noise3(x: f32, y: f32, z: f32) -> f32 {
    0.5 + 0.5 * simplex3(x, y, z)
}

/// `ofNoise(x, y)` lane by lane.
#[inline(always)]
pub fn of_noise2_lanes<L: Lane>(x: L, y: L) -> L {
    L::splat(0.5) + L::splat(0.5) * simplex2_lanes(x, y)
}

/// `ofNoise(x, y, z)` lane by lane.
#[inline(always)]
pub fn of_noise3_lanes<L: Lane>(x: L, y: L, z: L) -> L {
    L::splat(0.5) + L::splat(0.5) * simplex3_lanes(x, y, z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_tables_equal_the_grad_functions_bit_for_bit() {
        let pts = [
            (0.3f32, -0.7f32, 0.11f32),
            (-0.25, 0.5, -0.9),
            (1.0e-3, 2.5, -1.5),
        ];
        for (x, y, z) in pts {
            for h in 0..16 {
                let g = GRAD2[(h & 7) as usize];
                assert_eq!((g.0 * x + g.1 * y).to_bits(), grad2(h, x, y).to_bits());
                let g = GRAD3[h as usize];
                let v = g.0 * x + g.1 * y + g.2 * z;
                assert_eq!(v, grad3(h, x, y, z), "h = {h}");
            }
        }
    }

    /// Both noises over eight lanes `xs` (and `ys`, `z`), in the baseline build and, where
    /// the CPU has it, the AVX2 build.
    fn in_lanes(xs: [f32; 8], ys: [f32; 8], z: f32) -> [([f32; 8], [f32; 8]); 2] {
        use crate::lane::F8;
        let base = (
            simplex2_lanes(F8::new(xs), F8::new(ys)).to_array(),
            simplex3_lanes(F8::new(xs), F8::new(ys), F8::splat(z)).to_array(),
        );
        #[cfg(target_arch = "x86_64")]
        if crate::lane::has_avx2() {
            #[target_feature(enable = "avx2")]
            fn avx2(xs: [f32; 8], ys: [f32; 8], z: f32) -> ([f32; 8], [f32; 8]) {
                use crate::lane::F8Avx;
                let (x, y) = (F8Avx::from_array(xs), F8Avx::from_array(ys));
                (
                    simplex2_lanes(x, y).to_array(),
                    simplex3_lanes(x, y, F8Avx::splat(z)).to_array(),
                )
            }
            // SAFETY: the CPU supports AVX2 (checked above).
            return [base, unsafe { avx2(xs, ys, z) }];
        }
        [base, base]
    }

    #[test]
    fn rows_of_lanes_in_one_to_four_cells_equal_one_lane() {
        // Eight neighbouring vertices of a grid row (0.977 apart, as in the N = 2048 ocean)
        // at the noise sites' scales: the lanes share one skewed cell, span two or three
        // (the shared-cell paths), or four and more (lane by lane). Each case must occur.
        let mut cells3 = [0; 9];
        for scale in [0.005f32, 0.01, 0.05, 0.1, 0.3] {
            for i in 0..400 {
                let x0 = -1000.0 + i as f32 * 4.93;
                let xs: [f32; 8] = std::array::from_fn(|k| (x0 + k as f32 * 0.977) * scale);
                let ys = [(-700.0 + i as f32 * 3.1) * scale; 8];
                let z = 0.37 * i as f32;
                for (n2, n3) in in_lanes(xs, ys, z) {
                    for k in 0..8 {
                        assert_eq!(n2[k].to_bits(), simplex2(xs[k], ys[k]).to_bits());
                        assert_eq!(n3[k].to_bits(), simplex3(xs[k], ys[k], z).to_bits());
                    }
                }
                let cell = |k: usize| {
                    let s = (xs[k] + ys[k] + z) * 0.333_333_34;
                    [xs[k] + s, ys[k] + s, z + s].map(|v| v.floor() as i32)
                };
                let mut seen: Vec<[i32; 3]> = (0..8).map(cell).collect();
                seen.dedup();
                cells3[seen.len()] += 1;
            }
        }
        assert!(
            cells3[1..5].iter().all(|&n| n > 0),
            "cells per group {cells3:?}"
        );
        assert!(
            cells3[5..].iter().sum::<i32>() > 0,
            "cells per group {cells3:?}"
        );
        // NaN and infinite lanes among finite ones take the lane-by-lane path.
        let mut xs: [f32; 8] = std::array::from_fn(|k| 3.0 + k as f32 * 0.01);
        for bad in [f32::NAN, f32::INFINITY, -3.0e9] {
            for at in [0, 3, 7] {
                xs[at] = bad;
                for (n2, n3) in in_lanes(xs, [0.5; 8], 0.25) {
                    for k in 0..8 {
                        assert_eq!(n2[k].to_bits(), simplex2(xs[k], 0.5).to_bits());
                        assert_eq!(n3[k].to_bits(), simplex3(xs[k], 0.5, 0.25).to_bits());
                    }
                }
                xs[at] = 3.0 + at as f32 * 0.01;
            }
        }
    }

    #[test]
    fn eight_lanes_equal_one_lane() {
        use crate::lane::F8;
        for i in 0..200 {
            let xs: [f32; 8] = std::array::from_fn(|k| -50.0 + i as f32 * 0.713 + k as f32 * 0.37);
            let ys: [f32; 8] = std::array::from_fn(|k| 20.0 - i as f32 * 0.291 + k as f32 * 1.13);
            let n2 = simplex2_lanes(F8::new(xs), F8::new(ys)).to_array();
            let n3 = simplex3_lanes(F8::new(xs), F8::new(ys), F8::splat(0.25)).to_array();
            for k in 0..8 {
                assert_eq!(n2[k], simplex2(xs[k], ys[k]));
                assert_eq!(n3[k], simplex3(xs[k], ys[k], 0.25));
            }
        }
    }
}
