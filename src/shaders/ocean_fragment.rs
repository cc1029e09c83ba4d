//! ocean.frag: Blinn-Phong, Fresnel, depth colour, crest foam (fbm), steepness foam (from
//! derivatives of the wave height) and fog, all in view space (SCENE.md, "Ocean fragment
//! shader"). [`ShadingModel::Report`] is the report's section C.3 variant.
//!
//! [`ocean_terms`] computes each term on its own, so tests and the profiler can look at
//! them one by one; [`ocean_fragment`] combines them exactly as the GLSL does.

use super::{clamp, lane_columns, mix, smoothstep, TermsOff};
use crate::lane::{pow, Lane, V2, V3};
use crate::noise::{fbm_run, HashMode, FRAGMENT_HASH};
use crate::pipeline::{Fragment, FragmentShader};
use crate::scene::{FoamModel, Scene, ShadingModel};
use glam::{Mat3, Mat4, Vec2, Vec3};

use super::lightning::Flash;
use super::ocean_vertex::OceanVaryings;

/// Uniforms of ocean.frag.
#[derive(Clone, Debug)]
pub struct OceanFragmentUniforms {
    pub model: ShadingModel,
    /// Light position in view space.
    pub light_pos: Vec3,
    pub light_color: Vec3,
    pub deep: Vec3,
    pub shallow: Vec3,
    pub ambient: f32,
    pub specular: f32,
    pub shininess: f32,
    pub fresnel: [f32; 2],
    pub sky: Vec3,
    pub sky_mix: f32,
    pub distance: [f32; 2],
    pub far_mute: f32,
    pub foam_color: Vec3,
    pub crest_height: f32,
    pub crest_range: f32,
    pub crest_strength: f32,
    pub noise_scale: f32,
    pub noise_speed: f32,
    pub steepness_threshold: f32,
    pub steepness_gain: f32,
    pub foam_max: f32,
    pub fog_color: Vec3,
    pub fog_density: f32,
    pub fog_scale: f32,
    pub fog_max: f32,
    pub time: f32,
    pub hash: HashMode,
    pub foam_model: FoamModel,
    /// Streaky foam ([`FoamModel::Streaks`]).
    pub streaks: StreakUniforms,
    /// A lightning flash lighting the waves, if any.
    pub flash: Option<Flash>,
    /// Terms switched off (bits of [`TERMS`]); none by default.
    pub off: TermsOff,
}

/// The switchable terms of ocean.frag: name and bit of [`TermsOff`].
pub const TERMS: &[(&str, u32)] = &[
    ("diffuse", DIFFUSE),
    ("specular", SPECULAR),
    ("fresnel", FRESNEL),
    ("depth colour", DEPTH_COLOUR),
    ("crest foam", CREST_FOAM),
    ("steepness foam", STEEPNESS_FOAM),
    ("streak foam", STREAK_FOAM),
    ("fog", FOG),
    ("flash", FLASH),
];
pub const DIFFUSE: u32 = 1;
pub const SPECULAR: u32 = 2;
pub const FRESNEL: u32 = 4;
pub const DEPTH_COLOUR: u32 = 8;
pub const CREST_FOAM: u32 = 16;
pub const STEEPNESS_FOAM: u32 = 32;
pub const STREAK_FOAM: u32 = 64;
pub const FOG: u32 = 128;
pub const FLASH: u32 = 256;

impl OceanFragmentUniforms {
    /// Whether switching `bit` off can change this scene's image (terms of a foam model
    /// or a flash the scene does not use cannot).
    pub fn uses(&self, bit: u32) -> bool {
        match bit {
            CREST_FOAM | STEEPNESS_FOAM => self.foam_model == FoamModel::Shipped,
            STREAK_FOAM => self.foam_model == FoamModel::Streaks,
            FLASH => self.flash.is_some(),
            _ => true,
        }
    }
}

/// Uniforms of the streaky foam.
#[derive(Clone, Debug)]
pub struct StreakUniforms {
    /// View to world rotation, for the world-space normal and position.
    pub inv_view: Mat4,
    pub slope: [f32; 2],
    pub height: [f32; 2],
    pub noise: [f32; 2],
    pub scale: [f32; 2],
    /// Unit wind direction (xz).
    pub direction: Vec2,
    pub speed: f32,
    pub strength: f32,
}

impl OceanFragmentUniforms {
    pub fn new(scene: &Scene, view: Mat4) -> Self {
        let (w, f, g) = (&scene.water, &scene.foam, &scene.fog);
        OceanFragmentUniforms {
            model: w.model,
            light_pos: view.transform_point3(Vec3::from(scene.light.position)),
            light_color: Vec3::from(scene.light.color),
            deep: Vec3::from(w.deep),
            shallow: Vec3::from(w.shallow),
            ambient: w.ambient,
            specular: w.specular,
            shininess: w.shininess,
            fresnel: w.fresnel,
            sky: Vec3::from(w.sky),
            sky_mix: w.sky_mix,
            distance: w.distance,
            far_mute: w.far_mute,
            foam_color: Vec3::from(f.color),
            crest_height: f.crest_height,
            crest_range: f.crest_range,
            crest_strength: f.crest_strength,
            noise_scale: f.noise_scale,
            noise_speed: f.noise_speed,
            steepness_threshold: f.steepness_threshold,
            steepness_gain: f.steepness_gain,
            foam_max: f.max,
            fog_color: Vec3::from(g.color),
            fog_density: g.density,
            fog_scale: g.scale,
            fog_max: g.max,
            time: scene.time,
            off: TermsOff::default(),
            hash: scene.noise.hash,
            foam_model: f.model,
            flash: Flash::new(scene, view),
            streaks: {
                let st = &f.streaks;
                StreakUniforms {
                    inv_view: view.inverse(),
                    slope: st.slope,
                    height: st.height,
                    noise: st.noise,
                    scale: st.scale,
                    direction: Vec2::from(st.direction).normalize(),
                    speed: st.speed,
                    strength: st.strength,
                }
            },
        }
    }
}

/// Every term of ocean.frag at one fragment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OceanTerms {
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub fresnel: f32,
    /// 1 in the shipped model; `1 - smoothstep(d0, d1, |pos|)` in the report model.
    pub distance_factor: f32,
    /// Depth colour (after far muting in the report model).
    pub water: Vec3,
    pub crest_foam: f32,
    pub steepness: f32,
    /// Streaky foam (0 in the shipped foam model).
    pub streaks: f32,
    /// The lightning flash's diffuse and specular light (0 without a flash).
    pub flash_diffuse: Vec3,
    pub flash_specular: Vec3,
    /// Final foam amount after both foam terms and the clamp.
    pub foam: f32,
    pub fog: f32,
}

/// [`OceanVaryings`] in lanes.
#[derive(Clone, Copy, Debug)]
pub struct VaryingLanes<L> {
    pub view_pos: V3<L>,
    pub view_normal: V3<L>,
    pub wave_height: L,
}

/// [`OceanTerms`] in lanes.
#[derive(Clone, Copy, Debug)]
pub struct TermLanes<L> {
    pub ambient: V3<L>,
    pub diffuse: V3<L>,
    pub specular: V3<L>,
    pub fresnel: L,
    pub distance_factor: L,
    pub water: V3<L>,
    pub crest_foam: L,
    pub steepness: L,
    pub streaks: L,
    pub flash_diffuse: V3<L>,
    pub flash_specular: V3<L>,
    pub foam: L,
    pub fog: L,
}

/// ocean.frag's `fbm(x, y)` in the lanes where `on`, 0 elsewhere: the noise the shader only
/// needs on some fragments, the lanes that need it as one run ([`fbm_run`]: neighbouring
/// fragments share the coarse octaves' corner hashes).
#[inline(always)]
fn fbm_where<L: Lane>(on: L, x: L, y: L, hash: HashMode) -> L {
    let (on, x, y) = (on.to_array(), x.to_array(), y.to_array());
    // (16: the widest lanes.)
    let mut points = [Vec2::ZERO; 16];
    let mut lane = [0usize; 16];
    let mut m = 0;
    for k in 0..L::LANES {
        if on.as_ref()[k] != 0.0 {
            (points[m], lane[m]) = (Vec2::new(x.as_ref()[k], y.as_ref()[k]), k);
            m += 1;
        }
    }
    let mut noise = [0.0; 16];
    fbm_run(hash, FRAGMENT_HASH, &points[..m], &mut noise[..m]);
    let mut out = L::Array::default();
    for (&k, &v) in lane[..m].iter().zip(&noise) {
        out.as_mut()[k] = v;
    }
    L::from_array(out)
}

/// The terms of ocean.frag in any lanes: the one copy of the shader's formula ([`ocean_terms`]
/// runs it on one lane, [`FragmentShader::shade_many`] on eight). `dh` is
/// `(dFdx(waveHeight), dFdy(waveHeight))`.
#[inline(always)]
pub fn ocean_terms_lanes<L: Lane>(
    u: &OceanFragmentUniforms,
    v: &VaryingLanes<L>,
    dh: V2<L>,
) -> TermLanes<L> {
    let c = L::splat;
    let zero = V3::splat(Vec3::ZERO);
    let pos = v.view_pos;
    let n = v.view_normal.normalize_or_zero();
    let view = (-pos).normalize_or_zero();
    let l = (V3::splat(u.light_pos) - pos).normalize_or_zero();
    let h = (l + view).normalize_or_zero();
    let dist = pos.length();
    let df = match u.model {
        ShadingModel::Shipped => c(1.0),
        ShadingModel::Report => c(1.0) - smoothstep(u.distance[0], u.distance[1], dist),
    };

    let off = u.off;
    let light = V3::splat(u.light_color);
    let ambient = V3::splat(u.ambient * u.light_color).scale(df);
    let diffuse = if off.on(DIFFUSE) {
        light.scale(n.dot(l).max(c(0.0)))
    } else {
        zero
    };
    let specular = if off.on(SPECULAR) {
        light
            .scale(c(u.specular) * pow(n.dot(h).max(c(0.0)), u.shininess))
            .scale(df)
    } else {
        zero
    };
    let fresnel = if off.on(FRESNEL) {
        let f = c(1.0) - n.dot(view).max(c(0.0));
        let f2 = f * f;
        mix(c(u.fresnel[0]), c(u.fresnel[1]), f2 * f2) * df
    } else {
        c(0.0)
    };

    let (mut flash_diffuse, mut flash_specular) = (zero, zero);
    if let (Some(f), true) = (&u.flash, off.on(FLASH)) {
        // Lit like the main light, by the flash's own direction and falloff.
        let mut dirs = [Vec3::ZERO; 8];
        let col = V3::from_fn(|k| {
            let (col, dir) = f.sea_light(pos.lane(k));
            dirs[k] = dir;
            col
        });
        let lf = V3::from_fn(|k| dirs[k]);
        let hf = (lf + view).normalize_or_zero();
        flash_diffuse = col.scale(n.dot(lf).max(c(0.0)));
        flash_specular = col.scale(c(u.specular) * pow(n.dot(hf).max(c(0.0)), u.shininess));
    }

    let mut water = if off.on(DEPTH_COLOUR) {
        let depth_factor = clamp((v.wave_height + c(25.0)) / c(50.0), 0.0, 1.0);
        V3::splat(u.deep).mix(V3::splat(u.shallow), depth_factor)
    } else {
        V3::splat(u.deep)
    };
    if u.model == ShadingModel::Report {
        water = water.mix(V3::splat(u.fog_color), c(u.far_mute) * (c(1.0) - df));
    }

    let mut crest_foam = c(0.0);
    let mut streaks = c(0.0);
    if u.foam_model == FoamModel::Streaks {
        if off.on(STREAK_FOAM) {
            streaks = streak_foam_lanes(&u.streaks, u.hash, u.time, v);
        }
    } else if off.on(CREST_FOAM) {
        let above = v.wave_height.gt_select(c(u.crest_height), c(1.0), c(0.0));
        let drift = c(u.noise_speed * u.time);
        let (px, pz) = (
            pos.x * c(u.noise_scale) + drift,
            pos.z * c(u.noise_scale) + drift,
        );
        let noise = fbm_where(above, px, pz, u.hash);
        crest_foam = v.wave_height.gt_select(
            c(u.crest_height),
            (v.wave_height - c(u.crest_height)) / c(u.crest_range) * noise * c(u.crest_strength),
            c(0.0),
        );
    }
    let steepness = c(0.5) * dh.dot(dh).sqrt();
    let mut foam = crest_foam.max(streaks);
    if u.foam_model == FoamModel::Shipped && off.on(STEEPNESS_FOAM) {
        let thr = c(u.steepness_threshold);
        foam = steepness.gt_select(thr, foam.max((steepness - thr) * c(u.steepness_gain)), foam);
    }
    let foam = clamp(foam, 0.0, u.foam_max);
    let fog = if off.on(FOG) {
        clamp(dist * c(u.fog_density) * c(u.fog_scale), 0.0, u.fog_max)
    } else {
        c(0.0)
    };
    TermLanes {
        ambient,
        diffuse,
        specular,
        fresnel,
        distance_factor: df,
        water,
        crest_foam,
        steepness,
        streaks,
        flash_diffuse,
        flash_specular,
        foam,
        fog,
    }
}

/// The terms of ocean.frag at one fragment ([`ocean_terms_lanes`] on one lane); `dh` is
/// `(dFdx(waveHeight), dFdy(waveHeight))`.
pub fn ocean_terms(u: &OceanFragmentUniforms, v: &OceanVaryings, dh: Vec2) -> OceanTerms {
    let t = ocean_terms_lanes(u, &one_lane(v), V2::new(dh.x, dh.y));
    let v3 = |v: V3<f32>| v.lane(0);
    OceanTerms {
        ambient: v3(t.ambient),
        diffuse: v3(t.diffuse),
        specular: v3(t.specular),
        fresnel: t.fresnel,
        distance_factor: t.distance_factor,
        water: v3(t.water),
        crest_foam: t.crest_foam,
        steepness: t.steepness,
        streaks: t.streaks,
        flash_diffuse: v3(t.flash_diffuse),
        flash_specular: v3(t.flash_specular),
        foam: t.foam,
        fog: t.fog,
    }
}

fn one_lane(v: &OceanVaryings) -> VaryingLanes<f32> {
    VaryingLanes {
        view_pos: V3::splat(v.view_pos),
        view_normal: V3::splat(v.view_normal),
        wave_height: v.wave_height,
    }
}

/// Streaky foam: `strength * smoothstep(slope, 1 - N.y) * smoothstep(height, h) *
/// smoothstep(noise, fbm(q))`, with N the world-space normal and `q` the world position in
/// wind coordinates, `(along * scale[0] - speed * t, across * scale[1])`: much finer across
/// the wind than along it, so the noise makes streaks, and drifting downwind. In any lanes;
/// the noise runs only where the slope and height terms are not zero.
#[inline(always)]
pub fn streak_foam_lanes<L: Lane>(
    s: &StreakUniforms,
    hash: HashMode,
    time: f32,
    v: &VaryingLanes<L>,
) -> L {
    let c = L::splat;
    let n = V3::transform(Mat3::from_mat4(s.inv_view), v.view_normal).normalize_or_zero();
    let world = V3::transform_point(s.inv_view, v.view_pos);
    let slope = smoothstep(s.slope[0], s.slope[1], c(1.0) - n.y);
    let crest = smoothstep(s.height[0], s.height[1], v.wave_height);
    let gate = slope * crest;
    let d = s.direction;
    let along = world.x * c(d.x) + world.z * c(d.y);
    let across = world.x * c(-d.y) + world.z * c(d.x);
    let (qx, qy) = (
        along * c(s.scale[0]) - c(s.speed * time),
        across * c(s.scale[1]),
    );
    let noise = fbm_where(gate, qx, qy, hash);
    let streak = smoothstep(s.noise[0], s.noise[1], noise);
    let f = c(s.strength) * slope * crest * streak;
    gate.gt_select(c(0.0), f, c(0.0))
}

/// [`streak_foam_lanes`] at one fragment.
pub fn streak_foam(s: &StreakUniforms, hash: HashMode, time: f32, v: &OceanVaryings) -> f32 {
    streak_foam_lanes(s, hash, time, &one_lane(v))
}

/// Combines the terms as ocean.frag's `main` does, in any lanes.
#[inline(always)]
pub fn combine_lanes<L: Lane>(u: &OceanFragmentUniforms, t: &TermLanes<L>) -> V3<L> {
    let lit = if u.flash.is_some() {
        t.water.times(t.ambient + t.diffuse + t.flash_diffuse) + t.specular + t.flash_specular
    } else {
        t.water.times(t.ambient + t.diffuse) + t.specular
    };
    let lit = lit.mix(V3::splat(u.sky), L::splat(u.sky_mix) * t.fresnel);
    let color = lit.mix(V3::splat(u.foam_color), t.foam);
    color.mix(V3::splat(u.fog_color), t.fog)
}

/// Combines the terms as ocean.frag's `main` does.
pub fn combine(u: &OceanFragmentUniforms, t: &OceanTerms) -> Vec3 {
    let t = TermLanes {
        ambient: V3::splat(t.ambient),
        diffuse: V3::splat(t.diffuse),
        specular: V3::splat(t.specular),
        fresnel: t.fresnel,
        distance_factor: t.distance_factor,
        water: V3::splat(t.water),
        crest_foam: t.crest_foam,
        steepness: t.steepness,
        streaks: t.streaks,
        flash_diffuse: V3::splat(t.flash_diffuse),
        flash_specular: V3::splat(t.flash_specular),
        foam: t.foam,
        fog: t.fog,
    };
    combine_lanes(u, &t).lane(0)
}

/// ocean.frag `main`.
pub fn ocean_fragment(u: &OceanFragmentUniforms, v: &OceanVaryings, dh: Vec2) -> Vec3 {
    combine(u, &ocean_terms(u, v, dh))
}

/// ocean.frag `main` for fragments in lanes of `L::LANES` (the last group padded with its
/// first fragment), into `out`.
#[inline(always)]
fn ocean_fragment_lanes<L: Lane>(u: &OceanFragmentUniforms, frags: &[Fragment], out: &mut [Vec3]) {
    for (fs, os) in frags.chunks(L::LANES).zip(out.chunks_mut(L::LANES)) {
        let [n0, n1, n2, p0, p1, p2, h] =
            lane_columns::<L, { OceanVaryings::COUNT }>(fs, |f| f.var).map(L::from_array);
        let v = VaryingLanes {
            view_normal: V3::new(n0, n1, n2),
            view_pos: V3::new(p0, p1, p2),
            wave_height: h,
        };
        let [dx] = lane_columns::<L, 1>(fs, |f| &f.ddx[6..]);
        let [dy] = lane_columns::<L, 1>(fs, |f| &f.ddy[6..]);
        let dh = V2::new(L::from_array(dx), L::from_array(dy));
        let rgb = combine_lanes(u, &ocean_terms_lanes(u, &v, dh));
        for (k, o) in os.iter_mut().enumerate() {
            *o = rgb.lane(k);
        }
    }
}

crate::lane::simd_kernel! {
    /// ocean.frag for up to [`BATCH`](crate::pipeline::BATCH) fragments, eight lanes at once.
    fn ocean_fragment_many(u: &OceanFragmentUniforms, frags: &[Fragment], out: &mut [Vec3])
        => ocean_fragment_lanes
}

impl FragmentShader for OceanFragmentUniforms {
    fn name(&self) -> &'static str {
        "ocean.frag"
    }

    fn shade(&self, f: &Fragment) -> Vec3 {
        let v = OceanVaryings::read(f.var);
        ocean_fragment(self, &v, Vec2::new(f.ddx[6], f.ddy[6]))
    }

    fn shade_many(&self, frags: &[Fragment], out: &mut [Vec3]) {
        ocean_fragment_many(self, frags, out);
    }

    /// Only the shipped steepness foam reads `dFdx`/`dFdy` (of the wave height).
    fn uses_derivatives(&self) -> bool {
        self.foam_model == FoamModel::Shipped && self.off.on(STEEPNESS_FOAM)
    }
}
