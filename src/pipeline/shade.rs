//! Fragment shading: once per pixel, for the primitive the visibility buffer kept.
//!
//! Varyings are interpolated perspective-correctly at the pixel centre; their derivatives are
//! the quad differences described at [`Fragment`]. Pixels no primitive covers take the
//! background shader. Each colour is quantized as it is shaded (see
//! [`to_unorm8`](super::resolve::to_unorm8)), so a tile costs 3 bytes a pixel.

use super::draw::{padded, Fragment, Prims, NONE};
use super::raster::TileVis;
use super::resolve::to_unorm8;
use super::setup::Setup;
use super::vertex::MAX_VARYINGS;
use glam::Vec3;
use rayon::prelude::*;

/// The primitive last shaded, kept while consecutive pixels share it.
struct Current {
    r: u32,
    draw: usize,
    setup: Setup,
    /// Varying count and the corners' varyings in setup order.
    n: usize,
    v: [[f32; MAX_VARYINGS]; 3],
}

/// Shaded 8-bit colours of one tile (same layout as its [`TileVis`]).
pub struct TileColor {
    pub rgb: Vec<[u8; 3]>,
}

#[inline]
fn unorm(c: Vec3) -> [u8; 3] {
    [to_unorm8(c.x), to_unorm8(c.y), to_unorm8(c.z)]
}

/// The background: a colour for every pixel no primitive covers.
pub type Background<'a> = &'a (dyn Fn(u32, u32) -> Vec3 + Sync);

/// Shades every tile in parallel.
pub fn shade(
    prims: &Prims<'_>,
    tiles: &[TileVis],
    background: Background<'_>,
    width: u32,
    height: u32,
) -> Vec<TileColor> {
    tiles
        .par_iter()
        .map(|vis| shade_tile(prims, vis, background, width, height))
        .collect()
}

fn interpolate(out: &mut [f32], w: [f32; 3], v: [&[f32]; 3]) {
    for (k, o) in out.iter_mut().enumerate() {
        *o = w[0] * v[0][k] + w[1] * v[1][k] + w[2] * v[2][k];
    }
}

fn shade_tile(
    prims: &Prims<'_>,
    vis: &TileVis,
    background: Background<'_>,
    width: u32,
    height: u32,
) -> TileColor {
    let mut rgb = Vec::with_capacity(vis.ids.len());
    let mut cached: Option<Current> = None;
    let mut var = [0f32; MAX_VARYINGS];
    let mut vx = [0f32; MAX_VARYINGS];
    let mut vy = [0f32; MAX_VARYINGS];
    let mut ddx = [0f32; MAX_VARYINGS];
    let mut ddy = [0f32; MAX_VARYINGS];
    for j in 0..vis.h {
        for i in 0..vis.w {
            let k = (j * vis.w + i) as usize;
            let (x, y) = (vis.x0 + i, vis.y0 + j);
            let r = vis.ids[k];
            if r == NONE {
                rgb.push(unorm(background(x, y)));
                continue;
            }
            if cached.as_ref().map(|c| c.r) != Some(r) {
                let (d, pos, v) = prims.fetch(r);
                let s = Setup::new(pos, width, height).expect("a kept primitive sets up");
                // Varyings in the setup's corner order.
                let n = v[0].len();
                let v = s.order.map(|o| padded(v[o]));
                cached = Some(Current {
                    r,
                    draw: d,
                    setup: s,
                    n,
                    v,
                });
            }
            let Current {
                draw: d,
                setup: s,
                n,
                v,
                ..
            } = cached.as_ref().unwrap();
            let n = *n;
            let vr = [&v[0][..], &v[1][..], &v[2][..]];
            let at = |px: u32, py: u32, out: &mut [f32]| -> bool {
                match s.weights_at(px as f64 + 0.5, py as f64 + 0.5) {
                    Some(w) => {
                        interpolate(out, w, vr);
                        true
                    }
                    None => false,
                }
            };
            if !at(x, y, &mut var[..n]) {
                // The sample is covered, so its weights exist; keep NaN-free output regardless.
                var[..n].fill(0.0);
            }
            // Fine derivatives over the 2x2 quad: the other column (row) of the pair.
            let (qx, qy) = (x ^ 1, y ^ 1);
            let okx = at(qx, y, &mut vx[..n]);
            let oky = at(x, qy, &mut vy[..n]);
            for c in 0..n {
                let dxv = if okx { vx[c] - var[c] } else { 0.0 };
                let dyv = if oky { vy[c] - var[c] } else { 0.0 };
                // Sign as GLSL: value at the odd column minus the even one.
                ddx[c] = if x & 1 == 0 { dxv } else { -dxv };
                ddy[c] = if y & 1 == 0 { dyv } else { -dyv };
            }
            let frag = Fragment {
                x,
                y,
                depth: vis.depth[k],
                var: &var[..n],
                ddx: &ddx[..n],
                ddy: &ddy[..n],
            };
            rgb.push(unorm(prims.draws[*d].shader.shade(&frag)));
        }
    }
    TileColor { rgb }
}
