//! Level of detail for the ocean grid (`ocean.lod`, off by default): which grid rows to keep.
//!
//! Seen from a camera above the sea, far rows crowd together on screen much sooner than far
//! columns do (a row step is foreshortened by the grazing angle, a column step is not), so
//! most of a frame's far triangles are thinner than a pixel in height and never win a
//! sample. Leaving out whole rows keeps the mesh a grid: every kept row keeps all its
//! columns and cells join consecutive kept rows, so there are no T-junctions and no cracks.
//!
//! A row's *spacing* is the largest on-screen distance, in pixels, from a visible point of the
//! flat rest row to the projected line of the row one grid step further in z (the step's
//! part across the row; along it the rows only slide). Rows are kept every
//! `s`-th (a power of two up to [`MAX_STRIDE`], rows aligned to `s`) where `s` times the
//! spacing of every row it spans stays at most `ocean.lod` pixels; `lod = 0` keeps every row
//! and leaves the image exactly as without this module. The estimate ignores the waves'
//! slopes, which stretch crests facing the camera, so `lod` is a knob to measure against the
//! full render (`stormsea compare`), not a bound on the error.

use super::camera::Camera;
use super::ocean::{displacement_bounds, grid_coord};
use crate::scene::Scene;
use glam::{Mat4, Vec2, Vec3};
use rayon::prelude::*;

/// Most rows one cell may span.
pub const MAX_STRIDE: u32 = 16;

/// Points sampled along each row for its spacing.
const SAMPLES: u32 = 64;

/// The grid rows to keep for `scene` seen by `camera` (ascending; always the first and the
/// last row; every row when `ocean.lod` is 0).
pub fn lod_rows(scene: &Scene, camera: &Camera) -> Vec<u32> {
    let (n, lod) = (scene.ocean.n, scene.ocean.lod);
    if lod <= 0.0 || n < 3 {
        return (0..n).collect();
    }
    let view = View::new(scene, camera);
    let spacing: Vec<f32> = (0..n).into_par_iter().map(|z| view.spacing(z)).collect();
    // Largest power-of-two stride each row allows on its own.
    let allows = |z: u32| {
        let p = spacing[z as usize];
        let mut s = 1;
        while s < MAX_STRIDE && (2 * s) as f32 * p <= lod {
            s *= 2;
        }
        s
    };
    let allowed: Vec<u32> = (0..n).map(allows).collect();
    let mut rows = vec![0];
    let mut z = 0;
    while z < n - 1 {
        // The largest stride aligned at `z` that every row it spans allows.
        let mut s = MAX_STRIDE;
        while s > 1 {
            let end = (z + s).min(n - 1);
            if z.is_multiple_of(s) && (z..=end).all(|r| allowed[r as usize] >= s) {
                break;
            }
            s /= 2;
        }
        z = (z + s).min(n - 1);
        rows.push(z);
    }
    rows
}

/// What a row's spacing depends on, for one frame.
struct View<'a> {
    camera: &'a Camera,
    /// Projection times view.
    m: Mat4,
    /// Half the frame's width and height, in pixels.
    half: Vec2,
    /// The largest displacement, per axis (a rest point's box of reach).
    pad: Vec3,
    n: u32,
    l: f32,
}

impl<'a> View<'a> {
    fn new(scene: &Scene, camera: &'a Camera) -> Self {
        let (vpad, hpad) = displacement_bounds(scene);
        View {
            camera,
            m: camera.proj * camera.view,
            half: Vec2::new(scene.frame.width as f32, scene.frame.height as f32) * 0.5,
            pad: Vec3::new(hpad, vpad, hpad),
            n: scene.ocean.n,
            l: scene.ocean.l,
        }
    }

    /// Window position in pixels (from the centre), or `None` at or behind the eye plane.
    fn screen(&self, p: Vec3) -> Option<Vec2> {
        let c = self.m * p.extend(1.0);
        (c.w > 0.0).then(|| Vec2::new(c.x, c.y) / c.w * self.half)
    }

    /// The spacing of grid row `z` (module documentation): largest over [`SAMPLES`] points
    /// across the row that may be in view (padded by the largest displacement); 0 where
    /// none is, infinite where such a point or its neighbours are at or behind the eye plane.
    fn spacing(&self, z: u32) -> f32 {
        let (n, l) = (self.n, self.l);
        let pz = grid_coord(n, l, z);
        let dz = l / n as f32;
        let mut most = 0.0f32;
        for k in 0..=SAMPLES {
            let p = Vec3::new(grid_coord(n, l, k * (n - 1) / SAMPLES), 0.0, pz);
            if !self.camera.may_see_box(p - self.pad, p + self.pad) {
                continue;
            }
            let ahead = (self.screen(p), self.screen(p + Vec3::new(0.0, 0.0, dz)));
            match (ahead, self.screen(p + Vec3::new(dz, 0.0, 0.0))) {
                // The step across the row's projected line (the row runs from `a` to `along`).
                ((Some(a), Some(b)), Some(along)) => {
                    let d = (along - a).normalize_or_zero();
                    let step = b - a;
                    most = most.max((step.x * d.y - step.y * d.x).abs());
                }
                _ => return f32::INFINITY,
            }
        }
        most
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Preset, Scene};

    fn rows_for(lod: f32) -> (Scene, Camera, Vec<u32>) {
        let set = [format!("ocean.lod={lod}")];
        let scene = Scene::preset_with_overrides(Preset::Original, &set).unwrap();
        let camera = Camera::new(&scene);
        let rows = lod_rows(&scene, &camera);
        (scene, camera, rows)
    }

    #[test]
    fn lod_zero_keeps_every_row() {
        let (scene, _, rows) = rows_for(0.0);
        assert_eq!(rows, (0..scene.ocean.n).collect::<Vec<_>>());
    }

    #[test]
    fn kept_rows_are_aligned_strides_within_the_spacing() {
        let mut counts = Vec::new();
        for lod in [0.1, 0.25, 0.5, 1.0, 4.0] {
            let (scene, camera, rows) = rows_for(lod);
            let (n, view) = (scene.ocean.n, View::new(&scene, &camera));
            assert_eq!((rows[0], *rows.last().unwrap()), (0, n - 1));
            for w in rows.windows(2) {
                let (z, next) = (w[0], w[1]);
                let s = next - z;
                let last = next == n - 1;
                assert!((1..=MAX_STRIDE).contains(&s), "lod {lod}: {z} -> {next}");
                // A power of two, aligned; only the step to the last row may be shorter.
                if !last {
                    assert!(
                        s.is_power_of_two() && z % s == 0,
                        "lod {lod}: {z} -> {next}"
                    );
                }
                if s > 1 {
                    // Every row the cell spans allows the stride (the last step: its
                    // power-of-two stride).
                    let stride = if last { s.next_power_of_two() } else { s } as f32;
                    for r in z..=next {
                        let p = view.spacing(r);
                        assert!(stride * p <= lod, "lod {lod}: row {r}, spacing {p}");
                    }
                }
            }
            counts.push(rows.len());
        }
        // More detail kept for smaller lod; at lod 0.25 the near rows (high z, in front of
        // the camera) are all kept and the far ones thinned.
        assert!(counts.windows(2).all(|c| c[0] >= c[1]), "{counts:?}");
        let (_, _, rows) = rows_for(0.25);
        let kept = |a: u32, b: u32| rows.iter().filter(|&&r| r >= a && r < b).count();
        assert_eq!(kept(1400, 1500), 100, "near rows all kept");
        // The farthest rows are under a sixth of a pixel apart (0.036 to 0.052): every fourth.
        assert_eq!(kept(0, 256), 64, "far rows thinned");
        assert!(kept(0, 1024) < 1024 * 6 / 10, "{}", kept(0, 1024));
    }
}
