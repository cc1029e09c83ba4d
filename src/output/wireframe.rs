//! The wireframe view (the report's `Enable_WF` fallback): triangle edges as hairlines over
//! the background, drawn with tiny-skia. Layers draw in order (ocean, then clouds) without a
//! depth test, as line draws over a cleared frame.

use crate::pipeline::clip::planes;
use crate::pipeline::setup::to_window;
use crate::Image;
use glam::{Vec3, Vec4};
use tiny_skia::{Color, Paint, PathBuilder, Pixmap, PremultipliedColorU8, Stroke, Transform};

/// Enumerates edges: calls its argument once per edge `(a, b)` (vertex indices).
pub type EdgeSource<'a> = &'a dyn Fn(&mut dyn FnMut(u32, u32));

/// One set of edges over one vertex buffer's clip positions.
pub struct WireLayer<'a> {
    pub clip: &'a [Vec4],
    pub edges: EdgeSource<'a>,
    pub color: [u8; 3],
}

/// Segments stroked per path: bounds the path's memory.
const BATCH: usize = 1 << 16;

/// Clips segment `a`-`b` to the near plane and the guard band; `None` if nothing is left.
fn clip_segment(mut a: Vec4, mut b: Vec4) -> Option<(Vec4, Vec4)> {
    if !a.is_finite() || !b.is_finite() {
        return None;
    }
    // Near and the guard band; lines are not clipped at the far plane.
    for k in [0, 2, 3, 4, 5] {
        let (da, db) = (planes(a)[k], planes(b)[k]);
        if da < 0.0 && db < 0.0 {
            return None;
        }
        if da < 0.0 {
            a += (b - a) * (da / (da - db));
        } else if db < 0.0 {
            b += (a - b) * (db / (db - da));
        }
    }
    Some((a, b))
}

/// Draws `layers` over a background given per row.
pub fn wireframe(
    width: u32,
    height: u32,
    background: &dyn Fn(u32) -> Vec3,
    layers: &[WireLayer<'_>],
) -> Image {
    let mut pixmap = Pixmap::new(width, height).expect("validated frame size");
    for y in 0..height {
        let c = background(y);
        let px = PremultipliedColorU8::from_rgba(
            crate::pipeline::resolve::to_unorm8(c.x),
            crate::pipeline::resolve::to_unorm8(c.y),
            crate::pipeline::resolve::to_unorm8(c.z),
            255,
        )
        .expect("opaque colour is valid");
        let row = &mut pixmap.pixels_mut()[(y * width) as usize..((y + 1) * width) as usize];
        row.fill(px);
    }
    let (w, h) = (width as f32, height as f32);
    let screen = |p: Vec4| {
        let s = to_window(p, width, height);
        (s.x, s.y)
    };
    let stroke = Stroke {
        width: 0.0,
        ..Stroke::default()
    };
    for layer in layers {
        let mut paint = Paint::default();
        let [r, g, b] = layer.color;
        paint.set_color(Color::from_rgba8(r, g, b, 255));
        paint.anti_alias = true;
        let mut pb = PathBuilder::new();
        let mut count = 0;
        let flush = |pb: &mut PathBuilder, pixmap: &mut Pixmap| {
            let done = std::mem::take(pb);
            if let Some(path) = done.finish() {
                pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
            }
        };
        (layer.edges)(&mut |a, b| {
            let Some((a, b)) = clip_segment(layer.clip[a as usize], layer.clip[b as usize]) else {
                return;
            };
            let ((ax, ay), (bx, by)) = (screen(a), screen(b));
            // Skip segments wholly off screen.
            if (ax < 0.0 && bx < 0.0)
                || (ax > w && bx > w)
                || (ay < 0.0 && by < 0.0)
                || (ay > h && by > h)
            {
                return;
            }
            pb.move_to(ax, ay);
            pb.line_to(bx, by);
            count += 1;
            if count == BATCH {
                flush(&mut pb, &mut pixmap);
                count = 0;
            }
        });
        flush(&mut pb, &mut pixmap);
    }
    let mut data = Vec::with_capacity(width as usize * height as usize * 3);
    for p in pixmap.pixels() {
        data.extend([p.red(), p.green(), p.blue()]);
    }
    Image {
        width,
        height,
        data,
    }
}
