//! Heat maps of a frame's [`PixelMaps`]: shading cost, overdraw (depth complexity), the
//! size of the visible triangles and bad shader output, each a picture of the frame's size
//! with a legend strip below (title, units, colour bar).

use super::legend::{with_legend, Key, INFERNO};
use crate::pipeline::probe::{CLASS_INF, CLASS_NAN, CLASS_NEGATIVE};
use crate::pipeline::PixelMaps;
use crate::Image;

/// Which heat map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum HeatKind {
    /// Shading time per pixel (ns).
    Cost,
    /// Fragments per sample: how often each sample was drawn over.
    Overdraw,
    /// Area in pixels of the triangle seen at each pixel, log scale.
    TriangleSize,
    /// NaN, infinite or negative shader output.
    Nan,
}

/// The `q`-quantile (0..=1) of the finite values of `v` (0 when there are none).
fn quantile(v: impl Iterator<Item = f32>, q: f64) -> f32 {
    let mut s: Vec<f32> = v.filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return 0.0;
    }
    s.sort_unstable_by(f32::total_cmp);
    s[((s.len() - 1) as f64 * q).round() as usize]
}

/// A tick label with about three significant digits.
fn label(v: f32) -> String {
    let a = v.abs();
    if a >= 100.0 || a == 0.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 0.1 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// Colours `values` by the colour map over `[lo, hi]`; `None` values take `none`.
fn false_colour(
    w: u32,
    h: u32,
    values: impl Iterator<Item = Option<f32>>,
    lo: f32,
    hi: f32,
    none: [u8; 3],
) -> Image {
    let span = (hi - lo).max(f32::MIN_POSITIVE);
    let data = values
        .flat_map(|v| match v {
            Some(v) => INFERNO.at((v - lo) / span),
            None => none,
        })
        .collect();
    Image {
        width: w,
        height: h,
        data,
    }
}

/// Five evenly spaced ticks over `[lo, hi]`, labelled by `f(value)`.
fn ticks(lo: f32, hi: f32, f: impl Fn(f32) -> String) -> Vec<(f32, String)> {
    (0..5)
        .map(|i| {
            let t = i as f32 / 4.0;
            (t, f(lo + (hi - lo) * t))
        })
        .collect()
}

/// `pic` with a legend of the colour bar over `[lo, hi]`, ticks labelled by `f`.
fn with_bar(pic: &Image, title: &str, lo: f32, hi: f32, f: impl Fn(f32) -> String) -> Image {
    let t = ticks(lo, hi, f);
    with_legend(
        pic,
        title,
        &Key::Bar {
            map: INFERNO,
            ticks: &t,
        },
    )
}

/// The heat map `kind` of `maps`; `shaded` (the frame itself, same size) is the backdrop
/// of the NaN view.
pub fn heatmap(kind: HeatKind, maps: &PixelMaps, shaded: &Image) -> Image {
    let (w, h) = (maps.width, maps.height);
    let bg = [40, 40, 48];
    match kind {
        HeatKind::Cost => {
            let total_ms = maps.cost_ns.iter().map(|&v| v as f64).sum::<f64>() / 1e6;
            // Up to the 99.5th percentile, so a few slow pixels do not wash out the rest.
            let hi = quantile(maps.cost_ns.iter().copied().filter(|&v| v > 0.0), 0.995);
            let pic = false_colour(
                w,
                h,
                maps.cost_ns.iter().map(|&v| (v > 0.0).then_some(v)),
                0.0,
                hi,
                bg,
            );
            let title = format!(
                "shading cost per pixel, ns (sum {total_ms:.1} ms of thread time; grey: background)"
            );
            with_bar(&pic, &title, 0.0, hi, label)
        }
        HeatKind::Overdraw => {
            let hi = quantile(maps.overdraw.iter().copied(), 0.999).max(1.0);
            let mean = maps.overdraw.iter().map(|&v| v as f64).sum::<f64>()
                / maps.overdraw.len().max(1) as f64;
            let pic = false_colour(w, h, maps.overdraw.iter().map(|&v| Some(v)), 0.0, hi, bg);
            let title = format!("overdraw: fragments per sample (mean {mean:.2})");
            with_bar(&pic, &title, 0.0, hi, label)
        }
        HeatKind::TriangleSize => {
            // log10 of the area, 1/100 pixel to 10^4 pixels.
            let (lo, hi) = (-2.0f32, 4.0f32);
            let pic = false_colour(
                w,
                h,
                maps.triangle_area
                    .iter()
                    .map(|&a| (a > 0.0).then(|| a.log10())),
                lo,
                hi,
                bg,
            );
            let title = "visible triangle area, pixels (log scale; grey: none)";
            with_bar(&pic, title, lo, hi, |v| label(10f32.powf(v)))
        }
        HeatKind::Nan => {
            let count = |bit: u8| maps.class.iter().filter(|&&c| c & bit != 0).count();
            let colours = [
                (CLASS_NAN, [255, 0, 255]),
                (CLASS_INF, [255, 255, 0]),
                (CLASS_NEGATIVE, [0, 255, 255]),
            ];
            let data = maps
                .class
                .iter()
                .zip(shaded.data.chunks_exact(3))
                .flat_map(|(&c, p)| {
                    match colours.iter().find(|(bit, _)| c & bit != 0) {
                        Some(&(_, col)) => col,
                        // The frame, dimmed to grey so marks stand out.
                        None => {
                            let l = (p[0] as u32 * 54 + p[1] as u32 * 183 + p[2] as u32 * 19) >> 8;
                            [(l / 2) as u8; 3]
                        }
                    }
                })
                .collect();
            let pic = Image {
                width: w,
                height: h,
                data,
            };
            let items = [
                ([255, 0, 255], format!("NaN {}", count(CLASS_NAN))),
                ([255, 255, 0], format!("Inf {}", count(CLASS_INF))),
                ([0, 255, 255], format!("negative {}", count(CLASS_NEGATIVE))),
            ];
            with_legend(
                &pic,
                "bad shader output (pixels; the frame in grey)",
                &Key::Swatches(&items),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_skip_non_finite() {
        let v = [3.0, f32::NAN, 1.0, 2.0, f32::INFINITY];
        assert_eq!(quantile(v.into_iter(), 0.0), 1.0);
        assert_eq!(quantile(v.into_iter(), 1.0), 3.0);
        assert_eq!(quantile(std::iter::empty(), 0.5), 0.0);
    }

    #[test]
    fn labels_keep_three_digits() {
        assert_eq!(label(1234.5), "1234");
        assert_eq!(label(12.34), "12.3");
        assert_eq!(label(0.5), "0.50");
        assert_eq!(label(0.01), "0.010");
    }
}
