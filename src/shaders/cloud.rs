//! cloud_light.vert / cloud_light.frag as shipped: Phong in view space, eye at the origin,
//! opaque (SCENE.md, "Clouds").
//!
//! `result = (ambient + max(N.L, 0) + specular * max(V.R, 0)^shininess) * objectColor * lightColor`
//! with `R = reflect(-L, N)`. With [`LightSpace::World`] the light position is used
//! untransformed against view-space fragments, the shipped code's bug.

use super::{lane_columns, view_position_rows, TermsOff};
use crate::lane::{pow, Lane, V3};
use crate::pipeline::vertex::Derived;
use crate::pipeline::{Fragment, FragmentShader};
use crate::scene::{LightSpace, Scene};
use glam::{Mat3, Mat4, Vec3, Vec4};

/// Uniforms of cloud_light.vert.
pub struct CloudVertexUniforms {
    pub view: Mat4,
    pub proj: Mat4,
    pub normal_matrix: Mat3,
}

/// Varyings of cloud_light.vert.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CloudVaryings {
    pub view_pos: Vec3,
    pub view_normal: Vec3,
}

impl CloudVaryings {
    /// Varyings in slice order: view normal, view position.
    pub const COUNT: usize = 6;
    /// Those a vertex buffer stores when it derives the view position from the clip position
    /// ([`derived_varyings`]): the normal.
    pub const NORMAL: usize = 3;

    /// The first `out.len()` varyings in slice order ([`Self::COUNT`] or [`Self::NORMAL`]).
    pub fn write(&self, out: &mut [f32]) {
        let all = [self.view_normal.to_array(), self.view_pos.to_array()];
        for (o, v) in out.iter_mut().zip(all.as_flattened()) {
            *o = *v;
        }
    }

    pub fn read(v: &[f32]) -> Self {
        CloudVaryings {
            view_normal: Vec3::new(v[0], v[1], v[2]),
            view_pos: Vec3::new(v[3], v[4], v[5]),
        }
    }
}

/// The varyings after [`CloudVaryings::NORMAL`] as affine functions of the clip position:
/// the view position ([`view_position_rows`]), rounded once from f64. For the opaque Phong
/// clouds, which shade each pixel once and read no derivatives, evaluating the position per
/// pixel costs less than storing it per vertex.
pub fn derived_varyings(proj: Mat4) -> Derived {
    Derived::new(&view_position_rows(proj).map(|(c, o)| (c.as_vec4(), o as f32)))
}

/// cloud_light.vert `main`.
pub fn cloud_vertex(u: &CloudVertexUniforms, pos: Vec3, normal: Vec3) -> (Vec4, CloudVaryings) {
    let view_pos = u.view.transform_point3(pos);
    (
        u.proj * view_pos.extend(1.0),
        CloudVaryings {
            view_pos,
            view_normal: u.normal_matrix * normal,
        },
    )
}

/// Uniforms of cloud_light.frag.
#[derive(Clone, Debug)]
pub struct CloudFragmentUniforms {
    /// The light position as the shader receives it (see [`LightSpace`]).
    pub light_pos: Vec3,
    pub light_color: Vec3,
    pub color: Vec3,
    pub ambient: f32,
    pub specular: f32,
    pub shininess: f32,
    /// Terms switched off (bits of [`TERMS`]); none by default.
    pub off: TermsOff,
}

/// The switchable terms of cloud_light.frag: name and bit of [`TermsOff`].
pub const TERMS: &[(&str, u32)] = &[
    ("ambient", AMBIENT),
    ("diffuse", DIFFUSE),
    ("specular", SPECULAR),
];
pub const AMBIENT: u32 = 1;
pub const DIFFUSE: u32 = 2;
pub const SPECULAR: u32 = 4;

impl CloudFragmentUniforms {
    pub fn new(scene: &Scene, view: Mat4) -> Self {
        let c = &scene.clouds;
        let world = Vec3::from(scene.light.position);
        CloudFragmentUniforms {
            light_pos: match c.light_space {
                LightSpace::World => world,
                LightSpace::View => view.transform_point3(world),
            },
            light_color: Vec3::from(scene.light.color),
            color: Vec3::from(c.color),
            ambient: c.ambient,
            specular: c.specular,
            shininess: c.shininess,
            off: TermsOff::default(),
        }
    }
}

/// The three Phong terms (before the colour product).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudTerms {
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
}

/// The Phong terms in any lanes: the one copy of the formula ([`cloud_terms`] runs it on one
/// lane, [`FragmentShader::shade_many`] on eight).
#[inline(always)]
pub fn cloud_terms_lanes<L: Lane>(
    u: &CloudFragmentUniforms,
    pos: V3<L>,
    normal: V3<L>,
) -> (L, L, L) {
    let c = L::splat;
    let n = normal.normalize_or_zero();
    let l = (V3::splat(u.light_pos) - pos).normalize_or_zero();
    let view = (-pos).normalize_or_zero();
    // reflect(-l, n) = i - 2 dot(n, i) n
    let i = -l;
    let r = i - n.scale(c(2.0) * n.dot(i));
    let off = u.off;
    (
        c(if off.on(AMBIENT) { u.ambient } else { 0.0 }),
        if off.on(DIFFUSE) {
            n.dot(l).max(c(0.0))
        } else {
            c(0.0)
        },
        if off.on(SPECULAR) {
            c(u.specular) * pow(view.dot(r).max(c(0.0)), u.shininess)
        } else {
            c(0.0)
        },
    )
}

pub fn cloud_terms(u: &CloudFragmentUniforms, v: &CloudVaryings) -> CloudTerms {
    let (ambient, diffuse, specular) =
        cloud_terms_lanes(u, V3::splat(v.view_pos), V3::splat(v.view_normal));
    CloudTerms {
        ambient,
        diffuse,
        specular,
    }
}

/// cloud_light.frag `main` in any lanes.
#[inline(always)]
fn cloud_fragment_lanes<L: Lane>(u: &CloudFragmentUniforms, pos: V3<L>, normal: V3<L>) -> V3<L> {
    let (a, d, s) = cloud_terms_lanes(u, pos, normal);
    V3::splat(u.color)
        .scale(a + d + s)
        .times(V3::splat(u.light_color))
}

/// cloud_light.frag `main`.
pub fn cloud_fragment(u: &CloudFragmentUniforms, v: &CloudVaryings) -> Vec3 {
    cloud_fragment_lanes(u, V3::<f32>::splat(v.view_pos), V3::splat(v.view_normal)).lane(0)
}

/// cloud_light.frag for fragments in lanes of `L::LANES` (the last group padded with its first
/// fragment), into `out`.
#[inline(always)]
fn cloud_many_lanes<L: Lane>(u: &CloudFragmentUniforms, frags: &[Fragment], out: &mut [Vec3]) {
    for (fs, os) in frags.chunks(L::LANES).zip(out.chunks_mut(L::LANES)) {
        let [n0, n1, n2, p0, p1, p2] =
            lane_columns::<L, { CloudVaryings::COUNT }>(fs, |f| f.var).map(L::from_array);
        let rgb = cloud_fragment_lanes(u, V3::new(p0, p1, p2), V3::new(n0, n1, n2));
        for (k, o) in os.iter_mut().enumerate() {
            *o = rgb.lane(k);
        }
    }
}

crate::lane::simd_kernel! {
    /// cloud_light.frag for up to [`BATCH`](crate::pipeline::BATCH) fragments, eight lanes at
    /// once.
    fn cloud_fragment_many(u: &CloudFragmentUniforms, frags: &[Fragment], out: &mut [Vec3])
        => cloud_many_lanes
}

impl FragmentShader for CloudFragmentUniforms {
    fn name(&self) -> &'static str {
        "cloud_light.frag"
    }

    fn shade(&self, f: &Fragment) -> Vec3 {
        cloud_fragment(self, &CloudVaryings::read(f.var))
    }

    fn shade_many(&self, frags: &[Fragment], out: &mut [Vec3]) {
        cloud_fragment_many(self, frags, out);
    }

    fn uses_derivatives(&self) -> bool {
        false
    }
}
