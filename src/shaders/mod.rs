//! Shaders: one file per GLSL shader of the GPU path, each over explicit uniform and varying
//! structs. Nothing here knows about tiles or rasterization.

pub mod background;
pub mod cloud;
pub mod cloud_report;
pub mod lightning;
pub mod ocean_fragment;
pub mod ocean_vertex;

pub(crate) use crate::lane::gather;
use crate::lane::Lane;
use crate::pipeline::Fragment;
use glam::{DMat3, DVec3, DVec4, Mat4, Vec3};

/// Terms of a shader switched off, one bit each (the shader's `TERMS` list names them). The
/// profiler prices a term by shading with it off; a term that is off costs nothing and
/// contributes its neutral value (no light, no foam, no fog, ...). Empty by default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TermsOff(pub u32);

impl TermsOff {
    /// Whether term `bit` is switched on.
    #[inline(always)]
    pub fn on(self, bit: u32) -> bool {
        self.0 & bit == 0
    }
}

/// Values `0..N` of one slice per fragment (`pick`: its varyings, or their derivatives) as
/// lane arrays, a group of up to `L::LANES` fragments padded with its first: a length check
/// per fragment, where gathering value by value cost a check per value.
#[inline(always)]
pub(crate) fn lane_columns<'a, L: Lane, const N: usize>(
    fs: &[Fragment<'a>],
    pick: impl Fn(&Fragment<'a>) -> &'a [f32],
) -> [L::Array; N] {
    let mut cols = [L::Array::default(); N];
    for k in 0..L::LANES {
        let v: &[f32; N] = pick(fs.get(k).unwrap_or(&fs[0]))[..N]
            .try_into()
            .expect("N values");
        for (c, &x) in cols.iter_mut().zip(v) {
            c.as_mut()[k] = x;
        }
    }
    cols
}

/// GLSL `mix` for scalars (in any lanes).
#[inline(always)]
pub fn mix<L: Lane>(a: L, b: L, t: L) -> L {
    a + (b - a) * t
}

/// GLSL `mix` for vectors with a scalar weight.
#[inline]
pub fn mix3(a: Vec3, b: Vec3, t: f32) -> Vec3 {
    a + (b - a) * t
}

/// GLSL `clamp(x, lo, hi)` in any lanes (NaN to `lo`).
#[inline(always)]
pub fn clamp<L: Lane>(x: L, lo: f32, hi: f32) -> L {
    x.max(L::splat(lo)).min(L::splat(hi))
}

/// GLSL `smoothstep` in any lanes (0 below `e0`, 1 above `e1`; a step at `e0` when
/// `e0 == e1`).
#[inline(always)]
pub fn smoothstep<L: Lane>(e0: f32, e1: f32, x: L) -> L {
    let c = L::splat;
    if e1 <= e0 {
        return c(e0).gt_select(x, c(0.0), c(1.0));
    }
    let t = clamp((x - c(e0)) / c(e1 - e0), 0.0, 1.0);
    t * t * (c(3.0) - c(2.0) * t)
}

/// GLSL `reflect(i, n) = i - 2 dot(n, i) n`.
#[inline]
pub fn reflect(i: Vec3, n: Vec3) -> Vec3 {
    i - 2.0 * n.dot(i) * n
}

/// The view position as affine functions of the clip position, one `(coefficients, offset)`
/// row per component: the inverse of `proj` on the clip x, y and w, which do not depend on
/// depth under a perspective projection (so the clip z coefficients are zero). In f64, for
/// vertex buffers that derive the view position instead of storing it
/// ([`Derived`](crate::pipeline::vertex::Derived)).
pub fn view_position_rows(proj: Mat4) -> [(DVec4, f64); 3] {
    let p = proj.as_dmat4();
    // Clip x, y and w are A v + t for the view position v (a scene's camera always has a
    // perspective projection, where A is invertible).
    let rows = [0, 1, 3];
    let a = DMat3::from_cols(
        p.row(rows[0]).truncate(),
        p.row(rows[1]).truncate(),
        p.row(rows[2]).truncate(),
    )
    .transpose();
    let t = DVec3::new(p.row(rows[0]).w, p.row(rows[1]).w, p.row(rows[2]).w);
    let inv = a.inverse();
    // v_k = inv.row(k) . ((x, y, w) - t), spread over the clip components the rows name.
    std::array::from_fn(|k| {
        let r = inv.row(k);
        let mut coef = DVec4::ZERO;
        for (j, &row) in rows.iter().enumerate() {
            coef[row] = r[j];
        }
        (coef, -r.dot(t))
    })
}
