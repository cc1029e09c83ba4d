//! `ofNoise`: Stefan Gustavson's simplex noise (SimplexNoise1234) in 1D, 2D and 3D with Ken
//! Perlin's reference permutation, as openFrameworks ships it (SCENE.md, "Noise functions").
//!
//! Raw noise is scaled by 0.25 (1D), 40 (2D) and 32 (3D), then mapped to `[0, 1]` as
//! `0.5 + 0.5 * n`. Lattice indices wrap with `& 255`. All arithmetic is `f32`, as in the C++.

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

#[inline(always)]
fn grad2(hash: i32, x: f32, y: f32) -> f32 {
    let h = hash & 7;
    let (u, v) = if h < 4 { (x, y) } else { (y, x) };
    let u = if h & 1 != 0 { -u } else { u };
    let v = if h & 2 != 0 { -2.0 * v } else { 2.0 * v };
    u + v
}

#[inline(always)]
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

/// Raw 2D simplex noise, roughly in `[-1, 1]`.
pub fn simplex2(x: f32, y: f32) -> f32 {
    const F2: f32 = 0.366_025_4; // 0.5 * (sqrt(3) - 1)
    const G2: f32 = 0.211_324_87; // (3 - sqrt(3)) / 6
    let s = (x + y) * F2;
    let i = fast_floor(x + s);
    let j = fast_floor(y + s);
    let t = (i + j) as f32 * G2;
    let x0 = x - (i as f32 - t);
    let y0 = y - (j as f32 - t);
    let (i1, j1) = if x0 > y0 { (1, 0) } else { (0, 1) };
    let x1 = x0 - i1 as f32 + G2;
    let y1 = y0 - j1 as f32 + G2;
    let x2 = x0 - 1.0 + 2.0 * G2;
    let y2 = y0 - 1.0 + 2.0 * G2;
    let ii = i & 255;
    let jj = j & 255;
    let corner = |t: f32, h: i32, x: f32, y: f32| {
        if t < 0.0 {
            0.0
        } else {
            let t = t * t;
            t * t * grad2(h, x, y)
        }
    };
    let n0 = corner(0.5 - x0 * x0 - y0 * y0, perm(ii + perm(jj)), x0, y0);
    let n1 = corner(
        0.5 - x1 * x1 - y1 * y1,
        perm(ii + i1 + perm(jj + j1)),
        x1,
        y1,
    );
    let n2 = corner(0.5 - x2 * x2 - y2 * y2, perm(ii + 1 + perm(jj + 1)), x2, y2);
    40.0 * (n0 + n1 + n2)
}

/// Raw 3D simplex noise, roughly in `[-1, 1]`.
pub fn simplex3(x: f32, y: f32, z: f32) -> f32 {
    const F3: f32 = 0.333_333_34;
    const G3: f32 = 0.166_666_67;
    let s = (x + y + z) * F3;
    let i = fast_floor(x + s);
    let j = fast_floor(y + s);
    let k = fast_floor(z + s);
    let t = (i + j + k) as f32 * G3;
    let x0 = x - (i as f32 - t);
    let y0 = y - (j as f32 - t);
    let z0 = z - (k as f32 - t);
    let ((i1, j1, k1), (i2, j2, k2)) = if x0 >= y0 {
        if y0 >= z0 {
            ((1, 0, 0), (1, 1, 0))
        } else if x0 >= z0 {
            ((1, 0, 0), (1, 0, 1))
        } else {
            ((0, 0, 1), (1, 0, 1))
        }
    } else if y0 < z0 {
        ((0, 0, 1), (0, 1, 1))
    } else if x0 < z0 {
        ((0, 1, 0), (0, 1, 1))
    } else {
        ((0, 1, 0), (1, 1, 0))
    };
    let x1 = x0 - i1 as f32 + G3;
    let y1 = y0 - j1 as f32 + G3;
    let z1 = z0 - k1 as f32 + G3;
    let x2 = x0 - i2 as f32 + 2.0 * G3;
    let y2 = y0 - j2 as f32 + 2.0 * G3;
    let z2 = z0 - k2 as f32 + 2.0 * G3;
    let x3 = x0 - 1.0 + 3.0 * G3;
    let y3 = y0 - 1.0 + 3.0 * G3;
    let z3 = z0 - 1.0 + 3.0 * G3;
    let ii = i & 255;
    let jj = j & 255;
    let kk = k & 255;
    let corner = |x: f32, y: f32, z: f32, h: i32| {
        let t = 0.6 - x * x - y * y - z * z;
        if t < 0.0 {
            0.0
        } else {
            let t = t * t;
            t * t * grad3(h, x, y, z)
        }
    };
    let n0 = corner(x0, y0, z0, perm(ii + perm(jj + perm(kk))));
    let n1 = corner(x1, y1, z1, perm(ii + i1 + perm(jj + j1 + perm(kk + k1))));
    let n2 = corner(x2, y2, z2, perm(ii + i2 + perm(jj + j2 + perm(kk + k2))));
    let n3 = corner(x3, y3, z3, perm(ii + 1 + perm(jj + 1 + perm(kk + 1))));
    32.0 * (n0 + n1 + n2 + n3)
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
