//! Vertex stage: runs a vertex shader over every vertex of a draw, in parallel, into a
//! [`VertexBuffer`] of clip positions and varyings; then [`viewport_transform`] projects
//! each position once, for setup, and records where it lies in an outcode.
//!
//! A shader returns `None` for a vertex it culls (for example one that only feeds triangles
//! wholly outside the frustum); its clip position is stored as NaN and setup drops every
//! triangle that uses it.

use super::probe::{Probe, Span};
use glam::Vec4;
use rayon::prelude::*;

/// Most varyings (floats) a vertex may carry.
pub const MAX_VARYINGS: usize = 8;

/// Post-transform vertices: positions and `stride` varyings per vertex.
///
/// `pos` holds clip positions as the vertex stage writes them. After [`viewport_transform`],
/// `code` has one [`outcode`](super::clip::outcode) per vertex and every vertex whose code has
/// [`WINDOW`](super::clip::WINDOW) holds its
/// window position instead (`x, y` in pixels, window depth, `1/w`); the others keep their clip
/// position.
#[derive(Clone, Debug, Default)]
pub struct VertexBuffer {
    pub pos: Vec<Vec4>,
    pub varyings: Vec<f32>,
    pub stride: usize,
    pub code: Vec<u8>,
}

/// The viewport transform, in place and in parallel: outcodes, and window positions for the
/// vertices that have them.
pub fn viewport_transform(vb: &mut VertexBuffer, width: u32, height: u32) {
    vb.code = vec![0; vb.pos.len()];
    vb.pos
        .par_chunks_mut(4096)
        .zip(vb.code.par_chunks_mut(4096))
        .for_each(|(pos, code)| {
            for (p, c) in pos.iter_mut().zip(code) {
                *c = super::clip::outcode(*p);
                if *c & super::clip::WINDOW != 0 {
                    *p = super::setup::to_window(*p, width, height);
                }
            }
        });
}

impl VertexBuffer {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The clip position of vertex `i` (after [`viewport_transform`], rebuilt from window
    /// form where needed, up to rounding).
    #[inline]
    pub fn clip_position(&self, i: usize, width: u32, height: u32) -> Vec4 {
        if self
            .code
            .get(i)
            .is_some_and(|&c| c & super::clip::WINDOW != 0)
        {
            super::setup::from_window(self.pos[i], width, height)
        } else {
            self.pos[i]
        }
    }

    #[inline]
    pub fn varyings(&self, i: usize) -> &[f32] {
        &self.varyings[i * self.stride..(i + 1) * self.stride]
    }

    /// Vertex `i`'s varyings padded with zeros to [`MAX_VARYINGS`]. One fixed-width read and a
    /// select where the buffer allows it: copying a run-time-length slice went through
    /// `memmove` and stalled the wide load that followed (15 % of shading's fetch in perf).
    #[inline(always)]
    pub fn varyings_padded(&self, i: usize) -> [f32; MAX_VARYINGS] {
        let start = i * self.stride;
        match self.varyings.get(start..start + MAX_VARYINGS) {
            Some(w) => {
                let w: &[f32; MAX_VARYINGS] = w.try_into().expect("a slice of MAX_VARYINGS");
                std::array::from_fn(|k| if k < self.stride { w[k] } else { 0.0 })
            }
            None => super::draw::padded(self.varyings(i)),
        }
    }
}

/// Shades `count` vertices with `shader(i, varyings_out)` in parallel.
pub fn run<F>(count: usize, stride: usize, shader: F) -> VertexBuffer
where
    F: Fn(usize, &mut [f32]) -> Option<Vec4> + Sync,
{
    assert!(stride <= MAX_VARYINGS, "at most {MAX_VARYINGS} varyings");
    let mut clip = zeroed_positions(count);
    let mut varyings = vec![0.0f32; count * stride];
    const CHUNK: usize = 4096;
    let st = stride.max(1);
    clip.par_chunks_mut(CHUNK)
        .zip(varyings.par_chunks_mut(CHUNK * st))
        .enumerate()
        .for_each(|(c, (clip, var))| {
            for (k, out) in clip.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                let v = &mut var[k * stride..(k + 1) * stride];
                *out = shader(i, v).unwrap_or(Vec4::NAN);
            }
        });
    VertexBuffer {
        pos: clip,
        varyings,
        stride,
        code: Vec::new(),
    }
}

/// `count` zero clip positions, from zeroed memory: `vec![Vec4::ZERO; count]` writes every
/// element on one thread (45 MB and its page faults for the 1080p ocean, some 20 ms), whereas
/// zeroed allocation leaves the pages to fault in the workers that write them.
pub fn zeroed_positions(count: usize) -> Vec<Vec4> {
    let zeroed = Box::<[Vec4]>::new_zeroed_slice(count);
    // SAFETY: a Vec4 is four f32, and all-zero bits are the f32 0.0, so the zeroed memory
    // holds `count` valid (zero) values.
    Vec::from(unsafe { zeroed.assume_init() })
}

/// Cuts `buf` into consecutive slices of the given lengths (their sum must not exceed it).
pub fn split_by_lens<T>(buf: &mut [T], lens: impl Iterator<Item = usize>) -> Vec<&mut [T]> {
    let mut out = Vec::with_capacity(lens.size_hint().0);
    let mut rest = buf;
    for len in lens {
        let (row, tail) = std::mem::take(&mut rest).split_at_mut(len);
        out.push(row);
        rest = tail;
    }
    out
}

/// Shades vertices in consecutive rows of the given lengths (the buffer holds their sum):
/// the shader gets the row's number and its clip positions and varyings to fill, so it can
/// shade several vertices at once. Rows run in parallel, each worker with its own `init()`
/// state; a shader marks a culled vertex by writing a NaN clip position. A tracing probe
/// gets one span per row.
pub fn run_rows<S, I, F>(
    lens: &[usize],
    stride: usize,
    init: I,
    shader: F,
    probe: &Probe,
) -> VertexBuffer
where
    I: Fn() -> S + Sync,
    F: Fn(&mut S, usize, &mut [Vec4], &mut [f32]) + Sync,
{
    assert!(stride <= MAX_VARYINGS, "at most {MAX_VARYINGS} varyings");
    let count: usize = lens.iter().sum();
    let mut clip = zeroed_positions(count);
    let mut varyings = vec![0.0f32; count * stride];
    let c_rows = split_by_lens(&mut clip, lens.iter().copied());
    let v_rows = split_by_lens(&mut varyings, lens.iter().map(|&l| l * stride));
    let spans: Vec<Span> = c_rows
        .into_par_iter()
        .zip(v_rows)
        .enumerate()
        .map_init(&init, |state, (r, (c, v))| {
            let t = std::time::Instant::now();
            shader(state, r, c, v);
            probe.trace.then(|| Span::since("vertex row", t, None))
        })
        .flatten()
        .collect();
    probe.record(spans);
    VertexBuffer {
        pos: clip,
        varyings,
        stride,
        code: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_positions_are_zero_vectors() {
        // Empty, small and large enough to come from fresh zeroed pages.
        for n in [0, 1, 3, 1 << 20] {
            let v = zeroed_positions(n);
            assert_eq!(v.len(), n);
            assert!(v.iter().all(|&p| p == Vec4::ZERO && p.x.to_bits() == 0));
        }
    }

    #[test]
    fn padded_varyings_are_the_vertex_own_then_zeros() {
        // Every stride, and the last vertices, where no full-width read fits.
        for stride in 0..=MAX_VARYINGS {
            let vb = run(11, stride, |i, out| {
                for (k, v) in out.iter_mut().enumerate() {
                    *v = (i * 10 + k) as f32 + 0.5;
                }
                Some(Vec4::ONE)
            });
            for i in 0..11 {
                let p = vb.varyings_padded(i);
                let want: [f32; MAX_VARYINGS] = std::array::from_fn(|k| {
                    if k < stride {
                        (i * 10 + k) as f32 + 0.5
                    } else {
                        0.0
                    }
                });
                assert_eq!(p, want, "stride {stride}, vertex {i}");
                assert_eq!(p, super::super::draw::padded(vb.varyings(i)));
            }
        }
    }
}
