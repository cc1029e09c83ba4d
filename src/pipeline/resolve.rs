//! Resolve: shaded tiles into one 8-bit RGB image, and the float-to-8-bit conversion that
//! shading applies: values are clamped to `[0, 1]` and rounded to nearest (`round(c * 255)`,
//! as a GPU's unorm conversion); NaN becomes 0.

use super::raster::TileVis;
use super::shade::TileColor;
use crate::Image;

/// `round(clamp(c, 0, 1) * 255)`, NaN to 0.
#[inline]
pub fn to_unorm8(c: f32) -> u8 {
    if c.is_nan() {
        0
    } else {
        (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
    }
}

pub fn resolve(tiles: &[TileVis], colors: &[TileColor], width: u32, height: u32) -> Image {
    let mut data = vec![0u8; width as usize * height as usize * 3];
    for (vis, col) in tiles.iter().zip(colors) {
        for j in 0..vis.h {
            let row = ((vis.y0 + j) * width + vis.x0) as usize * 3;
            for i in 0..vis.w {
                let o = row + i as usize * 3;
                data[o..o + 3].copy_from_slice(&col.rgb[(j * vis.w + i) as usize]);
            }
        }
    }
    Image {
        width,
        height,
        data,
    }
}
