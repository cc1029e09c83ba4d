//! Shaders: one file per GLSL shader of the GPU path, each over explicit uniform and varying
//! structs. Nothing here knows about tiles or rasterization.

pub mod background;
pub mod cloud;
pub mod cloud_report;
pub mod lightning;
pub mod ocean_fragment;
pub mod ocean_vertex;

pub(crate) use crate::lane::gather;
use crate::lane::Lane;
use glam::Vec3;

/// Terms of a shader switched off, one bit each (the shader's `TERMS` list names them). The
/// profiler prices a term by shading with it off; a term that is off costs nothing and
/// contributes its neutral value (no light, no foam, no fog, ...). Empty by default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TermsOff(pub u32);

impl TermsOff {
    /// Whether term `bit` is switched on.
    #[inline(always)]
    pub fn on(self, bit: u32) -> bool {
        self.0 & bit == 0
    }
}

/// GLSL `mix` for scalars (in any lanes).
#[inline(always)]
pub fn mix<L: Lane>(a: L, b: L, t: L) -> L {
    a + (b - a) * t
}

/// GLSL `mix` for vectors with a scalar weight.
#[inline]
pub fn mix3(a: Vec3, b: Vec3, t: f32) -> Vec3 {
    a + (b - a) * t
}

/// GLSL `clamp(x, lo, hi)` in any lanes (NaN to `lo`).
#[inline(always)]
pub fn clamp<L: Lane>(x: L, lo: f32, hi: f32) -> L {
    x.max(L::splat(lo)).min(L::splat(hi))
}

/// GLSL `smoothstep` in any lanes (0 below `e0`, 1 above `e1`; a step at `e0` when
/// `e0 == e1`).
#[inline(always)]
pub fn smoothstep<L: Lane>(e0: f32, e1: f32, x: L) -> L {
    let c = L::splat;
    if e1 <= e0 {
        return c(e0).gt_select(x, c(0.0), c(1.0));
    }
    let t = clamp((x - c(e0)) / c(e1 - e0), 0.0, 1.0);
    t * t * (c(3.0) - c(2.0) * t)
}

/// GLSL `reflect(i, n) = i - 2 dot(n, i) n`.
#[inline]
pub fn reflect(i: Vec3, n: Vec3) -> Vec3 {
    i - 2.0 * n.dot(i) * n
}
