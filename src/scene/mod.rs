//! The scene: every number of a frame, read from TOML.
//!
//! Contract: a [`Scene`] that [`Scene::validate`] accepts renders without panicking. Scene
//! files are layered over a base preset (`base = "storm"` or `"original"`, default `storm`),
//! so a file may hold only the keys it changes; unknown keys are rejected with their full
//! path, and every value is range-checked with a message naming the field and its range.
//!
//! The presets are the commented TOML files beside this module, embedded with
//! `include_str!`: `stormsea scene --preset P` prints the very file the values come from.

mod validate;

use crate::noise::HashMode;
use crate::Error;
use serde::{Deserialize, Serialize};

/// `original`: the shipped GPU path of SCENE.md.
pub const ORIGINAL_TOML: &str = include_str!("original.toml");
/// `storm`: the still the report describes (the default).
pub const STORM_TOML: &str = include_str!("storm.toml");

/// The embedded presets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The GPU path exactly as SCENE.md gives it.
    Original,
    /// The report's storm still (default).
    Storm,
}

impl Preset {
    /// The preset's complete, commented TOML file.
    pub fn toml(self) -> &'static str {
        match self {
            Preset::Original => ORIGINAL_TOML,
            Preset::Storm => STORM_TOML,
        }
    }

    /// The preset as a validated scene.
    pub fn scene(self) -> Scene {
        Scene::from_toml_str(self.toml()).expect("embedded presets are valid")
    }
}

/// Everything one frame needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The preset a file's missing keys come from (only meaningful while loading).
    pub base: Preset,
    /// Shader time `t` in seconds (ocean.vert and ocean.frag).
    pub time: f32,
    pub frame: Frame,
    pub camera: Camera,
    pub background: Background,
    pub noise: Noise,
    pub ocean: Ocean,
    pub waves: Waves,
    pub light: Light,
    pub water: Water,
    pub foam: Foam,
    pub fog: Fog,
    pub clouds: Clouds,
    pub lightning: Lightning,
}

/// A lightning flash (the report's "with more time"): a branching bolt from a cloud to the
/// sea, a light inside the cloud it starts in, and a light on the waves below.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lightning {
    pub enabled: bool,
    /// Where the bolt starts (in a cloud) and where it meets the sea, world space.
    pub start: [f32; 3],
    pub end: [f32; 3],
    /// Seed of the bolt's zigzag and branches.
    pub seed: u64,
    /// Flash moment and length: brightness `intensity * exp(-((time - at) / duration)^2)`.
    pub at: f32,
    pub duration: f32,
    pub intensity: f32,
    pub color: [f32; 3],
    /// Bolt width, world units.
    pub width: f32,
    /// Glow radius in the cloud, and the light's falloff distance on the waves.
    pub cloud_radius: f32,
    pub sea_radius: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// Multisample count: 1, 2, 4, 8 or 16 samples per pixel.
    pub samples: u32,
    /// Supersampling: render `k` times wider and taller, screen-space derivatives scaled
    /// by `k` (so derivative-driven terms see a displayed pixel), then box-filter `k x k`.
    pub supersample: u32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    pub fov_y: f32,
    pub near: f32,
    pub far: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Background {
    /// 8-bit RGB at the top edge.
    pub top: [u8; 3],
    /// 8-bit RGB at the bottom edge.
    pub bottom: [u8; 3],
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    pub hash: HashMode,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ocean {
    /// Vertices per side.
    pub n: u32,
    /// Side length in world units.
    pub l: f32,
    /// The app clock when stage 1 ran on the CPU.
    pub t0: f32,
    /// Scale of both chop terms (stage 1 and stage 2); 1 is SCENE.md.
    pub chop: f32,
    /// Stage-1 height modulation `y *= base + range * ofNoise(0.005x, 0.005z)`.
    pub height_mod: [f32; 2],
    /// Level of detail: far grid rows are left out while the kept rows stay at most this
    /// many pixels apart on screen (flat-sea estimate, [`lod_rows`]); 0 keeps every row.
    ///
    /// [`lod_rows`]: crate::geometry::lod_rows
    pub lod: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waves {
    pub amplitude: Vec<f32>,
    pub wavelength: Vec<f32>,
    pub speed: Vec<f32>,
    /// Directions, not normalized (stage 2 normalizes them after rotation).
    pub direction: Vec<[f32; 2]>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// World-space light position.
    pub position: [f32; 3],
    pub color: [f32; 3],
}

/// How the ocean fragment shader lights the water.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShadingModel {
    /// ocean.frag as shipped.
    Shipped,
    /// The report's section C.3: ambient, specular and Fresnel fade with distance, far water
    /// muted towards the fog colour.
    Report,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Water {
    pub model: ShadingModel,
    pub deep: [f32; 3],
    pub shallow: [f32; 3],
    pub ambient: f32,
    pub specular: f32,
    pub shininess: f32,
    /// Fresnel `mix(f0, f1, (1 - N.V)^4)`.
    pub fresnel: [f32; 2],
    pub sky: [f32; 3],
    /// `lit = mix(lit, sky, sky_mix * fresnel)`.
    pub sky_mix: f32,
    /// Report model: `distanceFactor = 1 - smoothstep(d0, d1, distance)`.
    pub distance: [f32; 2],
    /// Report model: how far water colour goes to the fog colour where distanceFactor is 0.
    pub far_mute: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Foam {
    pub color: [f32; 3],
    /// Crest foam starts above this wave height.
    pub crest_height: f32,
    /// Crest foam ramps over this many units of height.
    pub crest_range: f32,
    pub crest_strength: f32,
    /// fbm of `pos.xz * noise_scale + noise_speed * t`.
    pub noise_scale: f32,
    pub noise_speed: f32,
    pub steepness_threshold: f32,
    pub steepness_gain: f32,
    pub max: f32,
    /// `shipped` (crest threshold and steepness, as ocean.frag) or `streaks` (the report's
    /// proposed fix, below).
    pub model: FoamModel,
    pub streaks: FoamStreaks,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FoamModel {
    Shipped,
    Streaks,
}

/// Streaky foam: slope of the displaced surface times a soft crest height, times fbm noise
/// stretched along the wind and advected with time, each through a soft threshold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoamStreaks {
    /// smoothstep edges on the slope `1 - N.y` (world-space normal).
    pub slope: [f32; 2],
    /// smoothstep edges on the wave height.
    pub height: [f32; 2],
    /// smoothstep edges on the streak noise.
    pub noise: [f32; 2],
    /// Noise frequency along and across the wind (along much lower: streaks).
    pub scale: [f32; 2],
    /// Wind direction (xz) the streaks run along and drift with.
    pub direction: [f32; 2],
    /// Drift along the wind, world units per second.
    pub speed: f32,
    pub strength: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fog {
    pub color: [f32; 3],
    pub density: f32,
    /// `f = clamp(length(pos) * density * scale, 0, max)`; the shipped code has 0.01.
    pub scale: f32,
    pub max: f32,
}

/// Which space the cloud shader takes the light position in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightSpace {
    /// The shipped bug: the world-space position used against view-space fragments.
    World,
    /// Transformed to view space, as intended.
    View,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clouds {
    pub count: u32,
    pub seed: u64,
    pub center_x: [f32; 2],
    pub center_y: [f32; 2],
    pub center_z: [f32; 2],
    pub scale: [f32; 2],
    pub core_radius: [f32; 2],
    /// Extra spheres per cloud: `int(U(lo, hi))`.
    pub spheres: [f32; 2],
    pub distance: [f32; 2],
    pub height: [f32; 2],
    pub radius: [f32; 2],
    /// UV sphere tessellation: latitude bands and longitude segments.
    pub rings: u32,
    pub segments: u32,
    pub color: [f32; 3],
    pub ambient: f32,
    pub specular: f32,
    pub shininess: f32,
    pub light_space: LightSpace,
    /// Which cloud shader: the shipped Phong one (opaque) or the report's (section C.5,
    /// blended back to front, back faces culled).
    pub model: CloudModel,
    /// Parameters of the report's shader.
    pub report: CloudReport,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CloudModel {
    Phong,
    Report,
}

/// The report's cloud shader (SCENE.md, section C.5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CloudReport {
    /// World-space frequency of the turbulence fbm.
    pub noise_scale: f32,
    /// fbm octaves.
    pub octaves: u32,
    /// smoothstep edges turning turbulence into density.
    pub density: [f32; 2],
    /// Colour of the dense core shadow and of the thin storm grey.
    pub core_color: [f32; 3],
    pub storm_color: [f32; 3],
    /// Rim highlight strength, `(1 - N.V)^3`.
    pub rim: f32,
    /// Directional light term strength, `max(N.L, 0)` with N from dFdx/dFdy of position.
    pub directional: f32,
    /// Alpha from thin to dense.
    pub alpha: [f32; 2],
    /// Silhouette softness: alpha fades as `smoothstep(0, edge, N.V)`, so outlines do not
    /// show the spheres' polygons.
    pub edge: f32,
}

impl Scene {
    /// Parses a complete or partial scene file (layered over its `base` preset) and validates it.
    pub fn from_toml_str(text: &str) -> Result<Scene, Error> {
        Self::from_toml_with_overrides(text, &[])
    }

    /// Like [`Scene::from_toml_str`], then applies `key.path=value` overrides in order.
    pub fn from_toml_with_overrides(text: &str, sets: &[String]) -> Result<Scene, Error> {
        let user: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            // One line: the message and where, not toml's multi-line snippet.
            let at = e.span().map(|s| line_col(text, s.start));
            let msg = e.message().trim().replace('\n', "; ");
            Error::Scene(match at {
                Some((l, c)) => format!("malformed TOML at line {l}, column {c}: {msg}"),
                None => format!("malformed TOML: {msg}"),
            })
        })?;
        let mut table = layer_over_base(user)?;
        for set in sets {
            apply_set(&mut table, set)?;
        }
        // `base` may itself have been overridden; re-layer so its defaults apply.
        let table = layer_over_base(table)?;
        let scene: Scene =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
                let path = e.path().to_string();
                let inner = e.into_inner().message().trim().to_string();
                Error::Scene(format!("{path}: {inner}"))
            })?;
        scene.validate()?;
        Ok(scene)
    }

    /// A preset with `key.path=value` overrides.
    pub fn preset_with_overrides(preset: Preset, sets: &[String]) -> Result<Scene, Error> {
        Self::from_toml_with_overrides(preset.toml(), sets)
    }

    /// The scene as a complete TOML file (no comments; [`Preset::toml`] has the commented one).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("scene serializes")
    }
}

/// 1-based line and column of byte offset `at`.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = text.get(..at).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

fn base_table(preset_name: &toml::Value) -> Result<toml::Table, Error> {
    let text = match preset_name.as_str() {
        Some("storm") => STORM_TOML,
        Some("original") => ORIGINAL_TOML,
        _ => {
            return Err(Error::Scene(format!(
                "base must be \"storm\" or \"original\", got {preset_name}"
            )))
        }
    };
    Ok(text.parse().expect("embedded presets are valid TOML"))
}

fn layer_over_base(user: toml::Table) -> Result<toml::Table, Error> {
    let name = user
        .get("base")
        .cloned()
        .unwrap_or_else(|| toml::Value::String("storm".into()));
    let mut base = base_table(&name)?;
    merge(&mut base, user);
    Ok(base)
}

/// Deep merge: tables merge key by key, anything else replaces.
fn merge(into: &mut toml::Table, from: toml::Table) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// Applies one `key.path=value` override; the value is read as a TOML value, or as a bare
/// string when it is not one (so `noise.hash=integer` works without quotes).
pub fn apply_set(table: &mut toml::Table, set: &str) -> Result<(), Error> {
    let (path, raw) = set
        .split_once('=')
        .ok_or_else(|| Error::Scene(format!("--set {set:?}: expected key.path=value")))?;
    let path = path.trim();
    let raw = raw.trim();
    let keys: Vec<&str> = path.split('.').collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(Error::Scene(format!(
            "--set {set:?}: empty key in {path:?}"
        )));
    }
    let value = parse_value(raw);
    let mut cur = table;
    for (i, key) in keys.iter().enumerate() {
        if i + 1 == keys.len() {
            cur.insert(key.to_string(), value);
            return Ok(());
        }
        let entry = cur
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(Error::Scene(format!(
                    "--set {set:?}: {} is not a table",
                    keys[..=i].join(".")
                )))
            }
        };
    }
    Ok(())
}

fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(raw.into())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}
