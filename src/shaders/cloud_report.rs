//! The report's cloud shader (`cloud.frag`, section C.5 of the report; SCENE.md "Report
//! variant"): coarse 3D fbm of the fragment position gives turbulence, smoothstep turns it
//! into density, the colour runs from a very dark core shadow to medium storm grey, with a
//! subtle rim highlight and a very small directional light term; alpha 0.88 to 0.98, edges
//! smoothed. Used with `cloud_light.vert` ([`super::cloud::cloud_vertex`]) and blended.
//!
//! ```text
//! p = world(pos) * noise_scale
//! turbulence = sum_i ofNoise(p * 2^i) * 0.5^i / sum_i 0.5^i
//! density = smoothstep(d0, d1, turbulence)
//! N = normalize(cross(dFdx(pos), dFdy(pos)))  (facing the eye)
//! rgb = mix(core, storm, density) * (1 + directional * max(N.L, 0))
//!       + storm * rim * (1 - max(Ni.V, 0))^3     (Ni: the interpolated normal)
//! a = mix(a0, a1, density) * smoothstep(0, edge, max(Ni.V, 0))
//! ```
//!
//! The derivative normal only feeds the small directional term, so the spheres' facets it
//! carries stay faint; the rim and the silhouette fade use the smooth interpolated normal.

use super::cloud::CloudVaryings;
use super::lightning::Flash;
use super::{mix3, smoothstep, TermsOff};
use crate::lane::Lane;
use crate::noise::of_noise3_lanes;
use crate::pipeline::draw::BATCH;
use crate::pipeline::{Fragment, FragmentShader};
use crate::scene::Scene;
use glam::{Mat4, Vec3, Vec4};

/// Uniforms of the report's cloud.frag.
#[derive(Clone, Debug)]
pub struct CloudReportUniforms {
    /// View to world, for the turbulence's world position.
    pub inv_view: Mat4,
    /// Unit direction to the light, view space.
    pub light_dir: Vec3,
    pub noise_scale: f32,
    pub octaves: u32,
    pub density: [f32; 2],
    pub core: Vec3,
    pub storm: Vec3,
    pub rim: f32,
    pub directional: f32,
    pub alpha: [f32; 2],
    pub edge: f32,
    /// A lightning flash glowing inside its cloud, if any.
    pub flash: Option<Flash>,
    /// Terms switched off (bits of [`TERMS`]); none by default.
    pub off: TermsOff,
}

/// The switchable terms of the report's cloud shader: name and bit of [`TermsOff`].
pub const TERMS: &[(&str, u32)] = &[
    ("turbulence", TURBULENCE),
    ("directional", DIRECTIONAL),
    ("rim", RIM),
    ("edge", EDGE),
    ("glow", GLOW),
];
pub const TURBULENCE: u32 = 1;
pub const DIRECTIONAL: u32 = 2;
pub const RIM: u32 = 4;
pub const EDGE: u32 = 8;
pub const GLOW: u32 = 16;

impl CloudReportUniforms {
    /// Whether switching `bit` off can change this scene's image.
    pub fn uses(&self, bit: u32) -> bool {
        bit != GLOW || self.flash.is_some()
    }
}

impl CloudReportUniforms {
    pub fn new(scene: &Scene, view: Mat4) -> Self {
        let r = &scene.clouds.report;
        let light = view.transform_point3(Vec3::from(scene.light.position));
        CloudReportUniforms {
            inv_view: view.inverse(),
            light_dir: light.normalize_or_zero(),
            noise_scale: r.noise_scale,
            octaves: r.octaves,
            density: r.density,
            core: Vec3::from(r.core_color),
            storm: Vec3::from(r.storm_color),
            rim: r.rim,
            directional: r.directional,
            alpha: r.alpha,
            edge: r.edge,
            flash: Flash::new(scene, view),
            off: TermsOff::default(),
        }
    }
}

/// Turbulence in `[0, 1]`: normalized fbm of `ofNoise(x, y, z)`, octaves doubling in
/// frequency and halving in weight.
pub fn turbulence(p: Vec3, octaves: u32) -> f32 {
    turbulence_lanes(p.x, p.y, p.z, octaves)
}

/// [`turbulence`] lane by lane: the one copy of the formula (lanes give the scalar bits).
#[inline(always)]
fn turbulence_lanes<L: Lane>(x: L, y: L, z: L, octaves: u32) -> L {
    let (mut sum, mut norm, mut amp) = (L::splat(0.0), 0.0f32, 1.0f32);
    let mut q = (x, y, z);
    for _ in 0..octaves {
        sum = sum + L::splat(amp) * of_noise3_lanes(q.0, q.1, q.2);
        norm += amp;
        amp *= 0.5;
        q = (
            q.0 * L::splat(2.0),
            q.1 * L::splat(2.0),
            q.2 * L::splat(2.0),
        );
    }
    sum / L::splat(norm)
}

crate::lane::simd_kernel! {
    /// [`turbulence`] of eight points at once (the 3D noise is most of this shader's cost).
    fn turbulence8(p: &[Vec3; BATCH], octaves: u32, out: &mut [f32; BATCH]) => turbulence8_lanes
}

#[inline(always)]
fn turbulence8_lanes<L: Lane>(p: &[Vec3; BATCH], octaves: u32, out: &mut [f32; BATCH]) {
    for k0 in (0..BATCH).step_by(L::LANES) {
        let lanes = |f: fn(&Vec3) -> f32| {
            let mut a = L::Array::default();
            for (l, v) in a.as_mut().iter_mut().enumerate() {
                *v = f(&p[k0 + l]);
            }
            L::from_array(a)
        };
        let t = turbulence_lanes(lanes(|v| v.x), lanes(|v| v.y), lanes(|v| v.z), octaves);
        out[k0..k0 + L::LANES].copy_from_slice(t.to_array().as_ref());
    }
}

/// The shader's terms at one fragment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudReportTerms {
    pub turbulence: f32,
    pub density: f32,
    /// `max(N.L, 0)` with the derivative normal.
    pub directional: f32,
    /// `(1 - max(Ni.V, 0))^3`.
    pub rim: f32,
    /// `smoothstep(0, edge, max(Ni.V, 0))`.
    pub edge: f32,
    /// The flash's glow at this point (0 without a flash).
    pub glow: Vec3,
}

/// The terms from the varyings and the screen-space derivatives of the view position.
pub fn cloud_report_terms(
    u: &CloudReportUniforms,
    v: &CloudVaryings,
    ddx_pos: Vec3,
    ddy_pos: Vec3,
) -> CloudReportTerms {
    let world = u.inv_view.transform_point3(v.view_pos);
    // Off: a uniform turbulence of one half.
    let turb = if u.off.on(TURBULENCE) {
        turbulence(world * u.noise_scale, u.octaves)
    } else {
        0.5
    };
    terms_with(u, v, ddx_pos, ddy_pos, world, turb)
}

/// The terms given the world position and the turbulence there (0.5 with the term off).
#[inline]
fn terms_with(
    u: &CloudReportUniforms,
    v: &CloudVaryings,
    ddx_pos: Vec3,
    ddy_pos: Vec3,
    world: Vec3,
    turb: f32,
) -> CloudReportTerms {
    let off = u.off;
    let density = smoothstep(u.density[0], u.density[1], turb);
    let to_eye = (-v.view_pos).normalize_or_zero();
    let directional = if off.on(DIRECTIONAL) {
        // GLSL's dFdy runs up the window; ours runs down the rows: cross(dFdx, -ddy).
        let mut n = ddx_pos.cross(-ddy_pos).normalize_or_zero();
        if n.dot(to_eye) < 0.0 {
            n = -n;
        }
        n.dot(u.light_dir).max(0.0)
    } else {
        0.0
    };
    let ni = v.view_normal.normalize_or_zero();
    let facing = ni.dot(to_eye).max(0.0);
    CloudReportTerms {
        turbulence: turb,
        density,
        directional,
        rim: if off.on(RIM) {
            (1.0 - facing).powi(3)
        } else {
            0.0
        },
        edge: if off.on(EDGE) {
            smoothstep(0.0, u.edge, facing)
        } else {
            1.0
        },
        glow: match (u.flash, off.on(GLOW)) {
            (Some(f), true) => f.cloud_glow(world),
            _ => Vec3::ZERO,
        },
    }
}

/// cloud.frag `main`: colour and alpha.
pub fn cloud_report_fragment(u: &CloudReportUniforms, t: &CloudReportTerms) -> Vec4 {
    let base = mix3(u.core, u.storm, t.density);
    let mut rgb = base * (1.0 + u.directional * t.directional) + u.storm * (u.rim * t.rim);
    if u.flash.is_some() {
        // Lit from inside: thin parts glow more than the dense core.
        rgb += t.glow * (1.0 - 0.5 * t.density);
    }
    let a = (u.alpha[0] + (u.alpha[1] - u.alpha[0]) * t.density) * t.edge;
    rgb.extend(a)
}

impl FragmentShader for CloudReportUniforms {
    fn name(&self) -> &'static str {
        "cloud (report C.5)"
    }

    fn shade(&self, f: &Fragment) -> Vec3 {
        self.shade_rgba(f).truncate()
    }

    fn shade_rgba(&self, f: &Fragment) -> Vec4 {
        let v = CloudVaryings::read(f.var);
        let t = cloud_report_terms(self, &v, d3(f.ddx), d3(f.ddy));
        cloud_report_fragment(self, &t)
    }

    /// The turbulence of all fragments in lanes, the rest fragment by fragment.
    fn shade_rgba_many(&self, frags: &[Fragment], out: &mut [Vec4]) {
        let mut world = [Vec3::ZERO; BATCH];
        let mut turb = [0.5; BATCH];
        let vs: [CloudVaryings; BATCH] = std::array::from_fn(|k| {
            frags
                .get(k)
                .map_or_else(CloudVaryings::default, |f| CloudVaryings::read(f.var))
        });
        for (w, v) in world.iter_mut().zip(&vs).take(frags.len()) {
            *w = self.inv_view.transform_point3(v.view_pos);
        }
        if self.off.on(TURBULENCE) {
            let p = world.map(|w| w * self.noise_scale);
            turbulence8(&p, self.octaves, &mut turb);
        }
        for (k, (f, o)) in frags.iter().zip(out).enumerate() {
            let t = terms_with(self, &vs[k], d3(f.ddx), d3(f.ddy), world[k], turb[k]);
            *o = cloud_report_fragment(self, &t);
        }
    }
}

/// The first three values of a varying (or derivative) list as a vector.
fn d3(a: &[f32]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}
