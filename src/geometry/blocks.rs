//! Conservative culling of the ocean grid in square blocks of cells, before the vertex stage.
//!
//! A block's box is its rest extent padded by [`displacement_bounds`]; a block whose box lies
//! wholly outside a frustum plane can produce no visible triangle. A vertex is shaded when any
//! block around it may be seen; every triangle of a culled block is then dropped by setup.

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

    /// Whether vertex `(x, z)` of an `n`-vertex grid feeds a block that may be seen.
    pub fn vertex_needed(&self, x: u32, z: u32, n: u32) -> bool {
        let around = |v: u32| {
            let lo = if v >= 1 { Some((v - 1) / BLOCK) } else { None };
            let hi = if v + 1 < n { Some(v / BLOCK) } else { None };
            [lo, hi]
        };
        let (xs, zs) = (around(x), around(z));
        zs.iter().flatten().any(|&bz| {
            xs.iter()
                .flatten()
                .any(|&bx| self.visible[(bz * self.blocks + bx) as usize])
        })
    }
}
