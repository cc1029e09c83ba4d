//! Range checks: one message per failure, naming the field and the allowed range.

use super::Scene;
use crate::Error;

/// Most samples a frame may hold (its visibility buffer is 8 bytes a sample: 2 GiB).
const MAX_SAMPLES: u64 = 1 << 28;
/// Largest frame: 16384 per side and at most this many pixels in all.
pub const MAX_PIXELS: u64 = 100_000_000;

fn int_in(field: &str, v: u64, lo: u64, hi: u64) -> Result<(), Error> {
    if v < lo || v > hi {
        return Err(Error::Scene(format!(
            "{field} must be in {lo}..={hi}, got {v}"
        )));
    }
    Ok(())
}

fn float_in(field: &str, v: f32, lo: f32, hi: f32) -> Result<(), Error> {
    if !(v.is_finite() && v >= lo && v <= hi) {
        return Err(Error::Scene(format!(
            "{field} must be in {lo}..={hi}, got {v}"
        )));
    }
    Ok(())
}

fn floats_in(field: &str, v: &[f32], lo: f32, hi: f32) -> Result<(), Error> {
    for (i, x) in v.iter().enumerate() {
        float_in(&format!("{field}[{i}]"), *x, lo, hi)?;
    }
    Ok(())
}

/// A `[lo, hi]` range field: both within bounds and `lo <= hi`.
fn range_in(field: &str, v: [f32; 2], lo: f32, hi: f32) -> Result<(), Error> {
    floats_in(field, &v, lo, hi)?;
    if v[0] > v[1] {
        return Err(Error::Scene(format!(
            "{field} must be [low, high] with low <= high, got [{}, {}]",
            v[0], v[1]
        )));
    }
    Ok(())
}

const BIG: f32 = 1.0e6;

impl Scene {
    /// Checks every value; the first failure is returned.
    pub fn validate(&self) -> Result<(), Error> {
        float_in("time", self.time, -1.0e5, 1.0e5)?;

        let f = &self.frame;
        int_in("frame.width", f.width as u64, 1, 16384)?;
        int_in("frame.height", f.height as u64, 1, 16384)?;
        let px = f.width as u64 * f.height as u64;
        if px > MAX_PIXELS {
            return Err(Error::Scene(format!(
                "frame.width x frame.height must be at most {MAX_PIXELS} pixels, got {}x{} = {px}",
                f.width, f.height
            )));
        }
        if ![1, 2, 4, 8, 16].contains(&f.samples) {
            return Err(Error::Scene(format!(
                "frame.samples must be 1, 2, 4, 8 or 16, got {}",
                f.samples
            )));
        }
        int_in("frame.supersample", f.supersample as u64, 1, 16)?;
        let k2 = (f.supersample as u64).pow(2);
        if px * k2 > MAX_PIXELS {
            return Err(Error::Scene(format!(
                "frame.width x frame.height x frame.supersample^2 must be at most {MAX_PIXELS} \
                 pixels, got {}x{}x{}^2 = {}",
                f.width,
                f.height,
                f.supersample,
                px * k2
            )));
        }
        let px = px * k2;
        if px * f.samples as u64 > MAX_SAMPLES {
            return Err(Error::Scene(format!(
                "frame.width x frame.height x frame.supersample^2 x frame.samples must be at \
                 most {MAX_SAMPLES} samples (8 bytes each), got {}x{}x{}^2x{} = {}",
                f.width,
                f.height,
                f.supersample,
                f.samples,
                px * f.samples as u64
            )));
        }

        let c = &self.camera;
        floats_in("camera.eye", &c.eye, -BIG, BIG)?;
        floats_in("camera.target", &c.target, -BIG, BIG)?;
        floats_in("camera.up", &c.up, -BIG, BIG)?;
        float_in("camera.fov_y", c.fov_y, 1.0, 179.0)?;
        float_in("camera.near", c.near, 1.0e-4, BIG)?;
        float_in("camera.far", c.far, 1.0e-3, 1.0e7)?;
        if c.far <= c.near {
            return Err(Error::Scene(format!(
                "camera.far must be greater than camera.near ({}), got {}",
                c.near, c.far
            )));
        }
        let fwd = glam::Vec3::from(c.target) - glam::Vec3::from(c.eye);
        if fwd.length() < 1.0e-6 {
            return Err(Error::Scene(
                "camera.target must differ from camera.eye".into(),
            ));
        }
        if fwd.normalize().cross(glam::Vec3::from(c.up)).length() < 1.0e-6 {
            return Err(Error::Scene(
                "camera.up must not be parallel to the view direction (camera.target - camera.eye)"
                    .into(),
            ));
        }

        let o = &self.ocean;
        int_in("ocean.n", o.n as u64, 2, 8192)?;
        float_in("ocean.l", o.l, 1.0e-3, 1.0e6)?;
        float_in("ocean.t0", o.t0, -1.0e5, 1.0e5)?;
        float_in("ocean.chop", o.chop, 0.0, 100.0)?;
        float_in("ocean.lod", o.lod, 0.0, 64.0)?;
        floats_in("ocean.height_mod", &o.height_mod, -100.0, 100.0)?;

        let w = &self.waves;
        int_in("waves.amplitude (count)", w.amplitude.len() as u64, 0, 16)?;
        for (name, len) in [
            ("waves.wavelength", w.wavelength.len()),
            ("waves.speed", w.speed.len()),
            ("waves.direction", w.direction.len()),
        ] {
            if len != w.amplitude.len() {
                return Err(Error::Scene(format!(
                    "{name} must have as many entries as waves.amplitude ({}), got {len}",
                    w.amplitude.len()
                )));
            }
        }
        floats_in("waves.amplitude", &w.amplitude, 0.0, 1000.0)?;
        floats_in("waves.wavelength", &w.wavelength, 0.01, 1.0e5)?;
        floats_in("waves.speed", &w.speed, -1000.0, 1000.0)?;
        for (i, d) in w.direction.iter().enumerate() {
            floats_in(&format!("waves.direction[{i}]"), d, -1000.0, 1000.0)?;
            if d[0].hypot(d[1]) < 1.0e-6 {
                return Err(Error::Scene(format!(
                    "waves.direction[{i}] must not be the zero vector"
                )));
            }
        }

        let l = &self.light;
        floats_in("light.position", &l.position, -BIG, BIG)?;
        floats_in("light.color", &l.color, 0.0, 100.0)?;

        let wa = &self.water;
        floats_in("water.deep", &wa.deep, 0.0, 1.0)?;
        floats_in("water.shallow", &wa.shallow, 0.0, 1.0)?;
        floats_in("water.sky", &wa.sky, 0.0, 1.0)?;
        float_in("water.ambient", wa.ambient, 0.0, 10.0)?;
        float_in("water.specular", wa.specular, 0.0, 100.0)?;
        float_in("water.shininess", wa.shininess, 0.0, 10000.0)?;
        floats_in("water.fresnel", &wa.fresnel, 0.0, 1.0)?;
        float_in("water.sky_mix", wa.sky_mix, 0.0, 1.0)?;
        range_in("water.distance", wa.distance, 0.0, 1.0e7)?;
        float_in("water.far_mute", wa.far_mute, 0.0, 1.0)?;

        let fo = &self.foam;
        floats_in("foam.color", &fo.color, 0.0, 1.0)?;
        float_in("foam.crest_height", fo.crest_height, -1.0e4, 1.0e4)?;
        float_in("foam.crest_range", fo.crest_range, 1.0e-3, 1.0e4)?;
        float_in("foam.crest_strength", fo.crest_strength, 0.0, 100.0)?;
        float_in("foam.noise_scale", fo.noise_scale, 0.0, 1000.0)?;
        float_in("foam.noise_speed", fo.noise_speed, -1000.0, 1000.0)?;
        float_in(
            "foam.steepness_threshold",
            fo.steepness_threshold,
            0.0,
            1.0e4,
        )?;
        float_in("foam.steepness_gain", fo.steepness_gain, 0.0, 1.0e4)?;
        float_in("foam.max", fo.max, 0.0, 1.0)?;
        let st = &fo.streaks;
        range_in("foam.streaks.slope", st.slope, -1.0, 2.0)?;
        range_in("foam.streaks.height", st.height, -1.0e4, 1.0e4)?;
        range_in("foam.streaks.noise", st.noise, -1.0, 2.0)?;
        floats_in("foam.streaks.scale", &st.scale, 0.0, 1000.0)?;
        floats_in("foam.streaks.direction", &st.direction, -1.0, 1.0)?;
        if st.direction[0] == 0.0 && st.direction[1] == 0.0 {
            return Err(Error::Scene(
                "foam.streaks.direction must not be [0, 0]".into(),
            ));
        }
        float_in("foam.streaks.speed", st.speed, -1000.0, 1000.0)?;
        float_in("foam.streaks.strength", st.strength, 0.0, 10.0)?;

        let fg = &self.fog;
        floats_in("fog.color", &fg.color, 0.0, 1.0)?;
        float_in("fog.density", fg.density, 0.0, 10.0)?;
        float_in("fog.scale", fg.scale, 0.0, 1.0e4)?;
        float_in("fog.max", fg.max, 0.0, 1.0)?;

        let li = &self.lightning;
        floats_in("lightning.start", &li.start, -BIG, BIG)?;
        floats_in("lightning.end", &li.end, -BIG, BIG)?;
        float_in("lightning.at", li.at, -1.0e5, 1.0e5)?;
        float_in("lightning.duration", li.duration, 1.0e-3, 1.0e3)?;
        float_in("lightning.intensity", li.intensity, 0.0, 100.0)?;
        floats_in("lightning.color", &li.color, 0.0, 10.0)?;
        float_in("lightning.width", li.width, 1.0e-3, 1.0e3)?;
        float_in("lightning.cloud_radius", li.cloud_radius, 1.0e-3, 1.0e5)?;
        float_in("lightning.sea_radius", li.sea_radius, 1.0e-3, 1.0e5)?;
        let cl = &self.clouds;
        int_in("clouds.count", cl.count as u64, 0, 10_000)?;
        range_in("clouds.center_x", cl.center_x, -BIG, BIG)?;
        range_in("clouds.center_y", cl.center_y, -BIG, BIG)?;
        range_in("clouds.center_z", cl.center_z, -BIG, BIG)?;
        range_in("clouds.scale", cl.scale, 0.0, 1000.0)?;
        range_in("clouds.core_radius", cl.core_radius, 0.0, 1.0e5)?;
        range_in("clouds.spheres", cl.spheres, 0.0, 200.0)?;
        range_in("clouds.distance", cl.distance, 0.0, 1.0e5)?;
        range_in("clouds.height", cl.height, -1.0e5, 1.0e5)?;
        range_in("clouds.radius", cl.radius, 0.0, 1.0e5)?;
        int_in("clouds.rings", cl.rings as u64, 2, 256)?;
        int_in("clouds.segments", cl.segments as u64, 3, 512)?;
        floats_in("clouds.color", &cl.color, 0.0, 1.0)?;
        float_in("clouds.ambient", cl.ambient, 0.0, 10.0)?;
        float_in("clouds.specular", cl.specular, 0.0, 100.0)?;
        float_in("clouds.shininess", cl.shininess, 0.0, 10000.0)?;
        let r = &cl.report;
        float_in("clouds.report.noise_scale", r.noise_scale, 0.0, 100.0)?;
        int_in("clouds.report.octaves", r.octaves as u64, 1, 8)?;
        range_in("clouds.report.density", r.density, -2.0, 2.0)?;
        floats_in("clouds.report.core_color", &r.core_color, 0.0, 1.0)?;
        floats_in("clouds.report.storm_color", &r.storm_color, 0.0, 1.0)?;
        float_in("clouds.report.rim", r.rim, 0.0, 10.0)?;
        float_in("clouds.report.directional", r.directional, 0.0, 10.0)?;
        range_in("clouds.report.alpha", r.alpha, 0.0, 1.0)?;
        float_in("clouds.report.edge", r.edge, 0.0, 1.0)?;
        let spheres = cl.count as u64 * (cl.spheres[1] as u64 + 1);
        let tris = spheres * 2 * cl.segments as u64 * (cl.rings as u64 - 1);
        if tris > 200_000_000 {
            return Err(Error::Scene(format!(
                "clouds.count x clouds.spheres x clouds.rings x clouds.segments gives up to {tris} triangles; at most 200000000 are allowed"
            )));
        }
        Ok(())
    }
}
