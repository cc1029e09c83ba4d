//! The background: `ofBackgroundGradient` with `OF_GRADIENT_LINEAR`, a quad whose top and
//! bottom vertex colours the GPU interpolates at pixel centres: `mix(top, bottom, (y + 0.5) / h)`.

use crate::scene::Background;
use glam::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct BackgroundUniforms {
    pub top: Vec3,
    pub bottom: Vec3,
    pub height: u32,
}

impl BackgroundUniforms {
    pub fn new(b: &Background, height: u32) -> Self {
        let c = |v: [u8; 3]| Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32) / 255.0;
        BackgroundUniforms {
            top: c(b.top),
            bottom: c(b.bottom),
            height,
        }
    }
}

/// Colour of pixel row `y`.
pub fn background(u: &BackgroundUniforms, y: u32) -> Vec3 {
    let t = (y as f32 + 0.5) / u.height as f32;
    u.top + (u.bottom - u.top) * t
}
