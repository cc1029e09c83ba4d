//! ocean.frag: Blinn-Phong, Fresnel, depth colour, crest foam (fbm), steepness foam (from
//! derivatives of the wave height) and fog, all in view space (SCENE.md, "Ocean fragment
//! shader"). [`ShadingModel::Report`] is the report's section C.3 variant.
//!
//! [`ocean_terms`] computes each term on its own, so tests and the profiler can look at
//! them one by one; [`ocean_fragment`] combines them exactly as the GLSL does.

use super::{mix, mix3, smoothstep, TermsOff};
use crate::noise::{fbm, HashMode, FRAGMENT_HASH};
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

/// The terms of ocean.frag; `dh` is `(dFdx(waveHeight), dFdy(waveHeight))`.
pub fn ocean_terms(u: &OceanFragmentUniforms, v: &OceanVaryings, dh: Vec2) -> OceanTerms {
    let pos = v.view_pos;
    let n = v.view_normal.normalize_or_zero();
    let view = (-pos).normalize_or_zero();
    let l = (u.light_pos - pos).normalize_or_zero();
    let h = (l + view).normalize_or_zero();
    let dist = pos.length();
    let df = match u.model {
        ShadingModel::Shipped => 1.0,
        ShadingModel::Report => 1.0 - smoothstep(u.distance[0], u.distance[1], dist),
    };

    let off = u.off;
    let ambient = u.ambient * u.light_color * df;
    let diffuse = if off.on(DIFFUSE) {
        n.dot(l).max(0.0) * u.light_color
    } else {
        Vec3::ZERO
    };
    let specular = if off.on(SPECULAR) {
        u.specular * n.dot(h).max(0.0).powf(u.shininess) * u.light_color * df
    } else {
        Vec3::ZERO
    };
    let fresnel = if off.on(FRESNEL) {
        mix(
            u.fresnel[0],
            u.fresnel[1],
            (1.0 - n.dot(view).max(0.0)).powi(4),
        ) * df
    } else {
        0.0
    };

    let (mut flash_diffuse, mut flash_specular) = (Vec3::ZERO, Vec3::ZERO);
    if let (Some(f), true) = (&u.flash, off.on(FLASH)) {
        // Lit like the main light, by the flash's own direction and falloff.
        let (c, lf) = f.sea_light(pos);
        let hf = (lf + view).normalize_or_zero();
        flash_diffuse = n.dot(lf).max(0.0) * c;
        flash_specular = u.specular * n.dot(hf).max(0.0).powf(u.shininess) * c;
    }

    let mut water = if off.on(DEPTH_COLOUR) {
        let depth_factor = ((v.wave_height + 25.0) / 50.0).clamp(0.0, 1.0);
        mix3(u.deep, u.shallow, depth_factor)
    } else {
        u.deep
    };
    if u.model == ShadingModel::Report {
        water = mix3(water, u.fog_color, u.far_mute * (1.0 - df));
    }

    let mut crest_foam = 0.0;
    let mut streaks = 0.0;
    if u.foam_model == FoamModel::Streaks {
        if off.on(STREAK_FOAM) {
            streaks = streak_foam(&u.streaks, u.hash, u.time, v);
        }
    } else if v.wave_height > u.crest_height && off.on(CREST_FOAM) {
        let p = Vec2::new(pos.x, pos.z) * u.noise_scale + Vec2::splat(u.noise_speed * u.time);
        crest_foam = (v.wave_height - u.crest_height) / u.crest_range
            * fbm(u.hash, FRAGMENT_HASH, p)
            * u.crest_strength;
    }
    let steepness = 0.5 * dh.length();
    let mut foam = crest_foam.max(streaks);
    if u.foam_model == FoamModel::Shipped
        && steepness > u.steepness_threshold
        && off.on(STEEPNESS_FOAM)
    {
        foam = foam.max((steepness - u.steepness_threshold) * u.steepness_gain);
    }
    let foam = foam.clamp(0.0, u.foam_max);
    let fog = if off.on(FOG) {
        (dist * u.fog_density * u.fog_scale).clamp(0.0, u.fog_max)
    } else {
        0.0
    };
    OceanTerms {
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

/// Streaky foam: `strength * smoothstep(slope, 1 - N.y) * smoothstep(height, h) *
/// smoothstep(noise, fbm(q))`, with N the world-space normal and `q` the world position in
/// wind coordinates, `(along * scale[0] - speed * t, across * scale[1])`: much finer across
/// the wind than along it, so the noise makes streaks, and drifting downwind.
pub fn streak_foam(s: &StreakUniforms, hash: HashMode, time: f32, v: &OceanVaryings) -> f32 {
    let n = (Mat3::from_mat4(s.inv_view) * v.view_normal).normalize_or_zero();
    let world = s.inv_view.transform_point3(v.view_pos);
    let slope = smoothstep(s.slope[0], s.slope[1], 1.0 - n.y);
    let crest = smoothstep(s.height[0], s.height[1], v.wave_height);
    if slope * crest == 0.0 {
        return 0.0;
    }
    let p = Vec2::new(world.x, world.z);
    let d = s.direction;
    let along = p.dot(d);
    let across = p.dot(Vec2::new(-d.y, d.x));
    let q = Vec2::new(along * s.scale[0] - s.speed * time, across * s.scale[1]);
    let streak = smoothstep(s.noise[0], s.noise[1], fbm(hash, FRAGMENT_HASH, q));
    s.strength * slope * crest * streak
}

/// Combines the terms as ocean.frag's `main` does.
pub fn combine(u: &OceanFragmentUniforms, t: &OceanTerms) -> Vec3 {
    let lit = if u.flash.is_some() {
        t.water * (t.ambient + t.diffuse + t.flash_diffuse) + t.specular + t.flash_specular
    } else {
        t.water * (t.ambient + t.diffuse) + t.specular
    };
    let lit = mix3(lit, u.sky, u.sky_mix * t.fresnel);
    let color = mix3(lit, u.foam_color, t.foam);
    mix3(color, u.fog_color, t.fog)
}

/// ocean.frag `main`.
pub fn ocean_fragment(u: &OceanFragmentUniforms, v: &OceanVaryings, dh: Vec2) -> Vec3 {
    combine(u, &ocean_terms(u, v, dh))
}

impl FragmentShader for OceanFragmentUniforms {
    fn name(&self) -> &'static str {
        "ocean.frag"
    }

    fn shade(&self, f: &Fragment) -> Vec3 {
        let v = OceanVaryings::read(f.var);
        ocean_fragment(self, &v, Vec2::new(f.ddx[6], f.ddy[6]))
    }
}
