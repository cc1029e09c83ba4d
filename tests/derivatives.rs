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

#[test]
fn shaders_that_say_they_read_no_derivatives_ignore_them() {
    use glam::Mat4;
    use stormsea::shaders::cloud::CloudFragmentUniforms;
    use stormsea::shaders::cloud_report::CloudReportUniforms;
    use stormsea::shaders::ocean_fragment::OceanFragmentUniforms;
    use stormsea::Preset;
    // Fragments with varyings and derivatives spread over what the frame gives (the wave
    // height's derivatives, varying 6, up to steep), shaded with their derivatives and with
    // zeros: a shader that says it reads none gives the same bits either way; one that says
    // it reads them gives a different colour for some fragment.
    let mut next = common_pipeline::uniform(0x2545_f491_4f6c_dd1d);
    let view = Mat4::look_at_rh(Vec3::new(0.0, 40.0, 200.0), Vec3::ZERO, Vec3::Y);
    let mut shaders: Vec<(&str, Box<dyn FragmentShader>)> = Vec::new();
    let storm_shipped =
        stormsea::Scene::preset_with_overrides(Preset::Storm, &["foam.model=shipped".into()])
            .unwrap();
    for (name, scene) in [
        ("original", Preset::Original.scene()),
        ("storm", Preset::Storm.scene()),
        ("storm, shipped foam", storm_shipped),
    ] {
        shaders.push((name, Box::new(OceanFragmentUniforms::new(&scene, view))));
        shaders.push((name, Box::new(CloudFragmentUniforms::new(&scene, view))));
        shaders.push((name, Box::new(CloudReportUniforms::new(&scene, view))));
    }
    let want = |name: &str, shader: &str| match shader {
        "ocean.frag" => name != "storm",
        "cloud_light.frag" => false,
        _ => true, // the report cloud shader's directional term
    };
    for (name, s) in &shaders {
        let mut differs = false;
        for _ in 0..2000 {
            let mut var = [0.0f32; 8];
            let pos = Vec3::new(next() * 900.0, next() * 30.0, -400.0 - next() * 500.0);
            var[..3].copy_from_slice(&pos.to_array());
            var[3..6].copy_from_slice(&Vec3::new(next(), 1.0, next()).to_array());
            var[6] = next() * 30.0;
            let ddx: [f32; 8] = std::array::from_fn(|_| next() * 4.0);
            let ddy: [f32; 8] = std::array::from_fn(|_| next() * 4.0);
            let zero = [0.0f32; 8];
            let f = |ddx: &[f32; 8], ddy: &[f32; 8]| {
                s.shade_rgba(&Fragment {
                    x: 0,
                    y: 0,
                    depth: 0.5,
                    var: &var[..],
                    ddx: &ddx[..],
                    ddy: &ddy[..],
                })
            };
            let (a, b) = (f(&ddx, &ddy), f(&zero, &zero));
            if !s.uses_derivatives() {
                assert_eq!(
                    a.to_array().map(f32::to_bits),
                    b.to_array().map(f32::to_bits)
                );
            }
            differs |= a != b;
        }
        assert_eq!(
            s.uses_derivatives(),
            want(name, s.name()),
            "{name}: {}",
            s.name()
        );
        assert_eq!(differs, s.uses_derivatives(), "{name}: {}", s.name());
    }
}
