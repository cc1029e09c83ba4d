//! Clipping: a triangle crossing the near plane renders its part in front of the eye, with
//! perspective-correct varyings equal to the ray/plane intersection at each pixel.

mod common_pipeline;
use common_pipeline::draw;
use glam::{Mat4, Vec3};

const W: u32 = 64;
const H: u32 = 64;

#[test]
fn near_plane_crossing_triangle_is_clipped_not_dropped() {
    let proj = Mat4::perspective_rh_gl(90f32.to_radians(), 1.0, 0.1, 100.0);
    // View space: two corners in front, one behind the eye (z > 0).
    let view = [
        Vec3::new(-2.0, -1.0, -2.0),
        Vec3::new(2.0, -1.0, -2.0),
        Vec3::new(0.0, -1.0, 3.0),
    ];
    let clip: Vec<_> = view.iter().map(|p| proj * p.extend(1.0)).collect();
    // Varyings: view position scaled into [0, 1] so the colour carries it.
    let enc = |p: Vec3| [(p.x + 4.0) / 8.0, (p.y + 4.0) / 8.0, (p.z + 4.0) / 8.0];
    let vars: Vec<_> = view.iter().map(|&p| enc(p)).collect();
    let (img, c) = draw(clip, vars, vec![[0, 1, 2]], W, H);
    assert_eq!(c.triangles_clipped, 1);
    assert!(c.pixels_shaded > 0, "the part in front must render");
    // The plane y = -1 seen from the origin: pixel rows below the centre hit it.
    let mut checked = 0;
    for py in 0..H {
        for px in 0..W {
            let ndc_x = (px as f32 + 0.5) / W as f32 * 2.0 - 1.0;
            let ndc_y = 1.0 - (py as f32 + 0.5) / H as f32 * 2.0;
            // Ray direction for a 90-degree frustum: (ndc_x, ndc_y, -1).
            let dir = Vec3::new(ndc_x, ndc_y, -1.0);
            let covered = img.pixel(px, py) != [0, 0, 0];
            if dir.y >= -1e-3 {
                assert!(!covered, "pixel ({px},{py}) above the horizon is covered");
                continue;
            }
            let t = -1.0 / dir.y;
            let hit = dir * t;
            // Inside the triangle (in the plane y = -1)? Barycentric test in xz.
            let (a, b, cc) = (view[0], view[1], view[2]);
            let cross =
                |o: Vec3, p: Vec3, q: Vec3| (p.x - o.x) * (q.z - o.z) - (p.z - o.z) * (q.x - o.x);
            let s = [cross(a, b, hit), cross(b, cc, hit), cross(cc, a, hit)];
            let margin = 0.05 * hit.length();
            let inside = s.iter().all(|&v| v > margin) || s.iter().all(|&v| v < -margin);
            let outside = s.iter().any(|&v| v > margin) && s.iter().any(|&v| v < -margin);
            if hit.z > -0.1 - margin {
                continue; // at or behind the near plane
            }
            if inside {
                assert!(
                    covered,
                    "pixel ({px},{py}) inside the visible part is empty"
                );
                let want = enc(hit).map(|v| (v * 255.0).round());
                let got = img.pixel(px, py);
                for k in 0..3 {
                    assert!(
                        (got[k] as f32 - want[k]).abs() <= 1.0,
                        "pixel ({px},{py}) channel {k}: got {}, want {}",
                        got[k],
                        want[k]
                    );
                }
                checked += 1;
            } else if outside && s.iter().all(|v| v.abs() > margin) {
                assert!(
                    !covered,
                    "pixel ({px},{py}) outside the triangle is covered"
                );
            }
        }
    }
    assert!(checked > 200, "only {checked} pixels checked");
}

#[test]
fn triangle_wholly_behind_the_eye_is_culled() {
    let proj = Mat4::perspective_rh_gl(90f32.to_radians(), 1.0, 0.1, 100.0);
    let view = [
        Vec3::new(-1.0, -1.0, 2.0),
        Vec3::new(1.0, -1.0, 2.0),
        Vec3::new(0.0, 1.0, 2.0),
    ];
    let clip: Vec<_> = view.iter().map(|p| proj * p.extend(1.0)).collect();
    let (_, c) = draw(clip, vec![[1.0; 3]; 3], vec![[0, 1, 2]], W, H);
    assert_eq!(c.triangles_culled, 1);
    assert_eq!(c.pixels_shaded, 0);
}

#[test]
fn huge_triangle_beyond_the_guard_band_still_covers_the_screen() {
    // A triangle far larger than the guard band, wholly covering the screen at depth 0.5.
    let clip = vec![
        glam::Vec4::new(-1000.0, -1000.0, 0.5, 1.0),
        glam::Vec4::new(3000.0, -1000.0, 0.5, 1.0),
        glam::Vec4::new(-1000.0, 3000.0, 0.5, 1.0),
    ];
    let (img, c) = draw(clip, vec![[1.0; 3]; 3], vec![[0, 1, 2]], W, H);
    assert_eq!(c.triangles_clipped, 1);
    assert_eq!(c.pixels_shaded, (W * H) as u64);
    assert!(img.data.iter().all(|&v| v == 255));
}
