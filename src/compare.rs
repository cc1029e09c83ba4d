//! Image comparison: how far a test image is from a reference, by standard metrics (FLIP,
//! PSNR, SSIM, mean absolute error) and in pictures (the FLIP error map, a side-by-side
//! panel).
//!
//! FLIP is NVIDIA's perceptual difference (LDR-FLIP, `nv-flip`: 0 for no visible difference,
//! 1 for the largest), evaluated at 67 pixels per degree (a 0.7 m viewing distance from a
//! 24-inch 4K monitor, FLIP's default). Its statistics here are over every pixel of the
//! error map, unweighted. PSNR is over the 8-bit RGB values; SSIM is the mean SSIM of 8x8
//! windows of the luma (`image-compare`'s MSSIM).

use crate::output::legend::{text, with_legend, Key, MAGMA};
use crate::{Error, Image};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Statistics of a FLIP error map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlipStats {
    pub mean: f64,
    pub median: f64,
    pub p95: f64,
    pub p99: f64,
    pub max: f64,
}

/// How a test image differs from its reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub width: u32,
    pub height: u32,
    pub flip: FlipStats,
    /// Peak signal-to-noise ratio in dB over the RGB values; `None` for identical images
    /// (infinite).
    pub psnr_db: Option<f64>,
    /// Mean SSIM of the luma, 1 for identical images.
    pub ssim: f64,
    /// Mean absolute difference per channel, in 8-bit levels.
    pub mean_abs_error: f64,
    /// Pixels where any channel differs.
    pub pixels_different: u64,
}

fn same_size(a: &Image, b: &Image) -> Result<(), Error> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Invalid(format!(
            "images differ in size: reference {}x{}, test {}x{} (--resize scales the test image)",
            a.width, a.height, b.width, b.height
        )));
    }
    Ok(())
}

/// Mean absolute difference per channel, in 8-bit levels (0 for identical images).
pub fn mean_abs_error(a: &Image, b: &Image) -> Result<f64, Error> {
    same_size(a, b)?;
    let sum: u64 = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(&x, &y)| x.abs_diff(y) as u64)
        .sum();
    Ok(sum as f64 / a.data.len().max(1) as f64)
}

/// PSNR in dB over 8-bit values; `None` when the images are identical.
pub fn psnr(a: &Image, b: &Image) -> Result<Option<f64>, Error> {
    same_size(a, b)?;
    let se: f64 = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(&x, &y)| (x as f64 - y as f64).powi(2))
        .sum();
    if se == 0.0 {
        return Ok(None);
    }
    let mse = se / a.data.len() as f64;
    Ok(Some(10.0 * (255.0 * 255.0 / mse).log10()))
}

fn rgb_image(img: &Image) -> image::RgbImage {
    image::RgbImage::from_raw(img.width, img.height, img.data.clone())
        .expect("an Image holds width * height * 3 bytes")
}

/// Mean SSIM of the luma over 8x8 windows (1 for identical images).
pub fn ssim(a: &Image, b: &Image) -> Result<f64, Error> {
    same_size(a, b)?;
    let luma = |i: &Image| image::DynamicImage::ImageRgb8(rgb_image(i)).into_luma8();
    image_compare::gray_similarity_structure(
        &image_compare::Algorithm::MSSIMSimple,
        &luma(a),
        &luma(b),
    )
    .map(|s| s.score)
    .map_err(|e| Error::Invalid(format!("SSIM: {e}")))
}

/// The FLIP error map (one value in `[0, 1]` per pixel, row-major).
pub fn flip_map(reference: &Image, test: &Image) -> Result<Vec<f32>, Error> {
    same_size(reference, test)?;
    let (w, h) = (reference.width, reference.height);
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &reference.data);
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &test.data);
    Ok(nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec())
}

/// Mean, median, 95th and 99th percentile and maximum of an error map (nearest rank).
pub fn flip_stats(map: &[f32]) -> FlipStats {
    let mut v: Vec<f32> = map.to_vec();
    v.sort_unstable_by(f32::total_cmp);
    let at = |q: f64| {
        if v.is_empty() {
            0.0
        } else {
            v[((v.len() - 1) as f64 * q).round() as usize] as f64
        }
    };
    FlipStats {
        mean: map.iter().map(|&x| x as f64).sum::<f64>() / map.len().max(1) as f64,
        median: at(0.5),
        p95: at(0.95),
        p99: at(0.99),
        max: at(1.0),
    }
}

/// Every metric, and the FLIP error map.
pub fn compare(reference: &Image, test: &Image) -> Result<(Comparison, Vec<f32>), Error> {
    let map = flip_map(reference, test)?;
    let pixels_different = reference
        .data
        .chunks_exact(3)
        .zip(test.data.chunks_exact(3))
        .filter(|(a, b)| a != b)
        .count() as u64;
    let c = Comparison {
        width: reference.width,
        height: reference.height,
        flip: flip_stats(&map),
        psnr_db: psnr(reference, test)?,
        ssim: ssim(reference, test)?,
        mean_abs_error: mean_abs_error(reference, test)?,
        pixels_different,
    };
    Ok((c, map))
}

/// An image file as 8-bit RGB (any format the `image` crate reads here; 16-bit and alpha
/// are converted). Errors name the path.
pub fn load(path: &Path) -> Result<Image, Error> {
    let img = image::ImageReader::open(path)
        .map_err(|e| Error::Invalid(format!("{}: cannot read: {e}", path.display())))?
        .with_guessed_format()
        .map_err(|e| Error::Invalid(format!("{}: cannot read: {e}", path.display())))?
        .decode()
        .map_err(|e| Error::Invalid(format!("{}: not a readable image: {e}", path.display())))?
        .into_rgb8();
    Ok(Image {
        width: img.width(),
        height: img.height(),
        data: img.into_raw(),
    })
}

/// `img` scaled to `width x height` (bilinear).
pub fn resize(img: &Image, width: u32, height: u32) -> Image {
    let out = image::imageops::resize(
        &rgb_image(img),
        width,
        height,
        image::imageops::FilterType::Triangle,
    );
    Image {
        width,
        height,
        data: out.into_raw(),
    }
}

/// The error map in the magma colour map, without a legend.
fn magma(map: &[f32], width: u32, height: u32) -> Image {
    Image {
        width,
        height,
        data: map.iter().flat_map(|&v| MAGMA.at(v)).collect(),
    }
}

fn flip_ticks() -> Vec<(f32, String)> {
    (0..=4)
        .map(|i| (i as f32 / 4.0, format!("{:.2}", i as f32 / 4.0)))
        .collect()
}

/// The FLIP error map in magma with a colour bar (0 to 1) and the mean in the title.
pub fn diff_image(map: &[f32], width: u32, height: u32, stats: &FlipStats) -> Image {
    let title = format!(
        "FLIP error (mean {:.4}, p99 {:.4}, max {:.4})",
        stats.mean, stats.p99, stats.max
    );
    let ticks = flip_ticks();
    with_legend(
        &magma(map, width, height),
        &title,
        &Key::Bar {
            map: MAGMA,
            ticks: &ticks,
        },
    )
}

/// Reference | FLIP difference | test side by side, each labelled, over the FLIP colour bar.
pub fn panel(reference: &Image, test: &Image, map: &[f32], stats: &FlipStats) -> Image {
    let (w, h) = (reference.width, reference.height);
    let gap = 4u32;
    let pw = 3 * w + 2 * gap;
    let s = (pw / 640).clamp(1, 4);
    let label_h = 12 * s;
    let mut pm = tiny_skia::Pixmap::new(pw, label_h).expect("panel size is positive");
    pm.fill(tiny_skia::Color::from_rgba8(24, 24, 28, 255));
    let diff = magma(map, w, h);
    let parts = [
        (reference, "reference"),
        (&diff, "FLIP difference"),
        (test, "test"),
    ];
    for (k, (_, label)) in parts.iter().enumerate() {
        let x = (k as u32 * (w + gap) + 2 * s) as f32;
        text(&mut pm, x, 2.0 * s as f32, s as f32, label, [230, 230, 230]);
    }
    let mut data = Vec::with_capacity(pw as usize * (h + label_h) as usize * 3);
    for p in pm.pixels() {
        data.extend_from_slice(&[p.red(), p.green(), p.blue()]);
    }
    for y in 0..h {
        for (k, (img, _)) in parts.iter().enumerate() {
            let row = (y * w * 3) as usize;
            data.extend_from_slice(&img.data[row..row + w as usize * 3]);
            if k < 2 {
                data.extend(std::iter::repeat_n(24u8, gap as usize * 3));
            }
        }
    }
    let pic = Image {
        width: pw,
        height: h + label_h,
        data,
    };
    let title = format!(
        "FLIP mean {:.4}, median {:.4}, p95 {:.4}, p99 {:.4}, max {:.4}",
        stats.mean, stats.median, stats.p95, stats.p99, stats.max
    );
    let ticks = flip_ticks();
    with_legend(
        &pic,
        &title,
        &Key::Bar {
            map: MAGMA,
            ticks: &ticks,
        },
    )
}

impl Comparison {
    /// The human-readable summary.
    pub fn text(&self) -> String {
        let f = &self.flip;
        let psnr = self
            .psnr_db
            .map_or("inf (identical)".to_string(), |p| format!("{p:.2} dB"));
        format!(
            "{}x{}\nFLIP  mean {:.5}  median {:.5}  p95 {:.5}  p99 {:.5}  max {:.5}\n\
             PSNR  {psnr}\nSSIM  {:.5}\nmean absolute error {:.4} levels, {} pixels differ\n",
            self.width,
            self.height,
            f.mean,
            f.median,
            f.p95,
            f.p99,
            f.max,
            self.ssim,
            self.mean_abs_error,
            self.pixels_different
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: u32, h: u32, c: u8) -> Image {
        Image {
            width: w,
            height: h,
            data: vec![c; (w * h * 3) as usize],
        }
    }

    #[test]
    fn psnr_of_a_known_error() {
        let a = flat(4, 4, 100);
        let mut b = a.clone();
        // One channel of one pixel off by 16: MSE = 256 / 48.
        b.data[0] = 116;
        let want = 10.0 * (255.0f64 * 255.0 / (256.0 / 48.0)).log10();
        assert!((psnr(&a, &b).unwrap().unwrap() - want).abs() < 1e-9);
        assert_eq!(psnr(&a, &a).unwrap(), None);
        assert_eq!(mean_abs_error(&a, &b).unwrap(), 16.0 / 48.0);
    }

    #[test]
    fn percentiles_by_nearest_rank() {
        let map: Vec<f32> = (0..=100).map(|i| i as f32 / 100.0).collect();
        let s = flip_stats(&map);
        assert_eq!((s.median, s.max), (0.5f32 as f64, 1.0));
        assert!((s.p95 - 0.95).abs() < 1e-6 && (s.p99 - 0.99).abs() < 1e-6);
        assert!((s.mean - 0.5).abs() < 1e-6);
    }

    #[test]
    fn sizes_must_match() {
        let e = compare(&flat(4, 4, 0), &flat(4, 5, 0))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("4x4") && e.contains("4x5") && e.contains("--resize"),
            "{e}"
        );
    }
}
