//! Vertex stage: runs a vertex shader over every vertex of a draw, in parallel, into a
//! [`VertexBuffer`] of clip positions and varyings.
//!
//! A shader returns `None` for a vertex it culls (for example one that only feeds triangles
//! wholly outside the frustum); its clip position is stored as NaN and setup drops every
//! triangle that uses it.

use glam::Vec4;
use rayon::prelude::*;

/// Most varyings (floats) a vertex may carry.
pub const MAX_VARYINGS: usize = 8;

/// Post-transform vertices: clip positions and `stride` varyings per vertex.
#[derive(Clone, Debug, Default)]
pub struct VertexBuffer {
    pub clip: Vec<Vec4>,
    pub varyings: Vec<f32>,
    pub stride: usize,
}

impl VertexBuffer {
    pub fn len(&self) -> usize {
        self.clip.len()
    }

    pub fn is_empty(&self) -> bool {
        self.clip.is_empty()
    }

    #[inline]
    pub fn varyings(&self, i: usize) -> &[f32] {
        &self.varyings[i * self.stride..(i + 1) * self.stride]
    }
}

/// Shades `count` vertices with `shader(i, varyings_out)` in parallel.
pub fn run<F>(count: usize, stride: usize, shader: F) -> VertexBuffer
where
    F: Fn(usize, &mut [f32]) -> Option<Vec4> + Sync,
{
    run_with(count, stride, || (), |_, i, out| shader(i, out))
}

/// Like [`run`], with scratch state: each worker's chunk of consecutive vertices gets a fresh
/// `init()`, which the shader may use to carry work from one vertex to the next. The output
/// must not depend on the state (chunk boundaries are an implementation detail).
pub fn run_with<S, I, F>(count: usize, stride: usize, init: I, shader: F) -> VertexBuffer
where
    I: Fn() -> S + Sync,
    F: Fn(&mut S, usize, &mut [f32]) -> Option<Vec4> + Sync,
{
    assert!(stride <= MAX_VARYINGS, "at most {MAX_VARYINGS} varyings");
    let mut clip = vec![Vec4::ZERO; count];
    let mut varyings = vec![0.0f32; count * stride];
    const CHUNK: usize = 4096;
    let st = stride.max(1);
    clip.par_chunks_mut(CHUNK)
        .zip(varyings.par_chunks_mut(CHUNK * st))
        .enumerate()
        .for_each(|(c, (clip, var))| {
            let mut state = init();
            for (k, out) in clip.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                let v = &mut var[k * stride..(k + 1) * stride];
                *out = shader(&mut state, i, v).unwrap_or(Vec4::NAN);
            }
        });
    VertexBuffer {
        clip,
        varyings,
        stride,
    }
}

/// Shades vertices in consecutive rows of the given lengths (the buffer holds their sum):
/// the shader gets the row's number and its clip positions and varyings to fill, so it can
/// shade several vertices at once. Rows run in parallel, each worker with its own `init()`
/// state; a shader marks a culled vertex by writing a NaN clip position.
pub fn run_rows<S, I, F>(lens: &[usize], stride: usize, init: I, shader: F) -> VertexBuffer
where
    I: Fn() -> S + Sync,
    F: Fn(&mut S, usize, &mut [Vec4], &mut [f32]) + Sync,
{
    assert!(stride <= MAX_VARYINGS, "at most {MAX_VARYINGS} varyings");
    let count: usize = lens.iter().sum();
    let mut clip = vec![Vec4::ZERO; count];
    let mut varyings = vec![0.0f32; count * stride];
    let mut rows = Vec::with_capacity(lens.len());
    let (mut c_rest, mut v_rest) = (&mut clip[..], &mut varyings[..]);
    for (r, &len) in lens.iter().enumerate() {
        let (c, ct) = std::mem::take(&mut c_rest).split_at_mut(len);
        let (v, vt) = std::mem::take(&mut v_rest).split_at_mut(len * stride);
        rows.push((r, c, v));
        (c_rest, v_rest) = (ct, vt);
    }
    rows.into_par_iter()
        .for_each_init(&init, |state, (r, c, v)| shader(state, r, c, v));
    VertexBuffer {
        clip,
        varyings,
        stride,
    }
}
