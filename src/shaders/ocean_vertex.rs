//! ocean.vert: stage 2 of the displacement, every frame at time `t` (SCENE.md, "Displacement,
//! stage 2"), with its analytic normal.
//!
//! Input is the stage-1 position `p`; positions and noise use `p` itself, so heights add up.
//! Every `smoothNoise` call site gets its own [`Lattice`] over the range the grid can reach,
//! which returns the same bits as hashing directly but costs no `sin`.

use super::view_position_rows;
use crate::lane::{sin_cos_poly, Lane, V2, V3};
use crate::noise::{row_blend, HashMode, Lattice, LatticeColumn, LatticeRow, VERTEX_HASH};
use crate::pipeline::vertex::Derived;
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
    /// `1 / |direction|`, which normalizes the direction after its rotation (a rotation
    /// keeps the length).
    pub inv_length: f32,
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
    /// Per wave: the phase noise's cell column at `x = 0.1i` in lattice row 0, where value
    /// noise's `s` (in `[0, 1)`) puts every lane.
    phase_row0: Vec<LatticeColumn>,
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
        let phase = Lattice::covering(
            mode,
            VERTEX_HASH,
            Vec2::ZERO,
            Vec2::new(0.1 * waves as f32, 1.0),
        );
        // The x of each wave's lookup as `displace_lanes` computes it.
        let phase_row0 = (0..waves)
            .map(|i| phase.column(0.1 * i as f32, 0.0))
            .collect();
        VertexNoise {
            s: site(0.003, 0.0),
            lambda: (0..waves).map(|i| site(0.005, 10.0 * i as f32)).collect(),
            angle: (0..waves).map(|i| site(0.008, i as f32)).collect(),
            amp: (0..waves).map(|i| site(0.006, 5.0 * i as f32)).collect(),
            steep: site(0.008, 0.0),
            phase,
            phase_row0,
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
            .map(|i| {
                let direction = Vec2::from(w.direction[i]);
                Wave {
                    amplitude: w.amplitude[i],
                    wavelength: w.wavelength[i],
                    speed: w.speed[i],
                    direction,
                    inv_length: 1.0 / direction.length(),
                }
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
    /// Varyings in slice order: view normal, view position, wave height.
    pub const COUNT: usize = 7;
    /// Those the vertex stage stores (the normal); the rest follow from the position
    /// ([`derived_varyings`]).
    pub const STORED: usize = 3;

    pub fn read(v: &[f32]) -> Self {
        OceanVaryings {
            view_normal: Vec3::new(v[0], v[1], v[2]),
            view_pos: Vec3::new(v[3], v[4], v[5]),
            wave_height: v[6],
        }
    }
}

/// The varyings after [`OceanVaryings::STORED`] as affine functions of the clip position:
/// the view position ([`view_position_rows`]) and the world height (`view`'s inverse on
/// it). Worked in f64, rounded once.
pub fn derived_varyings(view: Mat4, proj: Mat4) -> Derived {
    let v = view_position_rows(proj);
    let world = view.as_dmat4().inverse();
    let (hy, ty) = (world.row(1).truncate(), world.row(1).w);
    let height = (
        v[0].0 * hy.x + v[1].0 * hy.y + v[2].0 * hy.z,
        v[0].1 * hy.x + v[1].1 * hy.y + v[2].1 * hy.z + ty,
    );
    Derived::new(&[v[0], v[1], v[2], height].map(|(c, o)| (c.as_vec4(), o as f32)))
}

/// The displaced world position and world normal of stage 2.
pub fn displace(u: &OceanVertexUniforms, p: Vec3) -> (Vec3, Vec3) {
    let mut rows = RowNoise::default();
    displace_in_row(u, &mut rows, p)
}

/// [`displace`] with row state that is reused while consecutive vertices share `p.z`.
pub fn displace_in_row(u: &OceanVertexUniforms, rows: &mut RowNoise, p: Vec3) -> (Vec3, Vec3) {
    let (o, n) = displace_lanes(u, rows, p.x, p.y, p.z);
    (Vec3::new(o.x, o.y, o.z), Vec3::new(n.x, n.y, n.z))
}

/// Stage 2 for `L::LANES` vertices of one grid row (rest `x` per lane, stage-1 height `y`
/// per lane, the row's `z`): displaced world position and world normal. This is the one
/// copy of ocean.vert's formula; [`displace`] runs it on one lane.
#[inline(always)]
pub fn displace_lanes<L: Lane>(
    u: &OceanVertexUniforms,
    rows: &mut RowNoise,
    x: L,
    y: L,
    z: f32,
) -> (V3<L>, V3<L>) {
    let c = L::splat;
    let t = u.time;
    let nz = &u.noise;
    rows.prepare(nz, z);
    let r = &*rows;
    let zl = c(z);
    // smoothNoise(p.xz * scale + offset) at this row: only the x coordinate varies.
    let s = r.s.noise_lanes(&nz.s, x * c(0.003));
    let steep = c(0.15) + c(0.1) * r.steep.noise_lanes(&nz.steep, x * c(0.008));
    let qw = steep * c(0.2);
    // The phase noise's y is `s` for every wave: its blend weight once, and the corners
    // each wave's column holds where every lane lies in lattice row 0 (as it does for
    // value noise in [0, 1)).
    let (row0, uy) = row_blend(s, 0.0);
    let mut out = V3::new(x, y, zl);
    let mut tangent = V3::new(c(1.0), c(0.0), c(0.0));
    let mut binormal = V3::new(c(0.0), c(0.0), c(1.0));
    for (i, w) in u.waves.iter().enumerate() {
        let fi = i as f32;
        let nl = r.lambda[i].noise_lanes(&nz.lambda[i], x * c(0.005) + c(10.0 * fi));
        let lambda = c(w.wavelength) * (c(0.85) + c(0.3) * nl);
        let k = c(TAU) / lambda;
        let speed = c(w.speed) * (c(0.95) + c(0.1) * s);
        let phase = if row0 {
            nz.phase_row0[i].blend(uy)
        } else {
            nz.phase.column_lanes(0.1 * fi, s)
        } * c(TAU);
        let angle = r.angle[i].noise_lanes(&nz.angle[i], x * c(0.008) + c(fi)) * c(0.15);
        let (sa, ca) = sin_cos_poly(angle);
        let (dx, dy) = (c(w.direction.x), c(w.direction.y));
        // normalize(d rotated by angle): a rotation keeps the length, so this divides by
        // |d| (the wave's, once) instead of a square root and a division per vertex.
        let inv_len = c(w.inv_length);
        let dir = V2::new((dx * ca - dy * sa) * inv_len, (dx * sa + dy * ca) * inv_len);
        let na = r.amp[i].noise_lanes(&nz.amp[i], x * c(0.006) + c(5.0 * fi));
        let a = c(w.amplitude) * (c(0.9) + c(0.2) * na);
        let theta = k * dir.dot(V2::new(x, zl)) - speed * c(t) + phase;
        let (sn, cs) = theta.sin_cos();
        // Q = steep/(k A 5) enters only as Q A = steep lambda/(5 2pi) and Q W = steep/5
        // (W = k A): the same terms without two divisions. A wave of amplitude 0 makes Q
        // infinite and both products NaN in the shader (no ocean on the GPU), and so here.
        let (qa, qw) = if w.amplitude == 0.0 {
            (c(f32::NAN), c(f32::NAN))
        } else {
            (steep * lambda * c(1.0 / (5.0 * TAU)), qw)
        };
        out.x = out.x + qa * dir.x * cs;
        out.z = out.z + qa * dir.y * cs;
        out.y = out.y + a * sn;
        let wa = k * a;
        tangent = tangent
            + V3::new(
                -qw * dir.x * dir.x * sn,
                dir.x * wa * cs,
                -qw * dir.x * dir.y * sn,
            );
        binormal = binormal
            + V3::new(
                -qw * dir.x * dir.y * sn,
                dir.y * wa * cs,
                -qw * dir.y * dir.y * sn,
            );
    }
    if u.chop != 0.0 {
        let wv = c(0.85) * x + c(0.52 * z);
        let n1 = r.chop1.noise_lanes(&nz.chop1, x * c(0.12));
        let n2 = r.chop2.noise_lanes(&nz.chop2, x * c(0.18));
        let chop = c(0.4) * (c(0.2) * wv - c(14.0 * t) + n1).sin()
            + c(0.2) * (c(0.35) * wv - c(18.0 * t) + n2).sin()
            + c(0.1) * (c(0.5) * (c(0.9) * x + c(0.5 * z)) - c(22.0 * t)).sin();
        out.y = out.y + c(u.chop) * chop;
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
    let (clip, v) = ocean_vertex_lanes(u, rows, p.x, p.y, p.z);
    (
        Vec4::new(clip[0], clip[1], clip[2], clip[3]),
        OceanVaryings::read(&v),
    )
}

/// ocean.vert `main` for `L::LANES` vertices of one row: clip position and the
/// [`OceanVaryings`] in their slice order (view normal, view position, wave height).
#[inline(always)]
pub fn ocean_vertex_lanes<L: Lane>(
    u: &OceanVertexUniforms,
    rows: &mut RowNoise,
    x: L,
    y: L,
    z: f32,
) -> ([L; 4], [L; OceanVaryings::COUNT]) {
    let (world, normal) = displace_lanes(u, rows, x, y, z);
    let view_pos = transform_point(&u.view, world);
    let clip = project(&u.proj, view_pos);
    let n = mul3(&u.normal_matrix, normal);
    (
        clip,
        [n.x, n.y, n.z, view_pos.x, view_pos.y, view_pos.z, world.y],
    )
}

/// `m * vec4(p, 1)`, keeping xyz (an affine view matrix).
#[inline(always)]
fn transform_point<L: Lane>(m: &Mat4, p: V3<L>) -> V3<L> {
    let c = |v: Vec4| V3::new(L::splat(v.x), L::splat(v.y), L::splat(v.z));
    let (c0, c1, c2, c3) = (c(m.x_axis), c(m.y_axis), c(m.z_axis), c(m.w_axis));
    V3::new(
        c0.x * p.x + c1.x * p.y + c2.x * p.z + c3.x,
        c0.y * p.x + c1.y * p.y + c2.y * p.z + c3.y,
        c0.z * p.x + c1.z * p.y + c2.z * p.z + c3.z,
    )
}

/// `m * vec4(p, 1)`, all four components.
#[inline(always)]
fn project<L: Lane>(m: &Mat4, p: V3<L>) -> [L; 4] {
    let cols = [m.x_axis, m.y_axis, m.z_axis, m.w_axis];
    std::array::from_fn(|r| {
        let e = |c: usize| L::splat(cols[c][r]);
        e(0) * p.x + e(1) * p.y + e(2) * p.z + e(3)
    })
}

#[inline(always)]
fn mul3<L: Lane>(m: &Mat3, v: V3<L>) -> V3<L> {
    let c = |a: Vec3| V3::<L>::splat(a);
    let (a, b, d) = (c(m.x_axis), c(m.y_axis), c(m.z_axis));
    V3::new(
        a.x * v.x + b.x * v.y + d.x * v.z,
        a.y * v.x + b.y * v.y + d.y * v.z,
        a.z * v.x + b.z * v.y + d.z * v.z,
    )
}
