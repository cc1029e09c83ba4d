//! Conservative culling of the ocean grid in square blocks of cells, before the vertex stage.
//!
//! A block's box is its rest extent padded by [`displacement_bounds`]; a block whose box lies
//! wholly outside a frustum plane can produce no visible triangle. A vertex is shaded when any
//! block around it may be seen (each row stores the hull of those, [`BlockMask::row_span`]);
//! every triangle of a culled block is then dropped by setup.

use super::camera::Camera;
use super::ocean::{displacement_bounds, grid_coord};
use crate::scene::Scene;
use glam::Vec3;

/// Cells per block side.
pub const BLOCK: u32 = 32;

pub struct BlockMask {
    /// Blocks per side.
    pub blocks: u32,
    pub visible: Vec<bool>,
}

impl BlockMask {
    pub fn new(scene: &Scene, camera: &Camera) -> Self {
        let (n, l) = (scene.ocean.n, scene.ocean.l);
        let coord = |i| grid_coord(n, l, i);
        let cells = n - 1;
        let blocks = cells.div_ceil(BLOCK);
        let (vpad, hpad) = displacement_bounds(scene);
        let mut visible = Vec::with_capacity((blocks * blocks) as usize);
        for bz in 0..blocks {
            for bx in 0..blocks {
                let (x0, x1) = (bx * BLOCK, ((bx + 1) * BLOCK).min(cells));
                let (z0, z1) = (bz * BLOCK, ((bz + 1) * BLOCK).min(cells));
                let lo = Vec3::new(coord(x0) - hpad, -vpad, coord(z0) - hpad);
                let hi = Vec3::new(coord(x1) + hpad, vpad, coord(z1) + hpad);
                visible.push(camera.may_see_box(lo, hi));
            }
        }
        BlockMask { blocks, visible }
    }

    /// The block rows (inclusive) holding the cells of the vertices of grid row `z` whose
    /// neighbouring kept rows are `prev` and `next` (none at the grid's edge; `z - 1` and
    /// `z + 1` with every row kept): their cells span the grid rows from `prev` to `next`.
    pub fn block_rows(prev: Option<u32>, z: u32, next: Option<u32>, n: u32) -> Option<(u32, u32)> {
        cell_blocks(prev, z, next, n)
    }

    /// The hull `lo..hi` of the columns `x` of an `n`-vertex grid row whose cells lie in
    /// block rows `rows` ([`BlockMask::block_rows`]) that feed a block that may be seen
    /// (their cells `x - 1` and `x` in those rows), found from the blocks alone; `(0, 0)` if
    /// none.
    pub fn row_span(&self, rows: Option<(u32, u32)>, n: u32) -> (u32, u32) {
        let Some((bz0, bz1)) = rows else {
            return (0, 0);
        };
        let seen =
            |bx: u32| (bz0..bz1 + 1).any(|bz| self.visible[(bz * self.blocks + bx) as usize]);
        let Some(first) = (0..self.blocks).find(|&bx| seen(bx)) else {
            return (0, 0);
        };
        let last = (first..self.blocks)
            .rev()
            .find(|&bx| seen(bx))
            .unwrap_or(first);
        // Column `first * BLOCK` is the first corner of a cell in block `first`; the last
        // cell of block `last` has its right corner at `(last + 1) * BLOCK` (or the grid's
        // last column).
        (first * BLOCK, ((last + 1) * BLOCK).min(n - 1) + 1)
    }
}

/// The blocks (inclusive range along one axis) of the cells with a corner at grid line `v`
/// of an `n`-vertex grid, whose neighbouring kept lines are `lo` and `hi` (none at the edge):
/// cells `lo ..= hi - 1`, clamped to the `n - 1` cells; `None` if there are none.
#[inline]
fn cell_blocks(lo: Option<u32>, v: u32, hi: Option<u32>, n: u32) -> Option<(u32, u32)> {
    let first = lo.unwrap_or(v) as i64;
    let last = hi.map_or(v as i64 - 1, |h| h as i64 - 1).min(n as i64 - 2);
    (first <= last).then_some((first as u32 / BLOCK, last as u32 / BLOCK))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rng::Rng;

    /// A mask over the blocks of an `n`-vertex grid, each block seen with probability `p`.
    fn random_mask(rng: &mut Rng, n: u32, p: f32) -> BlockMask {
        let blocks = (n - 1).div_ceil(BLOCK);
        let visible = (0..blocks * blocks)
            .map(|_| rng.uniform(0.0, 1.0) < p)
            .collect();
        BlockMask { blocks, visible }
    }

    /// The rule per vertex, the specification [`BlockMask::row_span`] is held to: column `x`
    /// of a row whose cells lie in block rows `rows` is needed when one of its cells (`x - 1`
    /// or `x`, inside the grid) in those rows lies in a seen block.
    fn vertex_needed_in(mask: &BlockMask, x: u32, rows: Option<(u32, u32)>, n: u32) -> bool {
        let xn = (x + 1 < n).then_some(x + 1);
        let (Some((bx0, bx1)), Some((bz0, bz1))) = (cell_blocks(x.checked_sub(1), x, xn, n), rows)
        else {
            return false;
        };
        (bz0..=bz1).any(|bz| (bx0..=bx1).any(|bx| mask.visible[(bz * mask.blocks + bx) as usize]))
    }

    #[test]
    fn vertices_are_needed_where_a_block_around_them_is_seen() {
        // The culling rule written out, every row kept: vertex (x, z) is needed when one of
        // the cells it is a corner of (x - 1 or x, z - 1 or z, inside the grid) lies in a
        // seen block.
        let mut rng = Rng::new(5);
        for _ in 0..40 {
            let n = 2 + (rng.uniform(0.0, 100.0) as u32);
            let p = rng.uniform(0.0, 1.0);
            let mask = random_mask(&mut rng, n, p);
            let cells = |v: u32| [v.checked_sub(1), (v + 1 < n).then_some(v)];
            let next = |z: u32| (z + 1 < n).then_some(z + 1);
            for z in 0..n {
                for x in 0..n {
                    let want = cells(z).iter().flatten().any(|&cz| {
                        cells(x).iter().flatten().any(|&cx| {
                            mask.visible[((cz / BLOCK) * mask.blocks + cx / BLOCK) as usize]
                        })
                    });
                    let rows = BlockMask::block_rows(z.checked_sub(1), z, next(z), n);
                    assert_eq!(
                        vertex_needed_in(&mask, x, rows, n),
                        want,
                        "n {n} ({x}, {z})"
                    );
                }
            }
        }
    }

    #[test]
    fn row_spans_are_the_hull_of_the_needed_columns() {
        // Every row, with its neighbouring kept rows up to 16 rows away: the span found from
        // the blocks is the hull of the columns the per-vertex rule accepts.
        let mut rng = Rng::new(8);
        let mut nonempty = 0;
        for _ in 0..60 {
            let n = 2 + (rng.uniform(0.0, 200.0) as u32);
            let p = rng.uniform(0.0, 0.3);
            let mask = random_mask(&mut rng, n, p);
            for z in 0..n {
                let step = |rng: &mut Rng| 1 + rng.uniform(0.0, 16.0) as u32;
                let prev = z.checked_sub(step(&mut rng).min(z)).filter(|&p| p < z);
                let next = Some(z + step(&mut rng)).filter(|&v| v < n);
                let rows = BlockMask::block_rows(prev, z, next, n);
                let needed: Vec<u32> = (0..n)
                    .filter(|&x| vertex_needed_in(&mask, x, rows, n))
                    .collect();
                let want = match (needed.first(), needed.last()) {
                    (Some(&lo), Some(&hi)) => (lo, hi + 1),
                    _ => (0, 0),
                };
                assert_eq!(
                    mask.row_span(rows, n),
                    want,
                    "n {n}, rows {prev:?} {z} {next:?}"
                );
                nonempty += (want.1 > 0) as u32;
            }
        }
        assert!(nonempty > 500, "{nonempty} rows with a span");
    }
}
