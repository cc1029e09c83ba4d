//! Fill rule: random triangulations of the whole target cover every pixel centre exactly
//! once, including shared edges and vertices that sit exactly on pixel centres.

mod common_pipeline;
use common_pipeline::{draw, screen_to_clip};
use stormsea::geometry::Rng;
use stormsea::pipeline::setup::{to_window, Setup};

const W: u32 = 64;
const H: u32 = 32;

/// A jittered grid over [0, W] x [0, H] whose interior points are often exactly on pixel
/// centres or pixel edges, triangulated with random diagonals. Coordinates are multiples of
/// 1/256 pixel, so snapping is exact.
fn triangulation(seed: u64) -> (Vec<[f32; 2]>, Vec<[u32; 3]>) {
    let mut rng = Rng::new(seed);
    let (gx, gy) = (9u32, 6u32);
    let mut pts = Vec::new();
    for j in 0..=gy {
        for i in 0..=gx {
            let bx = W as f32 * i as f32 / gx as f32;
            let by = H as f32 * j as f32 / gy as f32;
            let (mut x, mut y) = (bx, by);
            // Keep the outer boundary exactly on the rectangle.
            if i > 0 && i < gx {
                x = match rng.next_u64() % 3 {
                    0 => bx.floor() + 0.5, // on a pixel centre column
                    1 => bx.floor(),       // on a pixel edge
                    _ => ((bx + rng.uniform(-2.0, 2.0)) * 256.0).round() / 256.0,
                };
            }
            if j > 0 && j < gy {
                y = match rng.next_u64() % 3 {
                    0 => by.floor() + 0.5,
                    1 => by.floor(),
                    _ => ((by + rng.uniform(-1.5, 1.5)) * 256.0).round() / 256.0,
                };
            }
            pts.push([x, y]);
        }
    }
    let mut tris = Vec::new();
    let idx = |i: u32, j: u32| j * (gx + 1) + i;
    for j in 0..gy {
        for i in 0..gx {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i, j + 1), idx(i + 1, j + 1));
            // Random diagonal and random winding: the fill rule must not care.
            let mut t = if rng.next_u64().is_multiple_of(2) {
                [[a, b, d], [a, d, c]]
            } else {
                [[a, b, c], [b, d, c]]
            };
            for tri in &mut t {
                if rng.next_u64().is_multiple_of(2) {
                    tri.swap(1, 2);
                }
            }
            tris.extend(t);
        }
    }
    (pts, tris)
}

#[test]
fn every_pixel_centre_covered_exactly_once() {
    for seed in 0..50 {
        let (pts, tris) = triangulation(seed);
        let clip: Vec<_> = pts
            .iter()
            .map(|p| screen_to_clip(p[0], p[1], 0.0, W, H))
            .collect();
        let mut count = vec![0u32; (W * H) as usize];
        let mut on_edge_samples = 0;
        for t in &tris {
            let pos = t.map(|i| to_window(clip[i as usize], W, H));
            let Ok(s) = Setup::new(pos, W, H) else {
                continue;
            };
            for y in s.min_y..=s.max_y {
                for x in s.min_x..=s.max_x {
                    if s.covers(x, y) {
                        count[(y as u32 * W + x as u32) as usize] += 1;
                    }
                    let (cx, cy) = (x as i64 * 256 + 128, y as i64 * 256 + 128);
                    if (0..3).any(|k| s.edge_at(k, cx, cy) == 0) {
                        on_edge_samples += 1;
                    }
                }
            }
        }
        for (i, &c) in count.iter().enumerate() {
            assert_eq!(c, 1, "seed {seed}: pixel {} covered {c} times", i);
        }
        assert!(
            on_edge_samples > 0,
            "seed {seed}: the test must put samples on edges"
        );
    }
}

#[test]
fn rasterizer_fragments_match_exact_coverage() {
    // The same through the real pipeline: each pixel gets exactly one fragment.
    for seed in 0..20 {
        let (pts, tris) = triangulation(seed);
        // Distinct depth per triangle is not needed: every pixel gets one fragment only.
        let clip: Vec<_> = pts
            .iter()
            .map(|p| screen_to_clip(p[0], p[1], 0.0, W, H))
            .collect();
        let vars = vec![[1.0, 1.0, 1.0]; clip.len()];
        let (img, c) = draw(clip, vars, tris, W, H);
        assert_eq!(c.fragments, (W * H) as u64, "seed {seed}");
        assert_eq!(c.pixels_shaded, (W * H) as u64, "seed {seed}");
        assert!(
            img.data.iter().all(|&v| v == 255),
            "seed {seed}: a pixel left uncovered"
        );
    }
}

#[test]
fn top_left_rule_on_a_pixel_aligned_square() {
    // A 4x4 square from (2,2) to (6,6) whose edges pass through pixel centres' neighbours;
    // shifted by half a pixel its edges pass exactly through centres: left/top edges
    // include them, right/bottom edges exclude them.
    let (w, h) = (8, 8);
    for off in [0.0f32, 0.5] {
        let q = [
            [2.0 + off, 2.0 + off],
            [6.0 + off, 2.0 + off],
            [6.0 + off, 6.0 + off],
            [2.0 + off, 6.0 + off],
        ];
        let clip: Vec<_> = q
            .iter()
            .map(|p| screen_to_clip(p[0], p[1], 0.0, w, h))
            .collect();
        let tris = vec![[0, 1, 2], [0, 2, 3]];
        let (img, c) = draw(clip, vec![[1.0; 3]; 4], tris, w, h);
        assert_eq!(c.fragments, 16, "offset {off}");
        for y in 0..h {
            for x in 0..w {
                let inside = (2..6).contains(&x) && (2..6).contains(&y);
                assert_eq!(
                    img.pixel(x, y)[0] == 255,
                    inside,
                    "offset {off} pixel ({x},{y})"
                );
            }
        }
    }
}
