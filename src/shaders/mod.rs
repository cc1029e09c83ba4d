//! Shaders: one file per GLSL shader of the GPU path, each over explicit uniform and varying
//! structs. Nothing here knows about tiles or rasterization.

pub mod background;
pub mod cloud;
pub mod cloud_report;
pub mod lightning;
pub mod ocean_fragment;
pub mod ocean_vertex;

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

/// GLSL `mix` for scalars.
#[inline]
pub fn mix(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// GLSL `mix` for vectors with a scalar weight.
#[inline]
pub fn mix3(a: Vec3, b: Vec3, t: f32) -> Vec3 {
    a + (b - a) * t
}

/// GLSL `smoothstep` (0 below `e0`, 1 above `e1`; a step at `e0` when `e0 == e1`).
#[inline]
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    if e1 <= e0 {
        return if x < e0 { 0.0 } else { 1.0 };
    }
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// GLSL `reflect(i, n) = i - 2 dot(n, i) n`.
#[inline]
pub fn reflect(i: Vec3, n: Vec3) -> Vec3 {
    i - 2.0 * n.dot(i) * n
}
