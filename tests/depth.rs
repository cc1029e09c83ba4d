//! Depth: the nearer triangle wins whatever the submission order; at equal depth the first
//! drawn stays (depth test `less`).

mod common_pipeline;
use common_pipeline::{draw, screen_to_clip};

const W: u32 = 16;
const H: u32 = 16;

fn quad(z: f32, base: u32) -> (Vec<glam::Vec4>, Vec<[u32; 3]>) {
    let pts = [[0.0, 0.0], [16.0, 0.0], [16.0, 16.0], [0.0, 16.0]];
    (
        pts.iter()
            .map(|p| screen_to_clip(p[0], p[1], z, W, H))
            .collect(),
        vec![[base, base + 1, base + 2], [base, base + 2, base + 3]],
    )
}

fn two_quads(z_first: f32, c_first: [f32; 3], z_second: f32, c_second: [f32; 3]) -> [u8; 3] {
    let (mut clip, mut tris) = quad(z_first, 0);
    let (c2, t2) = quad(z_second, 4);
    clip.extend(c2);
    tris.extend(t2);
    let mut vars = vec![c_first; 4];
    vars.extend(vec![c_second; 4]);
    let (img, _) = draw(clip, vars, tris, W, H);
    img.pixel(7, 9)
}

#[test]
fn nearer_wins_in_either_order() {
    let red = [1.0, 0.0, 0.0];
    let green = [0.0, 1.0, 0.0];
    assert_eq!(two_quads(-0.5, red, 0.5, green), [255, 0, 0]);
    assert_eq!(two_quads(0.5, green, -0.5, red), [255, 0, 0]);
}

#[test]
fn equal_depth_keeps_the_first_drawn() {
    let red = [1.0, 0.0, 0.0];
    let green = [0.0, 1.0, 0.0];
    assert_eq!(two_quads(0.25, red, 0.25, green), [255, 0, 0]);
    assert_eq!(two_quads(0.25, green, 0.25, red), [0, 255, 0]);
}

#[test]
fn depth_interpolates_across_a_slanted_triangle() {
    // A quad slanting in depth crossing a flat one at z = 0: left half nearer is the slant.
    let (mut clip, mut tris) = quad(0.0, 0);
    let slant = [
        [0.0, 0.0, -0.5],
        [16.0, 0.0, 0.5],
        [16.0, 16.0, 0.5],
        [0.0, 16.0, -0.5],
    ];
    clip.extend(slant.iter().map(|p| screen_to_clip(p[0], p[1], p[2], W, H)));
    tris.extend([[4, 5, 6], [4, 6, 7]]);
    let mut vars = vec![[0.0, 0.0, 1.0]; 4];
    vars.extend(vec![[1.0, 0.0, 0.0]; 4]);
    let (img, _) = draw(clip, vars, tris, W, H);
    for x in 0..W {
        let expect_slant = (x as f32 + 0.5) < 8.0;
        let p = img.pixel(x, 5);
        assert_eq!(p[0] == 255, expect_slant, "column {x}: {p:?}");
    }
}

#[test]
fn equal_depth_keeps_the_first_drawn_across_reordered_chunks() {
    // The rasterizer takes chunks nearest first. Chunk 0 looks far (its sampled triangles
    // are degenerate ones at NDC depth 0.8) and holds red at depth 0.25; chunk 1 looks near
    // (-0.8) and holds green at the same depth, so green is rasterized first. Red was
    // submitted first and must stay, as with in-order `less`.
    use stormsea::pipeline::bin::CHUNK;
    let red = [1.0, 0.0, 0.0];
    let green = [0.0, 1.0, 0.0];
    let (mut clip, quad_red) = quad(0.25, 0);
    let (c2, quad_green) = quad(0.25, 4);
    clip.extend(c2);
    let mut vars = vec![red; 4];
    vars.extend(vec![green; 4]);
    let far = clip.len() as u32;
    clip.push(screen_to_clip(3.0, 3.0, 0.8, W, H));
    let near = far + 1;
    clip.push(screen_to_clip(3.0, 3.0, -0.8, W, H));
    vars.extend([[0.0; 3], [0.0; 3]]);
    let mut tris = vec![[far; 3]; 2 * CHUNK];
    tris[1..3].copy_from_slice(&quad_red);
    tris[CHUNK..].fill([near; 3]);
    tris[CHUNK + 1..CHUNK + 3].copy_from_slice(&quad_green);
    let (img, c) = draw(clip, vars, tris, W, H);
    assert_eq!(c.chunks, 2);
    // The point triangles are degenerate, or skipped before setup where the quads' coarse
    // depth already hides them.
    assert_eq!(
        c.triangles_degenerate + c.triangles_hidden,
        2 * CHUNK as u64 - 4
    );
    assert_eq!(img.pixel(7, 9), [255, 0, 0]);
    assert_eq!(img.pixel(1, 14), [255, 0, 0]);
}
