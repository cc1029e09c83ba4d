//! The lightning bolt: a seeded, branching zigzag from a cloud to the sea, as camera-facing
//! ribbons of triangles.

use super::rng::Rng;
use crate::scene::Lightning;
use glam::Vec3;

/// One straight piece of the bolt and its width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub a: Vec3,
    pub b: Vec3,
    pub width: f32,
}

/// The bolt's segments: the main channel (midpoint displacement, 7 levels: 128 segments)
/// and thinner branches forking off it, all from `lightning.seed`.
pub fn bolt(l: &Lightning) -> Vec<Segment> {
    let mut rng = Rng::new(l.seed);
    let (start, end) = (Vec3::from(l.start), Vec3::from(l.end));
    let main = zigzag(&mut rng, start, end, 7, 0.22);
    let mut out: Vec<Segment> = main
        .windows(2)
        .map(|w| Segment {
            a: w[0],
            b: w[1],
            width: l.width,
        })
        .collect();
    // Branches: from some points of the upper two thirds, down and outwards.
    let len = start.distance(end);
    for (i, &p) in main.iter().enumerate().take(main.len() * 2 / 3).skip(4) {
        if rng.uniform(0.0, 1.0) > 0.12 {
            continue;
        }
        let angle = rng.uniform(0.0, std::f32::consts::TAU);
        let reach = len * rng.uniform(0.12, 0.3);
        let dir = Vec3::new(angle.cos(), -rng.uniform(0.6, 1.4), angle.sin()).normalize();
        let tip = p + dir * reach;
        let fork = zigzag(&mut rng, p, tip, 4, 0.25);
        let w = l.width * if i % 2 == 0 { 0.5 } else { 0.4 };
        out.extend(fork.windows(2).map(|s| Segment {
            a: s[0],
            b: s[1],
            width: w,
        }));
    }
    out
}

/// Midpoint displacement: `levels` halvings, each midpoint moved across the segment by up to
/// `rough` times the segment's length.
fn zigzag(rng: &mut Rng, a: Vec3, b: Vec3, levels: u32, rough: f32) -> Vec<Vec3> {
    let mut pts = vec![a, b];
    for _ in 0..levels {
        let mut next = Vec::with_capacity(pts.len() * 2);
        for w in pts.windows(2) {
            let (p, q) = (w[0], w[1]);
            let d = q - p;
            let dir = d.normalize_or(Vec3::Y);
            let side = dir.any_orthonormal_vector();
            let up = dir.cross(side);
            let r = d.length() * rough;
            let m = (p + q) * 0.5 + side * rng.uniform(-r, r) + up * rng.uniform(-r, r);
            next.push(p);
            next.push(m);
        }
        next.push(*pts.last().unwrap());
        pts = next;
    }
    pts
}

/// The segments as ribbons facing `eye`: four vertices and two triangles each.
pub fn ribbons(segments: &[Segment], eye: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut pos = Vec::with_capacity(segments.len() * 4);
    let mut tris = Vec::with_capacity(segments.len() * 2);
    for s in segments {
        let mid = (s.a + s.b) * 0.5;
        let side = (s.b - s.a).cross(eye - mid).normalize_or_zero() * (s.width * 0.5);
        let i = pos.len() as u32;
        pos.extend([s.a - side, s.a + side, s.b + side, s.b - side]);
        tris.extend([[i, i + 1, i + 2], [i, i + 2, i + 3]]);
    }
    (pos, tris)
}
