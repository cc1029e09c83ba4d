//! Colour maps and the legend strip under a false-colour picture: a title, a colour bar (or
//! swatches) and labelled ticks, drawn with tiny-skia and an 8x8 bitmap font.

use crate::Image;
use tiny_skia::{
    Color, GradientStop, LinearGradient, Paint, Pixmap, Point, Rect, SpreadMode, Transform,
};

/// A perceptually ordered colour map, by evenly spaced anchors (sRGB, 8-bit).
#[derive(Clone, Copy, Debug)]
pub struct ColorMap(&'static [[u8; 3]]);

/// Matplotlib's "inferno" at 9 evenly spaced points: black through purple and orange to
/// pale yellow, readable in greyscale.
pub const INFERNO: ColorMap = ColorMap(&[
    [0, 0, 4],
    [31, 12, 72],
    [85, 15, 109],
    [136, 34, 106],
    [186, 54, 85],
    [227, 89, 51],
    [249, 140, 10],
    [249, 201, 50],
    [252, 255, 164],
]);

/// Matplotlib's "magma" at 9 evenly spaced points (FLIP's error colour map): black through
/// purple and red to pale yellow.
pub const MAGMA: ColorMap = ColorMap(&[
    [0, 0, 4],
    [28, 16, 68],
    [79, 18, 123],
    [129, 37, 129],
    [181, 54, 122],
    [229, 80, 100],
    [251, 135, 97],
    [254, 194, 135],
    [252, 253, 191],
]);

impl ColorMap {
    /// The colour at `t` in `[0, 1]` (clamped; NaN as 0), linear between anchors.
    pub fn at(self, t: f32) -> [u8; 3] {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let n = self.0.len() - 1;
        let f = t * n as f32;
        let i = (f as usize).min(n - 1);
        let w = f - i as f32;
        let (a, b) = (self.0[i], self.0[i + 1]);
        [0, 1, 2].map(|k| (a[k] as f32 + (b[k] as f32 - a[k] as f32) * w).round() as u8)
    }
}

/// What the legend explains.
pub enum Key<'a> {
    /// A continuous scale: the colour map from `lo` to `hi`, ticks labelled by `label`.
    Bar {
        map: ColorMap,
        ticks: &'a [(f32, String)],
    },
    /// Named colours.
    Swatches(&'a [([u8; 3], String)]),
}

/// Glyph scale for a picture `width` pixels wide: 8-pixel glyphs up to 640 pixels, larger
/// above, so the legend stays legible on big frames.
fn scale(width: u32) -> u32 {
    (width / 640).clamp(1, 4)
}

/// Height of the legend strip for a picture `width` pixels wide.
pub fn legend_height(width: u32) -> u32 {
    44 * scale(width)
}

fn color(c: [u8; 3]) -> Color {
    Color::from_rgba8(c[0], c[1], c[2], 255)
}

/// Draws `text` with its top-left corner at `(x, y)`, glyphs `s` pixels per font pixel;
/// characters outside ASCII print as `?`. Text past the pixmap's edge is clipped.
pub fn text(pm: &mut Pixmap, x: f32, y: f32, s: f32, text: &str, c: [u8; 3]) {
    let mut paint = Paint::default();
    paint.set_color(color(c));
    for (k, ch) in text.chars().enumerate() {
        let code = if ch.is_ascii() {
            ch as usize
        } else {
            b'?' as usize
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let gx = x + k as f32 * 8.0 * s;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits >> col & 1 == 1 {
                    if let Some(r) = Rect::from_xywh(gx + col as f32 * s, y + row as f32 * s, s, s)
                    {
                        pm.fill_rect(r, &paint, Transform::identity(), None);
                    }
                }
            }
        }
    }
}

/// `picture` with a legend strip below it: `title` on the first line, then the key.
pub fn with_legend(picture: &Image, title: &str, key: &Key<'_>) -> Image {
    let (w, h) = (picture.width, picture.height);
    let lh = legend_height(w);
    let s = scale(w) as f32;
    let mut pm = Pixmap::new(w, lh).expect("legend size is positive");
    pm.fill(color([24, 24, 28]));
    let margin = 6.0 * s;
    let fg = [230, 230, 230];
    text(&mut pm, margin, 4.0 * s, s, title, fg);
    let (bar_y, bar_h) = (16.0 * s, 10.0 * s);
    let label_y = bar_y + bar_h + 3.0 * s;
    match key {
        Key::Bar { map, ticks } => {
            let bar_w = (w as f32 - 2.0 * margin).max(1.0);
            let stops = (0..=16)
                .map(|i| {
                    let t = i as f32 / 16.0;
                    GradientStop::new(t, color(map.at(t)))
                })
                .collect();
            let mut paint = Paint::default();
            if let Some(shader) = LinearGradient::new(
                Point::from_xy(margin, 0.0),
                Point::from_xy(margin + bar_w, 0.0),
                stops,
                SpreadMode::Pad,
                Transform::identity(),
            ) {
                paint.shader = shader;
            }
            if let Some(r) = Rect::from_xywh(margin, bar_y, bar_w, bar_h) {
                pm.fill_rect(r, &paint, Transform::identity(), None);
            }
            let mut tick = Paint::default();
            tick.set_color(color(fg));
            let chars = |l: &String| l.chars().count() as f32 * 8.0 * s;
            for (t, label) in ticks.iter() {
                let x = margin + t.clamp(0.0, 1.0) * bar_w;
                if let Some(r) = Rect::from_xywh(x - s * 0.5, bar_y + bar_h, s, 2.0 * s) {
                    pm.fill_rect(r, &tick, Transform::identity(), None);
                }
                // Centred under the tick, kept inside the strip.
                let lx = (x - chars(label) / 2.0).clamp(0.0, (w as f32 - chars(label)).max(0.0));
                text(&mut pm, lx, label_y, s, label, fg);
            }
        }
        Key::Swatches(items) => {
            let mut x = margin;
            for (c, label) in items.iter() {
                let mut paint = Paint::default();
                paint.set_color(color(*c));
                if let Some(r) = Rect::from_xywh(x, bar_y, bar_h, bar_h) {
                    pm.fill_rect(r, &paint, Transform::identity(), None);
                }
                text(&mut pm, x + bar_h + 3.0 * s, bar_y + s, s, label, fg);
                x += bar_h + 3.0 * s + (label.chars().count() as f32 + 2.0) * 8.0 * s;
            }
        }
    }
    let mut data = picture.data.clone();
    data.reserve(w as usize * lh as usize * 3);
    for p in pm.pixels() {
        // Opaque everywhere (filled first), so premultiplied is plain RGB.
        data.extend_from_slice(&[p.red(), p.green(), p.blue()]);
    }
    Image {
        width: w,
        height: h + lh,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_map_ends_and_clamps() {
        assert_eq!(INFERNO.at(0.0), [0, 0, 4]);
        assert_eq!(INFERNO.at(1.0), [252, 255, 164]);
        assert_eq!(INFERNO.at(-3.0), INFERNO.at(0.0));
        assert_eq!(INFERNO.at(f32::NAN), INFERNO.at(0.0));
        assert_eq!(INFERNO.at(0.125), [31, 12, 72]);
        // Luminance rises along the map.
        let lum = |c: [u8; 3]| 0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32;
        for map in [INFERNO, MAGMA] {
            for i in 0..16 {
                assert!(lum(map.at(i as f32 / 16.0)) < lum(map.at((i + 1) as f32 / 16.0)));
            }
        }
    }

    #[test]
    fn legend_adds_its_strip_and_draws_text() {
        let pic = Image {
            width: 200,
            height: 10,
            data: vec![7; 200 * 10 * 3],
        };
        let ticks = [(0.0, "0".to_string()), (1.0, "9".to_string())];
        let out = with_legend(
            &pic,
            "T",
            &Key::Bar {
                map: INFERNO,
                ticks: &ticks,
            },
        );
        assert_eq!((out.width, out.height), (200, 10 + legend_height(200)));
        assert_eq!(&out.data[..pic.data.len()], &pic.data[..]);
        // The title's glyph put light pixels in the first text line.
        let lit = (4..12).any(|y| (6..14).any(|x| out.pixel(x, 10 + y)[0] > 200));
        assert!(lit);
        // The bar runs dark to light.
        let y = 10 + 20;
        assert!(out.pixel(8, y)[0] < 40 && out.pixel(190, y)[1] > 200);
    }
}
