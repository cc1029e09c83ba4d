//! Screen-space derivatives as shading hands them to a shader: GLSL's fine `dFdx`/`dFdy` over
//! the 2x2 quad, and zeros for a shader that declares it reads none.

mod common_pipeline;
use common_pipeline::{draw_with, screen_to_clip};
use glam::Vec3;
use stormsea::pipeline::{Fragment, FragmentShader, Probe};

/// Colour `(dFdx(v0) / 4, dFdy(v1) / 4, 0)`.
struct Derivatives {
    reads: bool,
}

impl FragmentShader for Derivatives {
    fn shade(&self, f: &Fragment) -> Vec3 {
        Vec3::new(f.ddx[0] * 0.25, f.ddy[1] * 0.25, 0.0)
    }
    fn uses_derivatives(&self) -> bool {
        self.reads
    }
}

#[test]
fn derivatives_are_quad_differences_or_zero_when_unused() {
    // One triangle over the whole 32x32 target, varyings (screen x, screen y, 0) at its
    // corners (w = 1, so they interpolate linearly): the quad differences are 1 in x and 1
    // in y at every pixel (to rounding), so the colour is (0.25, 0.25, 0), i.e. 64; a shader
    // that says it reads no derivatives gets zeros and draws black.
    let (w, h) = (32, 32);
    let corners = [(-1.0f32, -1.0f32), (80.0, -1.0), (-1.0, 80.0)];
    let clip: Vec<_> = corners
        .iter()
        .map(|&(x, y)| screen_to_clip(x, y, 0.0, w, h))
        .collect();
    let vars: Vec<_> = corners.iter().map(|&(x, y)| [x, y, 0.0]).collect();
    for (reads, want) in [(true, [64, 64, 0]), (false, [0, 0, 0])] {
        for samples in [1, 4] {
            let (img, c) = draw_with(
                clip.clone(),
                vars.clone(),
                vec![[0, 1, 2]],
                w,
                h,
                samples,
                &Derivatives { reads },
                &Probe::off(),
            );
            assert_eq!(c.pixels_shaded, (w * h) as u64);
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(img.pixel(x, y), want, "({x}, {y}), reads {reads}");
                }
            }
        }
    }
}
