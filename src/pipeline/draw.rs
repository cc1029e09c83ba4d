//! What the pipeline consumes: draws (vertex buffer, index source, fragment shader) and the
//! primitive references that later stages pass around.

use super::clip::ClipVertex;
use super::vertex::{VertexBuffer, MAX_VARYINGS};
use glam::{Vec3, Vec4};

/// An index source: triangle `t` as three vertex indices. Implicit sources (a grid, repeated
/// sphere topology) compute indices instead of storing them.
pub trait Indices: Sync {
    fn triangle_count(&self) -> usize;
    fn triangle(&self, t: usize) -> [u32; 3];

    /// Triangles `start..start + out.len()` into `out`. The rasterizer reads indices a batch
    /// at a time through this; sources that enumerate cheaply in order override it.
    fn fill(&self, start: usize, out: &mut [[u32; 3]]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.triangle(start + k);
        }
    }

    /// The parts of `start..end` that may hold triangles clipping would not cull for a
    /// vertex the vertex stage dropped, as runs passed to `each` in order (every other
    /// triangle of the run uses such a vertex). By default the whole run; sources that drop
    /// vertices in a pattern (the ocean's culled rows and columns) leave those out cheaply.
    fn live_runs(&self, start: usize, end: usize, each: &mut dyn FnMut(usize, usize)) {
        if start < end {
            each(start, end);
        }
    }
}

impl Indices for [[u32; 3]] {
    fn triangle_count(&self) -> usize {
        self.len()
    }
    fn triangle(&self, t: usize) -> [u32; 3] {
        self[t]
    }
}

impl Indices for Vec<[u32; 3]> {
    fn triangle_count(&self) -> usize {
        self.len()
    }
    fn triangle(&self, t: usize) -> [u32; 3] {
        self[t]
    }
}

/// One fragment handed to a shader: its pixel, interpolated varyings and their screen-space
/// derivatives.
///
/// Derivatives are GLSL's fine `dFdx`/`dFdy` over the 2x2 quad that holds the pixel,
/// evaluated from the triangle's own interpolation at the quad's other sample (as a GPU's
/// helper invocations would), never across triangles: `ddx = v(x0 + 1, y) - v(x0, y)` with
/// `x0 = x & !1`, and likewise in y. Zero for shaders that read none
/// ([`FragmentShader::uses_derivatives`]).
pub struct Fragment<'a> {
    pub x: u32,
    pub y: u32,
    pub depth: f32,
    pub var: &'a [f32],
    pub ddx: &'a [f32],
    pub ddy: &'a [f32],
}

/// Most fragments [`FragmentShader::shade_many`] and [`FragmentShader::shade_rgba_many`]
/// take at once: one lane each.
pub const BATCH: usize = 8;

/// A fragment shader: returns linear RGB (written to 8 bits as is, no gamma, like the GPU path).
pub trait FragmentShader: Sync {
    fn shade(&self, frag: &Fragment) -> Vec3;

    /// What the profiler calls this shader.
    fn name(&self) -> &'static str {
        "shader"
    }

    /// Whether the shader reads [`Fragment::ddx`] or [`Fragment::ddy`] (GLSL `dFdx`/`dFdy`).
    /// A shader that does not is given zeros there, and shading skips interpolating the
    /// quad's neighbouring pixels for it.
    fn uses_derivatives(&self) -> bool {
        true
    }

    /// RGB and alpha, for blended draws ([`Blend::Over`]); opaque by default.
    fn shade_rgba(&self, frag: &Fragment) -> Vec4 {
        self.shade(frag).extend(1.0)
    }

    /// [`FragmentShader::shade`] for up to [`BATCH`] fragments of one draw (of any of its
    /// primitives), into `out` (as long as `frags`). A shader written in lanes overrides it;
    /// the result must equal shading each fragment alone, bit for bit.
    fn shade_many(&self, frags: &[Fragment], out: &mut [Vec3]) {
        for (f, o) in frags.iter().zip(out) {
            *o = self.shade(f);
        }
    }

    /// [`FragmentShader::shade_rgba`] for up to [`BATCH`] fragments of one draw, into `out`
    /// (as long as `frags`). A shader with a costly term in lanes overrides it; the result
    /// must equal shading each fragment alone, bit for bit.
    fn shade_rgba_many(&self, frags: &[Fragment], out: &mut [Vec4]) {
        for (f, o) in frags.iter().zip(out) {
            *o = self.shade_rgba(f);
        }
    }
}

/// How a draw's fragments reach the colour buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blend {
    /// Depth test `less` and depth writes: only the nearest fragment of a sample counts.
    Opaque,
    /// `glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA)` with depth test `less` against the
    /// opaque draws and no depth writes, in submission order, after every opaque draw.
    Over,
}

/// Which triangles a draw discards by facing (`glCullFace`; front faces are
/// counter-clockwise in window coordinates with y up, GL's default).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cull {
    None,
    Back,
}

impl Cull {
    /// Whether a set-up triangle of this facing is dropped.
    #[inline(always)]
    pub fn drops(self, front_facing: bool) -> bool {
        self == Cull::Back && !front_facing
    }
}

/// One draw call.
pub struct Draw<'a> {
    pub vertices: &'a VertexBuffer,
    pub indices: &'a dyn Indices,
    pub shader: &'a dyn FragmentShader,
    pub blend: Blend,
    pub cull: Cull,
}

/// Reference to a primitive, ordered as submitted: triangle `t` (global number, draw bases
/// added) is `t << 3`; the pieces that clipping cut from it are `(t << 3) | (1 + k)`. Comparing
/// references therefore compares submission order, which is what lets the rasterizer resolve
/// depth ties exactly whatever order it processes triangles in.
pub type PrimRef = u32;
/// Bits of a [`PrimRef`] below the triangle number.
pub const PIECE_BITS: u32 = 3;
/// Most triangles one frame may submit (references must stay below [`NONE`]).
pub const MAX_TRIANGLES: usize = (1 << (32 - PIECE_BITS)) - 1;
/// "No primitive" in the visibility buffer.
pub const NONE: PrimRef = u32::MAX;

/// Reference of unclipped global triangle `t`.
#[inline]
pub fn triangle_ref(t: usize) -> PrimRef {
    (t as PrimRef) << PIECE_BITS
}

/// Whether a reference names a piece made by clipping.
#[inline]
pub fn is_clipped(r: PrimRef) -> bool {
    r & ((1 << PIECE_BITS) - 1) != 0
}

/// A triangle made by clipping, with its own vertices (positions in window form).
#[derive(Clone, Copy, Debug)]
pub struct ClippedTri {
    pub r: PrimRef,
    pub draw: u32,
    pub v: [ClipVertex; 3],
}

/// Resolves primitive references to positions and varyings.
pub struct Prims<'a> {
    pub draws: &'a [Draw<'a>],
    /// First global triangle number of each draw.
    pub bases: Vec<usize>,
    /// Clipped pieces, sorted by reference.
    pub clipped: Vec<ClippedTri>,
}

impl<'a> Prims<'a> {
    /// # Panics
    /// If the draws hold more than [`MAX_TRIANGLES`] triangles (scene validation keeps every
    /// scene far below it).
    pub fn new(draws: &'a [Draw<'a>]) -> Self {
        let mut bases = Vec::with_capacity(draws.len());
        let mut acc = 0;
        for d in draws {
            bases.push(acc);
            acc += d.indices.triangle_count();
        }
        assert!(
            acc <= MAX_TRIANGLES,
            "{acc} triangles, at most {MAX_TRIANGLES}"
        );
        Prims {
            draws,
            bases,
            clipped: Vec::new(),
        }
    }

    /// Draw number of any reference but [`NONE`].
    #[inline]
    pub fn draw_of(&self, r: PrimRef) -> usize {
        if is_clipped(r) {
            self.clipped_tri(r).draw as usize
        } else {
            self.locate(r).0
        }
    }

    /// The global triangle numbers of draw `d` (references `t << PIECE_BITS`, and their
    /// clipped pieces, for `t` in the range).
    #[inline]
    pub fn triangles_of(&self, d: usize) -> std::ops::Range<usize> {
        let start = self.bases[d];
        start..start + self.draws[d].indices.triangle_count()
    }

    /// Draw number and local triangle of an unclipped reference.
    #[inline]
    pub fn locate(&self, r: PrimRef) -> (usize, usize) {
        let g = (r >> PIECE_BITS) as usize;
        let d = self.bases.partition_point(|&b| b <= g) - 1;
        (d, g - self.bases[d])
    }

    fn clipped_tri(&self, r: PrimRef) -> &ClippedTri {
        let i = self.clipped.partition_point(|c| c.r < r);
        &self.clipped[i]
    }

    /// Draw number, window positions and varyings (padded to [`MAX_VARYINGS`]) of the three
    /// corners (of a primitive that the rasterizer kept, so all three are in window form).
    #[inline(always)]
    pub fn fetch(&self, r: PrimRef) -> (usize, [Vec4; 3], [[f32; MAX_VARYINGS]; 3]) {
        if is_clipped(r) {
            let c = self.clipped_tri(r);
            (
                c.draw as usize,
                [c.v[0].pos, c.v[1].pos, c.v[2].pos],
                [c.v[0].var, c.v[1].var, c.v[2].var],
            )
        } else {
            let (d, t) = self.locate(r);
            let draw = &self.draws[d];
            let [a, b, c] = draw.indices.triangle(t).map(|i| i as usize);
            let vb = draw.vertices;
            (
                d,
                [vb.pos[a], vb.pos[b], vb.pos[c]],
                [
                    vb.varyings_padded(a),
                    vb.varyings_padded(b),
                    vb.varyings_padded(c),
                ],
            )
        }
    }
}

/// Varyings of a vertex buffer entry, padded to [`MAX_VARYINGS`].
pub fn padded(v: &[f32]) -> [f32; MAX_VARYINGS] {
    let mut out = [0.0; MAX_VARYINGS];
    out[..v.len()].copy_from_slice(v);
    out
}
