//! The ocean grid and its stage-1 displacement (ofApp::gerstnerWave, run once on the CPU).
//!
//! Vertex `(x, z)`, both in `0..n`, has rest position `((x - n/2) * l/n, 0, (z - n/2) * l/n)`.
//! Cell `(x, z)` holds two triangles `(i, i+1, i+n)` and `(i+1, i+n+1, i+n)` with
//! `i = z*n + x` (SCENE.md). Indices are implicit: [`OceanGrid::triangle`] computes them, so no
//! 25-million-entry buffer exists.
//!
//! Only the vertices that culling keeps are stored: each row keeps one span of columns (the
//! kept set of a row is an interval, since the frustum is convex; the span is its hull), and
//! vertex buffers hold the spans back to back, followed by one sentinel entry that every
//! dropped vertex maps to. The vertex stage leaves the sentinel NaN, so setup drops any
//! triangle that touches a dropped vertex.

use crate::lane::{load_clamped, sin_cos_poly, Lane, V2};
use crate::noise::{of_noise1, of_noise2_lanes, of_noise3_lanes};
use crate::pipeline::vertex::split_by_lens;
use crate::scene::Scene;
use glam::Vec2;
use rayon::prelude::*;

const TAU: f32 = std::f32::consts::TAU;

/// Rest coordinate of column (or row) `i` of an `n`-vertex grid of side `l`:
/// `(i - n/2) * l/n` (integer `n/2`, as the C++).
#[inline]
pub fn grid_coord(n: u32, l: f32, i: u32) -> f32 {
    (i as f32 - (n / 2) as f32) * l / n as f32
}

fn coords(n: u32, l: f32) -> Vec<f32> {
    (0..n).map(|i| grid_coord(n, l, i)).collect()
}

/// The stored columns `lo..hi` of one row, at `offset..offset + (hi - lo)` in vertex buffers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RowSpan {
    pub lo: u32,
    pub hi: u32,
    pub offset: u32,
}

impl RowSpan {
    pub fn len(&self) -> usize {
        (self.hi - self.lo) as usize
    }

    pub fn is_empty(&self) -> bool {
        self.hi == self.lo
    }
}

/// The grid: which vertices are stored, and the stage-1 displacement that gives their
/// heights. Heights are computed row by row where they are read ([`OceanGrid::row_heights`]):
/// the vertex stage does so in its own rows, so no buffer of them is written and read back.
#[derive(Clone, Debug)]
pub struct OceanGrid {
    pub n: u32,
    pub l: f32,
    /// The grid rows kept, ascending, always the first and the last: every row, unless
    /// `ocean.lod` leaves far rows out ([`lod_rows`]). "Row `r`" below is the `r`-th of
    /// these; cells join consecutive kept rows, so the mesh stays a grid.
    pub rows: Vec<u32>,
    /// One span per kept row.
    pub spans: Vec<RowSpan>,
    /// Rest coordinate of each column (and row): [`grid_coord`], tabulated for the kernels.
    coords: Vec<f32>,
    /// Stage 1 of the scene; `None` for a flat grid (heights 0).
    stage1: Option<Stage1>,
    /// Number of stored vertices.
    stored: u32,
}

impl OceanGrid {
    /// A flat grid (heights 0) storing every vertex.
    pub fn flat(n: u32, l: f32) -> Self {
        let spans: Vec<RowSpan> = (0..n)
            .map(|z| RowSpan {
                lo: 0,
                hi: n,
                offset: z * n,
            })
            .collect();
        OceanGrid {
            n,
            l,
            rows: (0..n).collect(),
            spans,
            coords: coords(n, l),
            stage1: None,
            stored: n * n,
        }
    }

    /// Number of grid vertices (`n^2`), stored or not.
    pub fn vertex_count(&self) -> usize {
        self.n as usize * self.n as usize
    }

    /// Number of vertices of the kept rows (every column), stored or culled.
    pub fn kept_vertex_count(&self) -> usize {
        self.rows.len() * self.n as usize
    }

    /// Number of stored vertices (the sentinel not counted).
    pub fn stored_count(&self) -> usize {
        self.stored as usize
    }

    /// Buffer index of the sentinel that dropped vertices map to.
    pub fn sentinel(&self) -> u32 {
        self.stored
    }

    /// Rest-grid z coordinate of kept row `r`.
    #[inline]
    pub fn row_coord(&self, r: usize) -> f32 {
        self.coords[self.rows[r] as usize]
    }

    /// Stage-1 heights of stored row `z`'s vertices, in buffer order: `out` must hold
    /// `spans[z].len()` values.
    pub fn row_heights(&self, z: usize, out: &mut [f32]) {
        let span = self.spans[z];
        assert_eq!(
            out.len(),
            span.len(),
            "row {z}: one height per stored vertex"
        );
        match &self.stage1 {
            Some(stage1) if !span.is_empty() => {
                stage1_row(stage1, self.row_coords(span), self.row_coord(z), out)
            }
            _ => out.fill(0.0),
        }
    }

    /// Every stored vertex's stage-1 height, in buffer order (sentinel excluded).
    pub fn heights(&self) -> Vec<f32> {
        let mut out = vec![0.0; self.stored_count()];
        let rows = split_by_lens(&mut out, self.spans.iter().map(RowSpan::len));
        rows.into_par_iter()
            .enumerate()
            .for_each(|(z, row)| self.row_heights(z, row));
        out
    }

    /// Number of triangles (`2 (n-1)^2` with every row kept).
    pub fn triangle_count(&self) -> usize {
        let c = self.n as usize - 1;
        2 * c * (self.rows.len() - 1)
    }

    /// Rest-grid x (or z) coordinate of column (or row) `i`.
    #[inline]
    pub fn coord(&self, i: u32) -> f32 {
        self.coords[i as usize]
    }

    /// The rest coordinates of the columns of a row's span.
    pub fn row_coords(&self, span: RowSpan) -> &[f32] {
        &self.coords[span.lo as usize..span.hi as usize]
    }

    /// Buffer index of vertex `(x, z)` (column `x` of kept row `z`): its place in its row's
    /// span, or the sentinel.
    #[inline]
    pub fn index(&self, x: u32, z: u32) -> u32 {
        let s = self.spans[z as usize];
        if x >= s.lo && x < s.hi {
            s.offset + (x - s.lo)
        } else {
            self.sentinel()
        }
    }

    /// The rest grid's extent in x and z: `[min, max]` of both axes.
    pub fn extent(&self) -> (f32, f32) {
        (self.coord(0), self.coord(self.n - 1))
    }

    /// Corners `(x, z)` (column, kept row) of triangle `t` (cell-major: two per cell, cells
    /// row by row).
    #[inline]
    pub fn corners(&self, t: usize) -> [(u32, u32); 3] {
        // 32-bit division: at most 2 * 8191^2 < 2^31 triangles, and it is far cheaper than
        // a 64-bit one on x86-64.
        let t = t as u32;
        let cells = self.n - 1;
        let cell = t / 2;
        let (cz, cx) = (cell / cells, cell % cells);
        if t.is_multiple_of(2) {
            [(cx, cz), (cx + 1, cz), (cx, cz + 1)]
        } else {
            [(cx + 1, cz), (cx + 1, cz + 1), (cx, cz + 1)]
        }
    }

    /// Triangle `t` as buffer indices (dropped corners map to the sentinel).
    #[inline]
    pub fn triangle(&self, t: usize) -> [u32; 3] {
        self.corners(t).map(|(x, z)| self.index(x, z))
    }

    /// Triangles `start..start + out.len()` as buffer indices, walking the cells in order
    /// (the same as [`OceanGrid::triangle`] for each, without a division per triangle).
    pub fn fill_triangles(&self, start: usize, out: &mut [[u32; 3]]) {
        if out.is_empty() {
            return;
        }
        let cells = self.n - 1;
        let cell = (start / 2) as u32;
        let (mut cz, mut cx) = (cell / cells, cell % cells);
        let mut odd = start % 2 == 1;
        let mut k = 0;
        while k < out.len() {
            let (r0, r1) = (self.spans[cz as usize], self.spans[cz as usize + 1]);
            let at = |s: RowSpan, x: u32| {
                if x >= s.lo && x < s.hi {
                    s.offset + (x - s.lo)
                } else {
                    self.sentinel()
                }
            };
            // Cells `cx` with `lo <= cx` and `cx + 1 < hi` have all four corners stored.
            let (lo, hi) = (r0.lo.max(r1.lo), r0.hi.min(r1.hi));
            let (base0, base1) = (r0.offset.wrapping_sub(r0.lo), r1.offset.wrapping_sub(r1.lo));
            while cx < cells && k < out.len() {
                if !odd && cx >= lo && cx + 1 < hi && out.len() - k >= 2 {
                    // A run of such whole cells: indices by offset, no range tests.
                    let run = (hi - 1 - cx).min(((out.len() - k) / 2) as u32);
                    for (x, pair) in (cx..cx + run).zip(out[k..].chunks_exact_mut(2)) {
                        let (a, c) = (base0.wrapping_add(x), base1.wrapping_add(x));
                        pair[0] = [a, a + 1, c];
                        pair[1] = [a + 1, c + 1, c];
                    }
                    k += 2 * run as usize;
                    cx += run;
                    continue;
                }
                let (a, b) = (at(r0, cx), at(r0, cx + 1));
                let (c, d) = (at(r1, cx), at(r1, cx + 1));
                if !odd {
                    out[k] = [a, b, c];
                    k += 1;
                    if k == out.len() {
                        break;
                    }
                }
                out[k] = [b, d, c];
                k += 1;
                odd = false;
                cx += 1;
            }
            cx = 0;
            cz += 1;
        }
    }

    /// The parts of `start..end` that may hold a triangle with all corners stored, as runs
    /// passed to `each` in order; every other triangle of the run has a dropped corner (maps
    /// to the sentinel). Conservative: a row's cells that may hold such a triangle lie in
    /// `max(lo, lo') - 1 ..= min(hi, hi') - 1` of its two rows' spans (none when either span
    /// is empty).
    pub fn live_runs(&self, start: usize, end: usize, each: &mut dyn FnMut(usize, usize)) {
        if start >= end {
            return;
        }
        let cells = (self.n - 1) as usize;
        for cz in start / 2 / cells..=(end - 1) / 2 / cells {
            let (r0, r1) = (self.spans[cz], self.spans[cz + 1]);
            if r0.is_empty() || r1.is_empty() {
                continue;
            }
            let lo = (r0.lo.max(r1.lo) as usize).saturating_sub(1);
            let hi = (r0.hi.min(r1.hi) as usize).saturating_sub(1).min(cells - 1);
            if hi < lo {
                continue;
            }
            // The row's triangles in those cells (two per cell), within the run.
            let row = 2 * cz * cells;
            let (a, b) = ((row + 2 * lo).max(start), (row + 2 * hi + 2).min(end));
            if a < b {
                each(a, b);
            }
        }
    }

    /// Builds the grid with every row and vertex, stage 1 at time `t0` for the heights.
    pub fn build(scene: &Scene) -> Self {
        let n = scene.ocean.n;
        Self::build_rows(scene, (0..n).collect(), |_| (0, n))
    }

    /// Builds the grid over the grid rows `rows` (ascending, the first and the last among
    /// them), storing columns `hull(r)` (`lo..hi`) of kept row `r`, with the scene's stage 1
    /// for their heights.
    pub fn build_rows(
        scene: &Scene,
        rows: Vec<u32>,
        hull: impl Fn(usize) -> (u32, u32) + Sync,
    ) -> Self {
        let n = scene.ocean.n;
        let l = scene.ocean.l;
        debug_assert!(rows.first() == Some(&0) && rows.last() == Some(&(n - 1)));
        debug_assert!(rows.windows(2).all(|w| w[0] < w[1]));
        let ranges: Vec<(u32, u32)> = (0..rows.len()).into_par_iter().map(&hull).collect();
        let mut spans = Vec::with_capacity(rows.len());
        let mut offset = 0u32;
        for (lo, hi) in ranges {
            spans.push(RowSpan { lo, hi, offset });
            offset += hi - lo;
        }
        OceanGrid {
            n,
            l,
            rows,
            spans,
            coords: coords(n, l),
            stage1: Some(Stage1::new(scene)),
            stored: offset,
        }
    }
}

crate::lane::simd_kernel_avx512! {
    /// Stage-1 heights of one stored row (`xs`: the rest coordinates of its span's columns;
    /// `z`: the row's).
    fn stage1_row(stage1: &Stage1, xs: &[f32], z: f32, row: &mut [f32])
        => stage1_row_lanes
}

/// A lane group of columns at a time (eight or sixteen); the last group repeats its final
/// column.
#[inline(always)]
fn stage1_row_lanes<L: Lane>(stage1: &Stage1, xs: &[f32], z: f32, row: &mut [f32]) {
    let pz = L::splat(z);
    for k0 in (0..row.len()).step_by(L::LANES) {
        let count = L::LANES.min(row.len() - k0);
        let h = stage1
            .height_lanes(load_clamped::<L>(xs, k0), pz)
            .to_array();
        row[k0..k0 + count].copy_from_slice(&h.as_ref()[..count]);
    }
}

/// Stage 1 of SCENE.md ("Displacement, stage 1"), with the per-wave constants hoisted.
#[derive(Clone, Debug)]
pub struct Stage1 {
    t: f32,
    chop: f32,
    height_mod: [f32; 2],
    /// Per wave: amplitude, wavelength, speed, direction, phase = ofNoise(0.1 j) * 2pi.
    waves: Vec<(f32, f32, f32, Vec2, f32)>,
}

impl Stage1 {
    pub fn new(scene: &Scene) -> Self {
        let w = &scene.waves;
        let waves = (0..w.amplitude.len())
            .map(|j| {
                (
                    w.amplitude[j],
                    w.wavelength[j],
                    w.speed[j],
                    Vec2::from(w.direction[j]),
                    of_noise1(0.1 * j as f32) * TAU,
                )
            })
            .collect();
        Stage1 {
            t: scene.ocean.t0,
            chop: scene.ocean.chop,
            height_mod: scene.ocean.height_mod,
            waves,
        }
    }

    /// Stage-1 height at rest position `(x, z)`.
    pub fn height(&self, x: f32, z: f32) -> f32 {
        self.height_lanes(x, z)
    }

    /// Stage-1 height for every lane: the one copy of ofApp::gerstnerWave's formula.
    #[inline(always)]
    pub fn height_lanes<L: Lane>(&self, x: L, z: L) -> L {
        let c = L::splat;
        let t = self.t;
        // ofNoise(0.01x, 0.01z) drives both the wavelength and the amplitude jitter.
        let n1 = of_noise2_lanes(c(0.01) * x, c(0.01) * z);
        let angle = of_noise2_lanes(c(0.02) * x, c(0.02) * z) * c(0.2);
        let (sa, ca) = sin_cos_poly(angle);
        let mut y = c(0.0);
        // k = 2pi / (lambda_j (0.9 + 0.6 n1)): one division for the five waves.
        let inv_jitter = c(1.0) / (c(0.9) + c(0.6) * n1);
        for &(a, lambda, speed, d, phase) in &self.waves {
            let k = c(TAU / lambda) * inv_jitter;
            let (dx, dz) = (c(d.x), c(d.y));
            let dir = V2::new(dx * ca - dz * sa, dx * sa + dz * ca);
            let a = c(a) * (c(0.8) + c(0.4) * n1);
            y = y + a * (k * dir.dot(V2::new(x, z)) - c(speed * t) + c(phase)).sin();
        }
        if self.chop != 0.0 {
            let amp = c(1.0) + c(2.0) * of_noise3_lanes(c(0.1) * x, c(0.1) * z, c(0.5 * t));
            let lambda_c = c(10.0) + c(5.0) * of_noise2_lanes(c(0.05) * x, c(0.05) * z);
            y = y + c(self.chop) * amp * (c(TAU) / lambda_c * (x + z) - c(10.0 * t)).sin();
        }
        let hm = of_noise2_lanes(c(0.005) * x, c(0.005) * z);
        y * (c(self.height_mod[0]) + c(self.height_mod[1]) * hm)
    }
}

/// Conservative bounds of the total displacement (both stages), for culling.
///
/// Vertical: stage 1 `(sum a * 1.2 + 3 chop) * max height_mod` plus stage 2
/// `sum a * 1.1 + 0.7 chop`; horizontal: stage 2's `sum steep/(5k) <= 0.25 * 1.15 lambda / (5*2pi)`
/// per axis. ofNoise can leave `[0, 1]` slightly, so 10 % is added.
pub fn displacement_bounds(scene: &Scene) -> (f32, f32) {
    let w = &scene.waves;
    let a: f32 = w.amplitude.iter().sum();
    let lam: f32 = w.wavelength.iter().sum();
    let hm = &scene.ocean.height_mod;
    let hm_max = hm[0].abs() + hm[1].abs();
    let chop = scene.ocean.chop;
    let vertical = (a * 1.2 + 3.0 * chop) * hm_max + a * 1.1 + 0.7 * chop;
    let horizontal = 0.25 * 1.15 * lam / (5.0 * TAU);
    (vertical * 1.1 + 1.0, horizontal * 1.1 + 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn live_runs_leave_out_only_triangles_with_a_dropped_corner() {
        // Random spans per row (some empty, some the whole row), random runs: the live runs
        // are ordered, disjoint and inside the run; every triangle outside them has a
        // sentinel corner, and every triangle with all corners stored is inside one.
        let mut rng = crate::geometry::rng::Rng::new(9);
        let n = 40u32;
        let (mut left_out, mut kept) = (0, 0);
        for _ in 0..200 {
            let mut offset = 0;
            let spans: Vec<RowSpan> = (0..n)
                .map(|_| {
                    let (lo, hi) = match rng.uniform(0.0, 4.0) as u32 {
                        0 => (0, 0),
                        1 => (0, n),
                        _ => {
                            let a = rng.uniform(0.0, n as f32) as u32;
                            let b = rng.uniform(0.0, n as f32) as u32;
                            (a.min(b), a.max(b))
                        }
                    };
                    let s = RowSpan { lo, hi, offset };
                    offset += hi - lo;
                    s
                })
                .collect();
            let grid = OceanGrid {
                n,
                l: 10.0,
                rows: (0..n).collect(),
                spans,
                coords: coords(n, 10.0),
                stage1: None,
                stored: offset,
            };
            let total = grid.triangle_count();
            for _ in 0..50 {
                let start = rng.uniform(0.0, total as f32) as usize;
                let len = rng.uniform(1.0, 200.0) as usize;
                let end = (start + len).min(total);
                let mut live = vec![false; end - start];
                let mut last = start;
                grid.live_runs(start, end, &mut |a, b| {
                    assert!(last <= a && a < b && b <= end, "{a}..{b} in {start}..{end}");
                    last = b;
                    live[a - start..b - start].fill(true);
                });
                for (t, &l) in (start..end).zip(&live) {
                    let dropped = grid.triangle(t).contains(&grid.sentinel());
                    if !l {
                        assert!(dropped, "{t} left out with all corners stored");
                        left_out += 1;
                    } else if !dropped {
                        kept += 1;
                    }
                }
            }
        }
        assert!(
            left_out > 50_000 && kept > 50_000,
            "{left_out} left out, {kept} kept"
        );
    }
}
