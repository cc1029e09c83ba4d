//! Resolve: the float-to-8-bit conversion that shading applies to every colour it writes
//! (values clamped to `[0, 1]` and rounded to nearest, `round(c * 255)`, as a GPU's unorm
//! conversion; NaN becomes 0), and the multisample resolve: a box filter, the mean of the
//! pixel's 8-bit sample colours rounded to nearest (what `glBlitFramebuffer` from a
//! multisampled framebuffer does on common GPUs).

use crate::Image;
use rayon::prelude::*;

/// `round(clamp(c, 0, 1) * 255)`, NaN to 0.
#[inline]
pub fn to_unorm8(c: f32) -> u8 {
    if c.is_nan() {
        0
    } else {
        (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
    }
}

/// The box resolve of `n` samples whose 8-bit colours add up to `sum`: their mean, rounded
/// to nearest (halves up).
#[inline]
pub fn resolve_box(sum: [u32; 3], n: u32) -> [u8; 3] {
    sum.map(|v| ((v + n / 2) / n) as u8)
}

/// The image from per-sample colours (`samples` per pixel, pixel-major), rows in parallel.
pub fn resolve(colors: Vec<[u8; 3]>, width: u32, height: u32, samples: usize) -> Image {
    if samples == 1 {
        let data = colors.into_iter().flatten().collect();
        return Image {
            width,
            height,
            data,
        };
    }
    let mut data = vec![0u8; width as usize * height as usize * 3];
    data.par_chunks_mut(width as usize * 3)
        .zip(colors.par_chunks(width as usize * samples))
        .for_each(|(row, cells)| {
            for (px, s) in row.chunks_exact_mut(3).zip(cells.chunks_exact(samples)) {
                let mut sum = [0u32; 3];
                for c in s {
                    for k in 0..3 {
                        sum[k] += c[k] as u32;
                    }
                }
                px.copy_from_slice(&resolve_box(sum, samples as u32));
            }
        });
    Image {
        width,
        height,
        data,
    }
}
