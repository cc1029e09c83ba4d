//! ocean.vert: stage 2 of the displacement, every frame at time `t` (SCENE.md, "Displacement,
//! stage 2"), with its analytic normal.
//!
//! Input is the stage-1 position `p`; positions and noise use `p` itself, so heights add up.
//! Every `smoothNoise` call site gets its own [`Lattice`] over the range the grid can reach,
//! which returns the same bits as hashing directly but costs no `sin`.

use crate::math::sin_cos_small;
use crate::noise::{HashMode, Lattice, LatticeRow, VERTEX_HASH};
use crate::scene::Scene;
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

const TAU: f32 = std::f32::consts::TAU;

/// One Gerstner component (the shader's `amplitudes[i]`, `wavelengths[i]`, ...).
#[derive(Clone, Copy, Debug)]
pub struct Wave {
    pub amplitude: f32,
    pub wavelength: f32,
    pub speed: f32,
    pub direction: Vec2,
}

/// The value-noise tables of each call site.
pub struct VertexNoise {
    /// `smoothNoise(p.xz * 0.003)`.
    s: Lattice,
    /// Per wave: `smoothNoise(p.xz * 0.005 + 10i)`.
    lambda: Vec<Lattice>,
    /// Per wave: `smoothNoise(p.xz * 0.008 + i)` (i = 0 is also the steepness site).
    angle: Vec<Lattice>,
    /// Per wave: `smoothNoise(p.xz * 0.006 + 5i)`.
    amp: Vec<Lattice>,
    /// `smoothNoise(p.xz * 0.008)`.
    steep: Lattice,
    /// `smoothNoise(vec2(0.1i, s))`: s in [0, 1], so a handful of corners.
    phase: Lattice,
    /// Chop: `smoothNoise(p.xz * 0.12)` and `smoothNoise(p.xz * 0.18)`.
    chop1: Lattice,
    chop2: Lattice,
}

impl VertexNoise {
    /// Tables for positions with x and z in `[lo, hi]`.
    pub fn new(mode: HashMode, waves: usize, lo: f32, hi: f32) -> Self {
        let site = |scale: f32, off: f32| {
            let a = lo * scale + off;
            let b = hi * scale + off;
            Lattice::covering(
                mode,
                VERTEX_HASH,
                Vec2::splat(a.min(b)),
                Vec2::splat(a.max(b)),
            )
        };
        VertexNoise {
            s: site(0.003, 0.0),
            lambda: (0..waves).map(|i| site(0.005, 10.0 * i as f32)).collect(),
            angle: (0..waves).map(|i| site(0.008, i as f32)).collect(),
            amp: (0..waves).map(|i| site(0.006, 5.0 * i as f32)).collect(),
            steep: site(0.008, 0.0),
            phase: Lattice::covering(
                mode,
                VERTEX_HASH,
                Vec2::ZERO,
                Vec2::new(0.1 * waves as f32, 1.0),
            ),
            chop1: site(0.12, 0.0),
            chop2: site(0.18, 0.0),
        }
    }
}

/// The row-constant part of every `smoothNoise` site for one value of `p.z` (see
/// [`LatticeRow`]): grid vertices of one row share it, so the vertex stage builds it once per
/// row. Lookups through it are bit-identical to the tables themselves.
#[derive(Clone, Debug, Default)]
pub struct RowNoise {
    z: Option<f32>,
    s: LatticeRow,
    lambda: Vec<LatticeRow>,
    angle: Vec<LatticeRow>,
    amp: Vec<LatticeRow>,
    steep: LatticeRow,
    chop1: LatticeRow,
    chop2: LatticeRow,
}

impl RowNoise {
    /// Makes the rows ready for positions with this `z` (no work if they already are).
    pub fn prepare(&mut self, n: &VertexNoise, z: f32) {
        if self.z == Some(z) {
            return;
        }
        self.z = Some(z);
        let waves = n.lambda.len();
        self.lambda.resize_with(waves, Default::default);
        self.angle.resize_with(waves, Default::default);
        self.amp.resize_with(waves, Default::default);
        n.s.row(z * 0.003, &mut self.s);
        for i in 0..waves {
            let fi = i as f32;
            n.lambda[i].row(z * 0.005 + 10.0 * fi, &mut self.lambda[i]);
            n.angle[i].row(z * 0.008 + fi, &mut self.angle[i]);
            n.amp[i].row(z * 0.006 + 5.0 * fi, &mut self.amp[i]);
        }
        n.steep.row(z * 0.008, &mut self.steep);
        n.chop1.row(z * 0.12, &mut self.chop1);
        n.chop2.row(z * 0.18, &mut self.chop2);
    }
}

/// Uniforms of ocean.vert.
pub struct OceanVertexUniforms {
    pub waves: Vec<Wave>,
    pub time: f32,
    /// Scale of the chop term (1 = shipped).
    pub chop: f32,
    pub view: Mat4,
    pub proj: Mat4,
    /// Upper 3x3 of the model-view matrix (model is identity).
    pub normal_matrix: Mat3,
    pub noise: VertexNoise,
}

impl OceanVertexUniforms {
    pub fn new(scene: &Scene, view: Mat4, proj: Mat4, lo: f32, hi: f32) -> Self {
        let w = &scene.waves;
        let waves: Vec<Wave> = (0..w.amplitude.len())
            .map(|i| Wave {
                amplitude: w.amplitude[i],
                wavelength: w.wavelength[i],
                speed: w.speed[i],
                direction: Vec2::from(w.direction[i]),
            })
            .collect();
        let noise = VertexNoise::new(scene.noise.hash, waves.len(), lo, hi);
        OceanVertexUniforms {
            waves,
            time: scene.time,
            chop: scene.ocean.chop,
            view,
            proj,
            normal_matrix: Mat3::from_mat4(view),
            noise,
        }
    }
}

/// Varyings of ocean.vert (`fragPosition`, `fragNormal`, `waveHeight`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OceanVaryings {
    /// View-space position.
    pub view_pos: Vec3,
    /// View-space normal (not renormalized).
    pub view_normal: Vec3,
    /// World-space displaced height.
    pub wave_height: f32,
}

impl OceanVaryings {
    pub const COUNT: usize = 7;

    pub fn write(&self, out: &mut [f32]) {
        out[..3].copy_from_slice(&self.view_pos.to_array());
        out[3..6].copy_from_slice(&self.view_normal.to_array());
        out[6] = self.wave_height;
    }

    pub fn read(v: &[f32]) -> Self {
        OceanVaryings {
            view_pos: Vec3::new(v[0], v[1], v[2]),
            view_normal: Vec3::new(v[3], v[4], v[5]),
            wave_height: v[6],
        }
    }
}

/// The displaced world position and world normal of stage 2.
pub fn displace(u: &OceanVertexUniforms, p: Vec3) -> (Vec3, Vec3) {
    let mut rows = RowNoise::default();
    displace_in_row(u, &mut rows, p)
}

/// [`displace`] with row state that is reused while consecutive vertices share `p.z`.
pub fn displace_in_row(u: &OceanVertexUniforms, rows: &mut RowNoise, p: Vec3) -> (Vec3, Vec3) {
    let t = u.time;
    let nz = &u.noise;
    rows.prepare(nz, p.z);
    let r = &*rows;
    let x = p.x;
    // smoothNoise(p.xz * scale + offset) at this row: the x coordinate is all that varies.
    let s = r.s.noise(&nz.s, x * 0.003);
    let steep = 0.15 + 0.1 * r.steep.noise(&nz.steep, x * 0.008);
    let xz = Vec2::new(p.x, p.z);
    let mut out = p;
    let mut tangent = Vec3::X;
    let mut binormal = Vec3::Z;
    for (i, w) in u.waves.iter().enumerate() {
        let fi = i as f32;
        let lambda =
            w.wavelength * (0.85 + 0.3 * r.lambda[i].noise(&nz.lambda[i], x * 0.005 + 10.0 * fi));
        let k = TAU / lambda;
        let speed = w.speed * (0.95 + 0.1 * s);
        let phase = nz.phase.noise(Vec2::new(0.1 * fi, s)) * TAU;
        let angle = r.angle[i].noise(&nz.angle[i], x * 0.008 + fi) * 0.15;
        let (sa, ca) = sin_cos_small(angle);
        let d = w.direction;
        let dir = Vec2::new(d.x * ca - d.y * sa, d.x * sa + d.y * ca).normalize();
        let a = w.amplitude * (0.9 + 0.2 * r.amp[i].noise(&nz.amp[i], x * 0.006 + 5.0 * fi));
        let theta = k * dir.dot(xz) - speed * t + phase;
        let q = steep / (k * a * 5.0);
        let (sn, cs) = theta.sin_cos();
        out.x += q * a * dir.x * cs;
        out.z += q * a * dir.y * cs;
        out.y += a * sn;
        let wa = k * a;
        tangent += Vec3::new(
            -q * dir.x * dir.x * wa * sn,
            dir.x * wa * cs,
            -q * dir.x * dir.y * wa * sn,
        );
        binormal += Vec3::new(
            -q * dir.x * dir.y * wa * sn,
            dir.y * wa * cs,
            -q * dir.y * dir.y * wa * sn,
        );
    }
    if u.chop != 0.0 {
        let wv = 0.85 * p.x + 0.52 * p.z;
        let chop = 0.4 * (0.2 * wv - 14.0 * t + r.chop1.noise(&nz.chop1, x * 0.12)).sin()
            + 0.2 * (0.35 * wv - 18.0 * t + r.chop2.noise(&nz.chop2, x * 0.18)).sin()
            + 0.1 * (0.5 * (0.9 * p.x + 0.5 * p.z) - 22.0 * t).sin();
        out.y += u.chop * chop;
    }
    (out, binormal.cross(tangent).normalize())
}

/// ocean.vert `main`: clip position and varyings of stage-1 position `p`; `rows` carries
/// the per-row noise from one call to the next (any state is correct, matching rows are fast).
pub fn ocean_vertex(
    u: &OceanVertexUniforms,
    rows: &mut RowNoise,
    p: Vec3,
) -> (Vec4, OceanVaryings) {
    let (world, normal) = displace_in_row(u, rows, p);
    let view_pos = u.view.transform_point3(world);
    let clip = u.proj * view_pos.extend(1.0);
    (
        clip,
        OceanVaryings {
            view_pos,
            view_normal: u.normal_matrix * normal,
            wave_height: world.y,
        },
    )
}
