//! Clipping in homogeneous clip space (OpenGL conventions, `-w <= x, y, z <= w`).
//!
//! Triangles wholly outside one frustum plane are culled. Triangles that cross the near or
//! far plane, or leave the guard band (`|x|, |y| <= GUARD * w`, which keeps snapped screen
//! coordinates inside the fixed-point range of setup), are clipped with Sutherland-Hodgman
//! against those planes; the polygon is fanned back into triangles. Varyings are interpolated
//! linearly in clip space, which is perspective-correct.

use super::vertex::MAX_VARYINGS;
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

/// The outcode of a clip position.
#[inline]
pub fn outcode(p: Vec4) -> u8 {
    if !p.is_finite() {
        return INVALID;
    }
    let mut c = 0;
    c |= LEFT * (p.x < -p.w) as u8;
    c |= RIGHT * (p.x > p.w) as u8;
    c |= BOTTOM * (p.y < -p.w) as u8;
    c |= TOP * (p.y > p.w) as u8;
    c |= NEAR * (p.z < -p.w) as u8;
    c |= FAR * (p.z > p.w) as u8;
    // Window form needs what setup needs: inside near, far and the guard band, w > 0.
    if p.w > 0.0 && planes(p).iter().all(|&d| d >= 0.0) {
        c |= WINDOW;
    }
    c
}

/// Plane distances: >= 0 is inside. Near, far, then the guard band (left, right, bottom,
/// top).
#[inline]
pub fn planes(p: Vec4) -> [f32; 6] {
    let g = GUARD * p.w;
    [p.z + p.w, p.w - p.z, g + p.x, g - p.x, g + p.y, g - p.y]
}

/// Classifies a triangle from its vertices' [outcodes](outcode). Only when it
/// must be clipped are its clip positions (`clip`) and varyings (`vars`) fetched.
pub fn classify(
    codes: [u8; 3],
    clip: impl FnOnce() -> [Vec4; 3],
    vars: impl FnOnce() -> [[f32; MAX_VARYINGS]; 3],
) -> Clipped {
    let (all, any) = (
        codes[0] & codes[1] & codes[2],
        codes[0] | codes[1] | codes[2],
    );
    if any & INVALID != 0 || all & (LEFT | RIGHT | BOTTOM | TOP | NEAR | FAR) != 0 {
        return Clipped::Culled;
    }
    if all & WINDOW != 0 {
        return Clipped::Inside;
    }
    let pos = clip();
    let vars = vars();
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
