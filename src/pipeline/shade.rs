//! Fragment shading: once per pixel per primitive among its samples, for the primitives the
//! visibility buffer kept.
//!
//! Varyings are interpolated perspective-correctly at the pixel centre; their derivatives are
//! the quad differences described at [`Fragment`]. Pixels no primitive covers take the
//! background shader. Bands of rows are shaded in parallel, each colour quantized to 8 bits
//! per sample as it is shaded (see [`to_unorm8`](super::resolve::to_unorm8)).

use super::draw::{padded, Blend, Fragment, PrimRef, Prims, NONE};
use super::raster::VisBuffer;
use super::resolve::to_unorm8;
use super::setup::Setup;
use super::vertex::MAX_VARYINGS;
use glam::{Vec3, Vec4};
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

#[inline]
pub(super) fn unorm(c: Vec3) -> [u8; 3] {
    [to_unorm8(c.x), to_unorm8(c.y), to_unorm8(c.z)]
}

/// The background: a colour for every pixel no primitive covers.
pub type Background<'a> = &'a (dyn Fn(u32, u32) -> Vec3 + Sync);

/// Shades every pixel (bands of rows in parallel) into 8-bit colours per sample (cell
/// `pixel * samples + j`, as the visibility buffer); returns them with the number of pixels a
/// primitive covers and the number of shader runs.
pub fn shade(
    prims: &Prims<'_>,
    vis: &VisBuffer,
    background: Background<'_>,
    derivative_scale: f32,
) -> (Vec<[u8; 3]>, u64, u64) {
    let (width, height) = (vis.width, vis.height);
    let n = vis.samples();
    let mut data = vec![[0u8; 3]; width as usize * height as usize * n];
    let stride = width as usize * n;
    let (covered, invocations) = data
        .par_chunks_mut(stride * BLOCK as usize)
        .enumerate()
        .map(|(b, band)| {
            // Block by block within the band: neighbouring pixels mostly fetch the same or
            // adjacent primitives, so blocks keep their vertices in cache (whole rows did not).
            let mut count = (0, 0);
            for x0 in (0..width).step_by(BLOCK as usize) {
                let x1 = (x0 + BLOCK).min(width);
                for (j, row) in band.chunks_exact_mut(stride).enumerate() {
                    let y = b as u32 * BLOCK + j as u32;
                    let span = &mut row[x0 as usize * n..x1 as usize * n];
                    let mut sh = Shader::new(derivative_scale);
                    let (c, i) = shade_span(prims, vis, background, &mut sh, y, x0, span);
                    count = (count.0 + c, count.1 + i);
                }
            }
            count
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    (data, covered, invocations)
}

fn interpolate(out: &mut [f32], w: [f32; 3], v: [&[f32]; 3]) {
    for (k, o) in out.iter_mut().enumerate() {
        *o = w[0] * v[0][k] + w[1] * v[1][k] + w[2] * v[2][k];
    }
}

/// Side of the square blocks pixels are shaded in.
const BLOCK: u32 = 32;

/// Shades the pixels `x0..` of row `y` whose samples `out` holds; returns how many have a
/// covered sample, and the shader runs. Under multisampling the shader runs once per
/// primitive among a pixel's samples, and each sample takes its primitive's colour.
fn shade_span(
    prims: &Prims<'_>,
    vis: &VisBuffer,
    background: Background<'_>,
    sh: &mut Shader,
    y: u32,
    x0: u32,
    out: &mut [[u8; 3]],
) -> (u64, u64) {
    let width = vis.width as usize;
    let n = vis.samples();
    let mut covered = 0;
    let before = sh.invocations;
    for (x, px) in (x0..).zip(out.chunks_exact_mut(n)) {
        let pixel = y as usize * width + x as usize;
        let mut cells = [(0f32, NONE); 16];
        for (j, c) in cells[..n].iter_mut().enumerate() {
            *c = vis.get(pixel * n + j);
        }
        let cells = &cells[..n];
        let mut any = false;
        for (j, &(depth, r)) in cells.iter().enumerate() {
            if let Some(k) = cells[..j].iter().position(|c| c.1 == r) {
                px[j] = px[k]; // this primitive is shaded already
                continue;
            }
            px[j] = if r == NONE {
                unorm(background(x, y))
            } else {
                any = true;
                let c = sh.shade(prims, vis, r, x, y, depth);
                unorm(c.truncate())
            };
        }
        covered += any as u64;
    }
    (covered, sh.invocations - before)
}

/// Runs fragment shaders, keeping the last primitive's setup while pixels share it.
pub(super) struct Shader {
    cached: Option<Current>,
    pub(super) invocations: u64,
    /// Factor on derivatives ([`Target::derivative_scale`](super::Target)).
    scale: f32,
}

impl Shader {
    pub(super) fn new(derivative_scale: f32) -> Self {
        Shader {
            cached: None,
            invocations: 0,
            scale: derivative_scale,
        }
    }

    /// The colour and alpha of primitive `r` at pixel `(x, y)`: varyings interpolated at
    /// the pixel centre (GLSL's default, also under multisampling), derivatives over the quad.
    pub(super) fn shade(
        &mut self,
        prims: &Prims<'_>,
        vis: &VisBuffer,
        r: PrimRef,
        x: u32,
        y: u32,
        depth: f32,
    ) -> Vec4 {
        let (width, height) = (vis.width, vis.height);
        self.invocations += 1;
        if self.cached.as_ref().map(|c| c.r) != Some(r) {
            let (d, pos, v) = prims.fetch(r);
            let s = Setup::with_samples(pos, width, height, &vis.pattern)
                .expect("a kept primitive sets up");
            // Varyings in the setup's corner order.
            let n = v[0].len();
            let v = s.order.map(|o| padded(v[o]));
            self.cached = Some(Current {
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
        } = self.cached.as_ref().unwrap();
        let n = *n;
        let mut var = [0f32; MAX_VARYINGS];
        let mut vx = [0f32; MAX_VARYINGS];
        let mut vy = [0f32; MAX_VARYINGS];
        let mut ddx = [0f32; MAX_VARYINGS];
        let mut ddy = [0f32; MAX_VARYINGS];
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
            // Where the plane does not reach the centre in front of the eye; keep NaN-free.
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
            ddx[c] = if x & 1 == 0 { dxv } else { -dxv } * self.scale;
            ddy[c] = if y & 1 == 0 { dyv } else { -dyv } * self.scale;
        }
        let frag = Fragment {
            x,
            y,
            depth,
            var: &var[..n],
            ddx: &ddx[..n],
            ddy: &ddy[..n],
        };
        let shader = prims.draws[*d].shader;
        match prims.draws[*d].blend {
            Blend::Opaque => shader.shade(&frag).extend(1.0),
            Blend::Over => shader.shade_rgba(&frag),
        }
    }
}
