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
use super::{gather, lane_columns, smoothstep, TermsOff};
use crate::lane::{Lane, V3};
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

/// The terms given the world position and the turbulence there (0.5 with the term off): the
/// lanes' formula on one lane, and the flash's glow.
fn terms_with(
    u: &CloudReportUniforms,
    v: &CloudVaryings,
    ddx_pos: Vec3,
    ddy_pos: Vec3,
    world: Vec3,
    turb: f32,
) -> CloudReportTerms {
    let t = terms_lanes(
        u,
        V3::splat(v.view_pos),
        V3::splat(v.view_normal),
        V3::splat(ddx_pos),
        V3::splat(ddy_pos),
        turb,
    );
    CloudReportTerms {
        turbulence: turb,
        density: t.density,
        directional: t.directional,
        rim: t.rim,
        edge: t.edge,
        glow: glow(u, world),
    }
}

/// The flash's glow at world point `p` (0 without a flash or with the term off).
#[inline]
fn glow(u: &CloudReportUniforms, p: Vec3) -> Vec3 {
    match (u.flash, u.off.on(GLOW)) {
        (Some(f), true) => f.cloud_glow(p),
        _ => Vec3::ZERO,
    }
}

/// [`CloudReportTerms`] but the turbulence and the glow, in lanes.
struct TermLanes<L> {
    density: L,
    directional: L,
    rim: L,
    edge: L,
}

/// The terms in any lanes: the one copy of the formula (one lane for [`cloud_report_terms`],
/// eight for a batch).
#[inline(always)]
fn terms_lanes<L: Lane>(
    u: &CloudReportUniforms,
    view_pos: V3<L>,
    view_normal: V3<L>,
    ddx_pos: V3<L>,
    ddy_pos: V3<L>,
    turb: L,
) -> TermLanes<L> {
    let (c, off) = (L::splat, u.off);
    let density = smoothstep(u.density[0], u.density[1], turb);
    let to_eye = (-view_pos).normalize_or_zero();
    let directional = if off.on(DIRECTIONAL) {
        // GLSL's dFdy runs up the window; ours runs down the rows: cross(dFdx, -ddy).
        let n = ddx_pos.cross(-ddy_pos).normalize_or_zero();
        // Turned to face the eye.
        let d = n.dot(to_eye);
        let flip = |x: L| c(0.0).gt_select(d, -x, x);
        let n = V3::new(flip(n.x), flip(n.y), flip(n.z));
        n.dot(V3::splat(u.light_dir)).max(c(0.0))
    } else {
        c(0.0)
    };
    let ni = view_normal.normalize_or_zero();
    let facing = ni.dot(to_eye).max(c(0.0));
    let away = c(1.0) - facing;
    TermLanes {
        density,
        directional,
        // `powi(3)`: (x x) x.
        rim: if off.on(RIM) {
            away * away * away
        } else {
            c(0.0)
        },
        edge: if off.on(EDGE) {
            smoothstep(0.0, u.edge, facing)
        } else {
            c(1.0)
        },
    }
}

/// cloud.frag `main` in any lanes: colour and alpha.
#[inline(always)]
fn fragment_lanes<L: Lane>(u: &CloudReportUniforms, t: &TermLanes<L>, glow: V3<L>) -> (V3<L>, L) {
    let c = L::splat;
    let base = V3::splat(u.core).mix(V3::splat(u.storm), t.density);
    let mut rgb = base.scale(c(1.0) + c(u.directional) * t.directional)
        + V3::splat(u.storm).scale(c(u.rim) * t.rim);
    if u.flash.is_some() {
        // Lit from inside: thin parts glow more than the dense core.
        rgb = rgb + glow.scale(c(1.0) - c(0.5) * t.density);
    }
    let a = (c(u.alpha[0]) + c(u.alpha[1] - u.alpha[0]) * t.density) * t.edge;
    (rgb, a)
}

/// cloud.frag `main`: colour and alpha.
pub fn cloud_report_fragment(u: &CloudReportUniforms, t: &CloudReportTerms) -> Vec4 {
    let lanes = TermLanes {
        density: t.density,
        directional: t.directional,
        rim: t.rim,
        edge: t.edge,
    };
    let (rgb, a) = fragment_lanes(u, &lanes, V3::splat(t.glow));
    rgb.lane(0).extend(a)
}

/// The shader for fragments in lanes of `L::LANES` (the last group padded with its first
/// fragment), given each one's world position and turbulence.
#[inline(always)]
fn report_many_lanes<L: Lane>(
    u: &CloudReportUniforms,
    frags: &[Fragment],
    world: &[Vec3; BATCH],
    turb: &[f32; BATCH],
    out: &mut [Vec4],
) {
    for (g, (fs, os)) in frags
        .chunks(L::LANES)
        .zip(out.chunks_mut(L::LANES))
        .enumerate()
    {
        // Lane k's fragment (the group's first where there is none).
        let k0 = g * L::LANES;
        let pick = |k: usize| if k < fs.len() { k } else { 0 };
        let [n0, n1, n2, p0, p1, p2] =
            lane_columns::<L, { CloudVaryings::COUNT }>(fs, |f| f.var).map(L::from_array);
        let [dx0, dx1, dx2] = lane_columns::<L, 3>(fs, |f| &f.ddx[3..]).map(L::from_array);
        let [dy0, dy1, dy2] = lane_columns::<L, 3>(fs, |f| &f.ddy[3..]).map(L::from_array);
        let tb = gather::<L>(|k| turb[k0 + pick(k)]);
        let t = terms_lanes(
            u,
            V3::new(p0, p1, p2),
            V3::new(n0, n1, n2),
            V3::new(dx0, dx1, dx2),
            V3::new(dy0, dy1, dy2),
            tb,
        );
        let glow = if u.flash.is_some() {
            V3::from_fn(|k| glow(u, world[k0 + pick(k)]))
        } else {
            V3::splat(Vec3::ZERO)
        };
        let (rgb, a) = fragment_lanes(u, &t, glow);
        let a = a.to_array();
        for (k, o) in os.iter_mut().enumerate() {
            *o = rgb.lane(k).extend(a.as_ref()[k]);
        }
    }
}

crate::lane::simd_kernel! {
    /// The shader for up to [`BATCH`] fragments, eight lanes at once.
    fn report_many(
        u: &CloudReportUniforms,
        frags: &[Fragment],
        world: &[Vec3; BATCH],
        turb: &[f32; BATCH],
        out: &mut [Vec4]
    ) => report_many_lanes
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
        let t = cloud_report_terms(self, &v, pos(f.ddx), pos(f.ddy));
        cloud_report_fragment(self, &t)
    }

    /// The turbulence of all fragments in lanes, then the rest of the shader in lanes.
    fn shade_rgba_many(&self, frags: &[Fragment], out: &mut [Vec4]) {
        let mut world = [Vec3::ZERO; BATCH];
        let mut turb = [0.5; BATCH];
        for (w, f) in world.iter_mut().zip(frags) {
            *w = self.inv_view.transform_point3(pos(f.var));
        }
        if self.off.on(TURBULENCE) {
            let p = world.map(|w| w * self.noise_scale);
            turbulence8(&p, self.octaves, &mut turb);
        }
        report_many(self, frags, &world, &turb, out);
    }
}

/// The view position in a varying (or derivative) list, [`CloudVaryings`] order.
fn pos(a: &[f32]) -> Vec3 {
    Vec3::new(a[3], a[4], a[5])
}
