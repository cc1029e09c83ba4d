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
/// to nearest (halves up). The standard counts are powers of two, divided by a shift (a
/// division by a count known only at run time was a `div` per channel and pixel).
#[inline]
pub fn resolve_box(sum: [u32; 3], n: u32) -> [u8; 3] {
    if n.is_power_of_two() {
        let s = n.trailing_zeros();
        sum.map(|v| ((v + n / 2) >> s) as u8)
    } else {
        sum.map(|v| ((v + n / 2) / n) as u8)
    }
}

/// Resolves one row: its pixels' bytes from their samples' colours.
type RowResolve<'a> = dyn Fn(&mut [u8], &[[u8; 3]]) + Sync + 'a;

/// The image from per-sample colours (`samples` per pixel, pixel-major), rows in parallel.
pub fn resolve(colors: Vec<[u8; 3]>, width: u32, height: u32, samples: usize) -> Image {
    let rows = |f: &RowResolve<'_>| {
        let mut data = vec![0u8; width as usize * height as usize * 3];
        data.par_chunks_mut(width as usize * 3)
            .zip(colors.par_chunks(width as usize * samples))
            .for_each(|(row, cells)| f(row, cells));
        data
    };
    let data = match samples {
        // One sample per pixel: the colours are the image, as they lie.
        1 => colors.into_flattened(),
        // The standard counts with the count known at compile time (the division by it a
        // shift), any other as it comes.
        2 => rows(&resolve_row::<2>),
        4 => rows(&resolve_row::<4>),
        8 => rows(&resolve_row::<8>),
        16 => rows(&resolve_row::<16>),
        n => rows(&|row, cells| {
            for (px, s) in row.chunks_exact_mut(3).zip(cells.chunks_exact(n)) {
                px.copy_from_slice(&resolve_box(sum_samples(s), n as u32));
            }
        }),
    };
    Image {
        width,
        height,
        data,
    }
}

/// The channel sums of some sample colours.
#[inline(always)]
pub fn sum_samples(samples: &[[u8; 3]]) -> [u32; 3] {
    let mut sum = [0u32; 3];
    for c in samples {
        for k in 0..3 {
            sum[k] += c[k] as u32;
        }
    }
    sum
}

/// One row's pixels from their `N` samples each.
fn resolve_row<const N: usize>(row: &mut [u8], cells: &[[u8; 3]]) {
    for (px, s) in row.chunks_exact_mut(3).zip(cells.chunks_exact(N)) {
        px.copy_from_slice(&resolve_box(sum_samples(s), N as u32));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_resolve_is_the_rounded_mean_for_every_sum() {
        // Shifts for the power-of-two counts, division for the rest: every possible sum.
        for n in 1..=16u32 {
            for v in 0..=255 * n {
                let want = ((v as f64 / n as f64) + 0.5).floor() as u8;
                assert_eq!(resolve_box([v, 0, v], n), [want, 0, want], "{v} / {n}");
            }
        }
    }

    #[test]
    fn resolve_is_each_pixels_rounded_mean_at_every_count() {
        // Every standard count (and one that is not) on random colours: each pixel is the
        // rounded mean of its own samples, channel by channel.
        let mut rng = crate::geometry::rng::Rng::new(5);
        let (w, h) = (7u32, 5u32);
        for n in [1usize, 2, 3, 4, 8, 16] {
            let colors: Vec<[u8; 3]> = (0..w as usize * h as usize * n)
                .map(|_| [0; 3].map(|_| rng.uniform(0.0, 256.0).min(255.0) as u8))
                .collect();
            let img = resolve(colors.clone(), w, h, n);
            assert_eq!(img.data.len(), w as usize * h as usize * 3);
            for (p, s) in colors.chunks_exact(n).enumerate() {
                for k in 0..3 {
                    let total: u32 = s.iter().map(|c| c[k] as u32).sum();
                    let mean = (total as f64 / n as f64 + 0.5).floor() as u8;
                    assert_eq!(img.data[p * 3 + k], mean, "{n} samples, pixel {p}");
                }
            }
        }
    }
}
