//! Rasterization into a visibility buffer, one tile at a time.
//!
//! For each primitive of a tile, in submission order, every covered sample (fill rule of
//! [`Setup`]) is depth-tested with `less` against the tile's depth (cleared to 1.0, as
//! glClearDepth) and, on success, its depth and primitive reference are written. The result
//! per pixel is exactly what a forward renderer with depth test `less` and depth writes on
//! would keep, so shading can run once per pixel afterwards.

use super::bin::{Bins, TILE};
use super::draw::{PrimRef, Prims, NONE};
use super::setup::Setup;
use super::stats::Counters;
use rayon::prelude::*;

/// The visibility buffer of one tile.
pub struct TileVis {
    pub x0: u32,
    pub y0: u32,
    pub w: u32,
    pub h: u32,
    pub depth: Vec<f32>,
    pub ids: Vec<PrimRef>,
    pub counters: Counters,
}

/// Rasterizes every tile in parallel; tiles come back in row-major order.
pub fn raster(prims: &Prims<'_>, bins: &Bins, width: u32, height: u32) -> Vec<TileVis> {
    (0..bins.tile_count())
        .into_par_iter()
        .map(|t| {
            let tx = t as u32 % bins.tiles_x;
            let ty = t as u32 / bins.tiles_x;
            raster_tile(prims, bins.tile(t), tx * TILE, ty * TILE, width, height)
        })
        .collect()
}

fn raster_tile(
    prims: &Prims<'_>,
    list: impl Iterator<Item = PrimRef>,
    x0: u32,
    y0: u32,
    width: u32,
    height: u32,
) -> TileVis {
    let w = TILE.min(width - x0);
    let h = TILE.min(height - y0);
    let mut vis = TileVis {
        x0,
        y0,
        w,
        h,
        depth: vec![1.0; (w * h) as usize],
        ids: vec![NONE; (w * h) as usize],
        counters: Counters::default(),
    };
    let (tx1, ty1) = ((x0 + w - 1) as i32, (y0 + h - 1) as i32);
    for r in list {
        let Ok(s) = Setup::new(prims.positions(r), width, height) else {
            continue;
        };
        let bx0 = s.min_x.max(x0 as i32);
        let by0 = s.min_y.max(y0 as i32);
        let bx1 = s.max_x.min(tx1);
        let by1 = s.max_y.min(ty1);
        if bx0 > bx1 || by0 > by1 {
            continue;
        }
        let edges = s.edges_from(bx0, by0);
        let plane = s.depth_plane();
        let mut row = edges.map(|e| e.origin);
        for py in by0..=by1 {
            let mut e = row;
            let base = ((py as u32 - y0) * w) as usize;
            for px in bx0..=bx1 {
                if s.inside(e) {
                    vis.counters.fragments += 1;
                    let z = plane.depth(e);
                    let i = base + (px as u32 - x0) as usize;
                    if z < vis.depth[i] {
                        vis.depth[i] = z;
                        vis.ids[i] = r;
                    } else {
                        vis.counters.depth_rejected += 1;
                    }
                }
                e[0] += edges[0].step_x;
                e[1] += edges[1].step_x;
                e[2] += edges[2].step_x;
            }
            row[0] += edges[0].step_y;
            row[1] += edges[1].step_y;
            row[2] += edges[2].step_y;
        }
    }
    vis
}
