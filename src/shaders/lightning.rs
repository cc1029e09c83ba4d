//! Lightning: the bolt's emissive shader and the flash's light, which the ocean and cloud
//! shaders add (SCENE.md has no lightning; the report names it as future work).

use crate::pipeline::{Fragment, FragmentShader};
use crate::scene::Scene;
use glam::{Mat4, Vec3};

/// The flash as the other shaders see it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flash {
    /// Where the bolt starts (in its cloud), world space.
    pub start: Vec3,
    /// The light over the waves: just above where the bolt meets the sea, view space.
    pub sea_light: Vec3,
    /// Colour times the flash's brightness now.
    pub color: Vec3,
    pub cloud_radius: f32,
    pub sea_radius: f32,
}

impl Flash {
    /// The scene's flash at its time, `None` when lightning is off.
    pub fn new(scene: &Scene, view: Mat4) -> Option<Flash> {
        let l = &scene.lightning;
        if !l.enabled {
            return None;
        }
        let k = (scene.time - l.at) / l.duration;
        let brightness = l.intensity * (-k * k).exp();
        let end = Vec3::from(l.end) + Vec3::new(0.0, 0.1 * l.sea_radius, 0.0);
        Some(Flash {
            start: Vec3::from(l.start),
            sea_light: view.transform_point3(end),
            color: Vec3::from(l.color) * brightness,
            cloud_radius: l.cloud_radius,
            sea_radius: l.sea_radius,
        })
    }

    /// The glow inside the cloud at world position `p`: `color * exp(-(d / r)^2)`.
    pub fn cloud_glow(&self, p: Vec3) -> Vec3 {
        let d = p.distance(self.start) / self.cloud_radius;
        self.color * (-d * d).exp()
    }

    /// The flash's light reaching view-space point `pos`: its colour with the falloff
    /// `1 / (1 + (d / r)^2)`, and the unit direction to it.
    pub fn sea_light(&self, pos: Vec3) -> (Vec3, Vec3) {
        let to = self.sea_light - pos;
        let d = to.length() / self.sea_radius;
        (self.color / (1.0 + d * d), to.normalize_or_zero())
    }
}

/// The bolt: emissive, its colour times the brightness, unlit.
#[derive(Clone, Copy, Debug)]
pub struct BoltShader {
    pub color: Vec3,
}

impl FragmentShader for BoltShader {
    fn name(&self) -> &'static str {
        "lightning bolt"
    }

    fn shade(&self, _f: &Fragment) -> Vec3 {
        self.color
    }

    fn uses_derivatives(&self) -> bool {
        false
    }
}
