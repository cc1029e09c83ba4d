//! Clipping in homogeneous clip space (OpenGL conventions, `-w <= x, y, z <= w`).
//!
//! Triangles wholly outside one frustum plane are culled. Triangles that cross the near or
//! far plane, or leave the guard band (`|x|, |y| <= GUARD * w`, which keeps snapped screen
//! coordinates inside the fixed-point range of setup), are clipped with Sutherland-Hodgman
//! against those planes; the polygon is fanned back into triangles. Varyings are interpolated
//! linearly in clip space, which is perspective-correct.

use super::vertex::MAX_VARYINGS;
use crate::lane::Lane;
use glam::Vec4;

/// Guard band half-width in NDC units.
pub const GUARD: f32 = 8.0;

/// A vertex produced by clipping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex {
    pub pos: Vec4,
    pub var: [f32; MAX_VARYINGS],
}

/// What clipping decided for one triangle.
#[derive(Debug, PartialEq)]
pub enum Clipped {
    /// Every vertex in window form (inside near, far and the guard band): use as is.
    Inside,
    /// Wholly outside one frustum plane (or with a non-finite vertex).
    Culled,
    /// Crossing a plane: the fan of the clipped polygon (possibly empty).
    Polygon(Vec<ClipVertex>),
}

/// Outcode bits: outside the frustum's left, right, bottom, top, near and far planes.
pub const LEFT: u8 = 1;
pub const RIGHT: u8 = 2;
pub const BOTTOM: u8 = 4;
pub const TOP: u8 = 8;
pub const NEAR: u8 = 16;
pub const FAR: u8 = 32;
/// The position is in window form: in front of the eye, between near and far, inside the
/// guard band.
pub const WINDOW: u8 = 64;
/// Not a finite position (a culled vertex): every triangle using it is dropped.
pub const INVALID: u8 = 128;
/// Every outside bit.
pub const OUTSIDE: u8 = LEFT | RIGHT | BOTTOM | TOP | NEAR | FAR;

/// What a triangle's outcodes alone decide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Codes {
    /// Wholly outside one frustum plane, or using a vertex that is not finite.
    Culled,
    /// Every vertex in window form.
    Inside,
    /// To be clipped.
    Clip,
}

/// [`Codes`] of a triangle's three outcodes.
#[inline(always)]
pub fn by_codes(codes: [u8; 3]) -> Codes {
    let (all, any) = (
        codes[0] & codes[1] & codes[2],
        codes[0] | codes[1] | codes[2],
    );
    if any & INVALID != 0 || all & OUTSIDE != 0 {
        Codes::Culled
    } else if all & WINDOW != 0 {
        Codes::Inside
    } else {
        Codes::Clip
    }
}

/// The outcode of a clip position.
#[inline]
pub fn outcode(p: Vec4) -> u8 {
    outcode_lanes::<f32>(p.to_array()) as u8
}

/// [`outcode`] of each lane's clip position `[x, y, z, w]`, as a whole number in an `f32`
/// lane: the one formula (the scalar form is its one-lane case), so the vertex stage can
/// classify eight vertices at once with the same result.
#[inline(always)]
pub fn outcode_lanes<L: Lane>(p: [L; 4]) -> L {
    let [x, y, z, w] = p;
    let (zero, bit) = (L::splat(0.0), |b: u8| L::splat(b as f32));
    let nw = -w;
    let outside = nw.gt_select(x, bit(LEFT), zero)
        + x.gt_select(w, bit(RIGHT), zero)
        + nw.gt_select(y, bit(BOTTOM), zero)
        + y.gt_select(w, bit(TOP), zero)
        + nw.gt_select(z, bit(NEAR), zero)
        + z.gt_select(w, bit(FAR), zero);
    // Window form needs what setup needs: inside near, far and the guard band, w > 0.
    let window = planes_lanes(p)
        .into_iter()
        .fold(w.gt_select(zero, bit(WINDOW), zero), |win, d| {
            d.ge_select(zero, win, zero)
        });
    // 0 exactly when every component is finite (inf * 0 is NaN, which fails both tests).
    let finite = x * zero + y * zero + z * zero + w * zero;
    let code = outside + window;
    finite.ge_select(
        zero,
        zero.ge_select(finite, code, bit(INVALID)),
        bit(INVALID),
    )
}

/// Plane distances: >= 0 is inside. Near, far, then the guard band (left, right, bottom,
/// top).
#[inline]
pub fn planes(p: Vec4) -> [f32; 6] {
    planes_lanes::<f32>(p.to_array())
}

/// [`planes`] of each lane.
#[inline(always)]
fn planes_lanes<L: Lane>([x, y, z, w]: [L; 4]) -> [L; 6] {
    let g = L::splat(GUARD) * w;
    [z + w, w - z, g + x, g - x, g + y, g - y]
}

/// Classifies a triangle from its vertices' [outcodes](outcode). Only when it
/// must be clipped are its clip positions (`clip`) and varyings (`vars`) fetched.
/// (Inlined: the rasterizer calls it for every triangle it sets up, and nearly all are
/// decided by their outcodes alone.)
#[inline(always)]
pub fn classify(
    codes: [u8; 3],
    clip: impl FnOnce() -> [Vec4; 3],
    vars: impl FnOnce() -> [[f32; MAX_VARYINGS]; 3],
) -> Clipped {
    match by_codes(codes) {
        Codes::Culled => Clipped::Culled,
        Codes::Inside => Clipped::Inside,
        Codes::Clip => clip_triangle(clip(), vars()),
    }
}

/// The fan that clipping a triangle (clip positions `pos`, varyings `vars`) to the frustum
/// leaves.
#[inline(never)]
fn clip_triangle(pos: [Vec4; 3], vars: [[f32; MAX_VARYINGS]; 3]) -> Clipped {
    let mut poly: Vec<ClipVertex> = (0..3)
        .map(|i| ClipVertex {
            pos: pos[i],
            var: vars[i],
        })
        .collect();
    for plane in 0..6 {
        poly = clip_polygon(&poly, plane);
        if poly.len() < 3 {
            return Clipped::Polygon(Vec::new());
        }
    }
    let mut fan = Vec::with_capacity((poly.len() - 2) * 3);
    for i in 1..poly.len() - 1 {
        fan.extend([poly[0], poly[i], poly[i + 1]]);
    }
    Clipped::Polygon(fan)
}

fn clip_polygon(poly: &[ClipVertex], plane: usize) -> Vec<ClipVertex> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for i in 0..poly.len() {
        let a = poly[i];
        let b = poly[(i + 1) % poly.len()];
        let da = planes(a.pos)[plane];
        let db = planes(b.pos)[plane];
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            let mut var = [0.0; MAX_VARYINGS];
            for (k, v) in var.iter_mut().enumerate() {
                *v = a.var[k] + (b.var[k] - a.var[k]) * t;
            }
            out.push(ClipVertex {
                pos: a.pos + (b.pos - a.pos) * t,
                var,
            });
        }
    }
    out
}
