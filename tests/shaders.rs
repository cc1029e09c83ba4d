//! Shader terms at hand-computed points (values worked out on paper from SCENE.md's formulas).

mod common_pipeline;

use glam::{Mat4, Vec2, Vec3};
use stormsea::scene::{LightSpace, ShadingModel};
use stormsea::shaders::background::{background, BackgroundUniforms};
use stormsea::shaders::cloud::{cloud_fragment, cloud_terms, CloudFragmentUniforms, CloudVaryings};
use stormsea::shaders::ocean_fragment::{combine, ocean_terms, OceanFragmentUniforms};
use stormsea::shaders::ocean_vertex::{displace, OceanVaryings, OceanVertexUniforms};
use stormsea::shaders::{mix, reflect, smoothstep};
use stormsea::Preset;

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol
}

fn close3(a: Vec3, b: Vec3, tol: f32) {
    assert!((a - b).abs().max_element() <= tol, "{a} vs {b}");
}

/// Ocean uniforms of the original preset with the light at (0, 100, 0) in view space.
fn ocean_uniforms(model: ShadingModel) -> OceanFragmentUniforms {
    let mut u = OceanFragmentUniforms::new(&Preset::Original.scene(), Mat4::IDENTITY);
    u.light_pos = Vec3::new(0.0, 100.0, 0.0);
    u.model = model;
    u
}

#[test]
fn ocean_shipped_terms() {
    let u = ocean_uniforms(ShadingModel::Shipped);
    let v = OceanVaryings {
        view_pos: Vec3::new(0.0, 0.0, -10.0),
        view_normal: Vec3::new(0.0, 2.0, 0.0), // normalized by the shader
        wave_height: 0.0,
    };
    let t = ocean_terms(&u, &v, Vec2::new(0.8, 0.6));
    let lc = Vec3::new(0.9, 0.95, 1.0);
    // ambient = 0.15 * lightColor.
    close3(t.ambient, 0.15 * lc, 1e-6);
    // L = normalize(0, 100, 10): N.L = 100 / sqrt(10100) = 0.995037.
    close3(t.diffuse, 0.995037 * lc, 1e-5);
    // H = normalize(L + V) = (0, 0.671005, 0.741455): 1.2 * 0.671005^150 ~ 1e-26.
    assert!(t.specular.max_element() < 1e-20);
    // N.V = 0: fresnel = mix(0.02, 0.6, 1) = 0.6.
    assert!(close(t.fresnel, 0.6, 1e-6));
    // depthFactor = 25/50: water = mix(deep, shallow, 0.5) = (0.045, 0.10, 0.16).
    close3(t.water, Vec3::new(0.045, 0.10, 0.16), 1e-6);
    // No crest foam at h = 0; steepness = 0.5 * |(0.8, 0.6)| = 0.5 -> (0.5-0.35)*1.5 = 0.225.
    assert_eq!(t.crest_foam, 0.0);
    assert!(close(t.steepness, 0.5, 1e-6));
    assert!(close(t.foam, 0.225, 1e-6));
    // Fog: 10 * 0.0008 * 0.01 = 8e-5.
    assert!(close(t.fog, 8e-5, 1e-9));
    // Combined: lit = water*(ambient+diffuse) + spec; mix with sky by 0.3*0.6; foam; fog.
    let lit = Vec3::new(0.045, 0.10, 0.16) * (0.15 * lc + 0.995037 * lc);
    let lit = lit + (Vec3::new(0.4, 0.45, 0.5) - lit) * 0.18;
    let c = lit + (Vec3::new(0.85, 0.90, 0.95) - lit) * 0.225;
    let c = c + (Vec3::new(0.02, 0.03, 0.05) - c) * 8e-5;
    close3(combine(&u, &t), c, 1e-5);
}

#[test]
fn ocean_specular_peak_and_foam_clamp() {
    let u = ocean_uniforms(ShadingModel::Shipped);
    // Normal along the half vector: N.H = 1, specular = 1.2 * lightColor.
    let pos = Vec3::new(0.0, 0.0, -10.0);
    let l = (u.light_pos - pos).normalize();
    let h = (l + (-pos).normalize()).normalize();
    let v = OceanVaryings {
        view_pos: pos,
        view_normal: h,
        wave_height: 100.0,
    };
    let t = ocean_terms(&u, &v, Vec2::new(10.0, 0.0));
    close3(t.specular, 1.2 * Vec3::new(0.9, 0.95, 1.0), 1e-4);
    // Steepness 5 gives (5 - 0.35) * 1.5 = 6.975, clamped to 0.7.
    assert_eq!(t.foam, 0.7);
    // Crest foam = (100 - 18)/20 * fbm * 0.8 with fbm in [0, 0.9375).
    assert!(t.crest_foam >= 0.0 && t.crest_foam < 4.1 * 0.9375 * 0.8);
}

#[test]
fn ocean_report_terms_fade_with_distance() {
    let u = ocean_uniforms(ShadingModel::Report);
    // Halfway through water.distance = [150, 1500]: smoothstep = 0.5, distanceFactor = 0.5.
    let d = 0.5 * (150.0 + 1500.0);
    let v = OceanVaryings {
        view_pos: Vec3::new(0.0, 0.0, -d),
        view_normal: Vec3::Y,
        wave_height: 0.0,
    };
    let t = ocean_terms(&u, &v, Vec2::ZERO);
    assert!(close(t.distance_factor, 0.5, 1e-6));
    close3(t.ambient, 0.5 * 0.15 * Vec3::new(0.9, 0.95, 1.0), 1e-6);
    // Fresnel (original's [0.02, 0.6] here) at N.V = 0 is 0.6, times 0.5.
    assert!(close(t.fresnel, 0.3, 1e-6));
    // far_mute is 0 in the original preset: water unchanged.
    close3(t.water, Vec3::new(0.045, 0.10, 0.16), 1e-6);
    let mut u2 = u.clone();
    u2.far_mute = 0.6;
    let t2 = ocean_terms(&u2, &v, Vec2::ZERO);
    // mix(water, fog, 0.6 * 0.5).
    let w = Vec3::new(0.045, 0.10, 0.16);
    close3(t2.water, w + (Vec3::new(0.02, 0.03, 0.05) - w) * 0.3, 1e-6);
}

#[test]
fn cloud_phong_terms() {
    let u = CloudFragmentUniforms::new(&Preset::Original.scene(), Mat4::IDENTITY);
    let mut u = u;
    u.light_pos = Vec3::ZERO;
    // Facing the eye with the light at the eye: N.L = 1, R = V, V.R = 1.
    let v = CloudVaryings {
        view_pos: Vec3::new(0.0, 0.0, -10.0),
        view_normal: Vec3::Z,
    };
    let t = cloud_terms(&u, &v);
    assert_eq!((t.ambient, t.diffuse), (0.1, 1.0));
    assert!(close(t.specular, 0.5, 1e-6));
    // (0.1 + 1 + 0.5) * 0.75 * lightColor = 1.2 * lightColor.
    close3(
        cloud_fragment(&u, &v),
        1.2 * Vec3::new(0.9, 0.95, 1.0),
        1e-5,
    );
    // Lit from behind: ambient only.
    u.light_pos = Vec3::new(0.0, 0.0, -20.0);
    close3(
        cloud_fragment(&u, &v),
        0.1 * 0.75 * Vec3::new(0.9, 0.95, 1.0),
        1e-6,
    );
}

#[test]
fn cloud_light_space_world_is_the_shipped_bug() {
    let mut scene = Preset::Original.scene();
    let view = Mat4::look_at_rh(
        Vec3::new(0.0, 100.0, 600.0),
        Vec3::new(20.0, 100.0, 0.0),
        Vec3::Y,
    );
    scene.clouds.light_space = LightSpace::World;
    let world = CloudFragmentUniforms::new(&scene, view);
    assert_eq!(world.light_pos, Vec3::new(500.0, 800.0, 400.0));
    scene.clouds.light_space = LightSpace::View;
    let fixed = CloudFragmentUniforms::new(&scene, view);
    close3(
        fixed.light_pos,
        view.transform_point3(Vec3::new(500.0, 800.0, 400.0)),
        1e-3,
    );
}

#[test]
fn background_gradient_rows() {
    let scene = Preset::Original.scene();
    let u = BackgroundUniforms::new(&scene.background, 100);
    let top = Vec3::new(80.0, 90.0, 100.0) / 255.0;
    let bottom = Vec3::new(40.0, 50.0, 60.0) / 255.0;
    close3(background(&u, 0), top + (bottom - top) * 0.005, 1e-6);
    close3(background(&u, 99), top + (bottom - top) * 0.995, 1e-6);
}

#[test]
fn glsl_helpers() {
    assert_eq!(mix(2.0, 4.0, 0.25), 2.5);
    assert_eq!(smoothstep(0.0, 1.0, 0.5), 0.5);
    assert_eq!(smoothstep(0.0, 1.0, -1.0), 0.0);
    assert_eq!(smoothstep(0.0, 1.0, 2.0), 1.0);
    assert_eq!(
        reflect(Vec3::new(1.0, -1.0, 0.0), Vec3::Y),
        Vec3::new(1.0, 1.0, 0.0)
    );
}

#[test]
fn vertex_stage_flat_sea_without_waves() {
    // No waves and no chop: the surface stays where stage 1 put it, normal straight up.
    let mut scene = Preset::Original.scene();
    scene.waves.amplitude.clear();
    scene.waves.wavelength.clear();
    scene.waves.speed.clear();
    scene.waves.direction.clear();
    scene.ocean.chop = 0.0;
    let u = OceanVertexUniforms::new(&scene, Mat4::IDENTITY, Mat4::IDENTITY, -1000.0, 1000.0);
    let (p, n) = displace(&u, Vec3::new(12.0, 3.5, -40.0));
    assert_eq!(p, Vec3::new(12.0, 3.5, -40.0));
    assert_eq!(n, Vec3::Y);
}

#[test]
fn vertex_stage_single_wave_by_hand() {
    // One wave, integer hash, a point: recompute theta from SCENE.md by hand (with the same
    // noise calls) and check the height, horizontal shift and normal.
    use stormsea::noise::{value_noise, HashMode, VERTEX_HASH};
    let mut scene = Preset::Original.scene();
    scene.noise.hash = HashMode::Integer;
    scene.waves.amplitude = vec![10.0];
    scene.waves.wavelength = vec![200.0];
    scene.waves.speed = vec![10.5];
    scene.waves.direction = vec![[0.85, 0.52]];
    scene.ocean.chop = 0.0;
    scene.time = 2.0;
    let u = OceanVertexUniforms::new(&scene, Mat4::IDENTITY, Mat4::IDENTITY, -1000.0, 1000.0);
    let p = Vec3::new(120.0, 0.0, -75.0);
    let sn = |q: Vec2| value_noise(HashMode::Integer, VERTEX_HASH, q);
    let xz = Vec2::new(p.x, p.z);
    let s = sn(xz * 0.003);
    let lambda = 200.0 * (0.85 + 0.3 * sn(xz * 0.005));
    let k = std::f32::consts::TAU / lambda;
    let speed = 10.5 * (0.95 + 0.1 * s);
    let phase = sn(Vec2::new(0.0, s)) * std::f32::consts::TAU;
    let angle = sn(xz * 0.008) * 0.15;
    let d = Vec2::new(
        0.85 * angle.cos() - 0.52 * angle.sin(),
        0.85 * angle.sin() + 0.52 * angle.cos(),
    )
    .normalize();
    let a = 10.0 * (0.9 + 0.2 * sn(xz * 0.006));
    let theta = k * d.dot(xz) - speed * 2.0 + phase;
    let steep = 0.15 + 0.1 * sn(xz * 0.008);
    let q = steep / (k * a * 5.0);
    let (out, n) = displace(&u, p);
    assert!(
        close(out.y, a * theta.sin(), 1e-4),
        "{} vs {}",
        out.y,
        a * theta.sin()
    );
    assert!(close(out.x, p.x + q * a * d.x * theta.cos(), 1e-4));
    assert!(close(out.z, p.z + q * a * d.y * theta.cos(), 1e-4));
    let w = k * a;
    let t = Vec3::new(
        1.0 - q * d.x * d.x * w * theta.sin(),
        d.x * w * theta.cos(),
        -q * d.x * d.y * w * theta.sin(),
    );
    let b = Vec3::new(
        -q * d.x * d.y * w * theta.sin(),
        d.y * w * theta.cos(),
        1.0 - q * d.y * d.y * w * theta.sin(),
    );
    close3(n, b.cross(t).normalize(), 1e-5);
    assert!(n.y > 0.0, "the normal points up");
}

#[test]
fn row_state_does_not_change_the_vertex() {
    // The vertex stage reuses per-row noise; any prior state must give the same bits.
    use stormsea::shaders::ocean_vertex::{displace_in_row, RowNoise};
    let scene = Preset::Storm.scene();
    let u = OceanVertexUniforms::new(&scene, Mat4::IDENTITY, Mat4::IDENTITY, -1000.0, 1000.0);
    let mut rows = RowNoise::default();
    for (x, z) in [
        (0.0, 0.0),
        (1.5, 0.0),
        (-700.25, 0.0),
        (3.0, 412.0),
        (999.0, -1000.0),
    ] {
        let p = Vec3::new(x, 7.5, z);
        let fresh = displace(&u, p);
        let reused = displace_in_row(&u, &mut rows, p);
        assert_eq!(
            fresh.0.to_array().map(f32::to_bits),
            reused.0.to_array().map(f32::to_bits)
        );
        assert_eq!(
            fresh.1.to_array().map(f32::to_bits),
            reused.1.to_array().map(f32::to_bits)
        );
    }
}

#[test]
fn eight_lanes_agree_with_one_lane() {
    // The vertex stage runs ocean.vert on 8 lanes (vector sin/cos); one lane uses libm. Both
    // are the same formula: positions agree to 1e-3 units, normals to 1e-5.
    use stormsea::lane::{Lane, F8};
    use stormsea::shaders::ocean_vertex::{displace_lanes, RowNoise};
    for preset in [Preset::Storm, Preset::Original] {
        let u = OceanVertexUniforms::new(
            &preset.scene(),
            Mat4::IDENTITY,
            Mat4::IDENTITY,
            -1000.0,
            1000.0,
        );
        let mut rows = RowNoise::default();
        for z in [-1000.0f32, -3.3, 0.0, 512.7, 999.0] {
            let xs: [f32; 8] = std::array::from_fn(|k| -900.0 + 231.7 * k as f32);
            let ys: [f32; 8] = std::array::from_fn(|k| -20.0 + 5.5 * k as f32);
            let (p8, n8) = displace_lanes(&u, &mut rows, F8::new(xs), F8::new(ys), z);
            for k in 0..F8::LANES {
                let (p, n) = displace(&u, Vec3::new(xs[k], ys[k], z));
                let got = Vec3::new(p8.x.to_array()[k], p8.y.to_array()[k], p8.z.to_array()[k]);
                let gn = Vec3::new(n8.x.to_array()[k], n8.y.to_array()[k], n8.z.to_array()[k]);
                close3(got, p, 1e-3);
                close3(gn, n, 1e-5);
            }
        }
        // The whole of ocean.vert main: clip position and varyings, one lane vs eight.
        use stormsea::shaders::ocean_vertex::{ocean_vertex, ocean_vertex_lanes};
        let view = Mat4::look_at_rh(
            Vec3::new(0.0, 100.0, 600.0),
            Vec3::new(20.0, 100.0, 0.0),
            Vec3::Y,
        );
        let proj = Mat4::perspective_rh_gl(1.047, 16.0 / 9.0, 0.1, 3000.0);
        let u = OceanVertexUniforms::new(&preset.scene(), view, proj, -1000.0, 1000.0);
        let xs: [f32; 8] = std::array::from_fn(|k| -300.0 + 77.7 * k as f32);
        let ys = [3.0f32; 8];
        let (c8, v8) = ocean_vertex_lanes(&u, &mut rows, F8::new(xs), F8::new(ys), -150.0);
        for k in 0..F8::LANES {
            let (c, v) = ocean_vertex(&u, &mut rows, Vec3::new(xs[k], ys[k], -150.0));
            let lane = |a: F8| a.to_array()[k];
            close3(
                Vec3::new(lane(c8[0]), lane(c8[1]), lane(c8[3])),
                Vec3::new(c.x, c.y, c.w),
                2e-3,
            );
            close3(
                Vec3::new(lane(v8[3]), lane(v8[4]), lane(v8[5])),
                v.view_pos,
                2e-3,
            );
            close3(
                Vec3::new(lane(v8[0]), lane(v8[1]), lane(v8[2])),
                v.view_normal,
                1e-5,
            );
            assert!(close(lane(v8[6]), v.wave_height, 1e-3));
        }
    }
}

#[test]
fn the_frames_ocean_vertices_are_stage_1_then_the_vertex_shader() {
    // The vertex stage runs stage 1 a row at a time inside its rows: every stored vertex's
    // clip position and normal are ocean.vert at one vertex of the stage-1 height at its
    // rest position, to 1e-3 in clip units (one lane and eight differ in how `sin`/`cos`
    // round; a vertex given its neighbour's height would be off by tenths to units).
    use stormsea::geometry::Stage1;
    use stormsea::render::Geometry;
    use stormsea::shaders::ocean_vertex::{ocean_vertex, RowNoise};
    for preset in [Preset::Original, Preset::Storm] {
        let mut scene = preset.scene();
        scene.ocean.n = 300;
        let geo = Geometry::build(&scene);
        let vb = geo.ocean_vertices(&scene, None);
        let stage1 = Stage1::new(&scene);
        let (lo, hi) = geo.grid.extent();
        let u = OceanVertexUniforms::new(&scene, geo.camera.view, geo.camera.proj, lo, hi);
        let mut rows = RowNoise::default();
        let mut checked = 0;
        for (z, span) in geo.grid.spans.iter().enumerate() {
            let pz = geo.grid.row_coord(z);
            for (k, x) in (span.lo..span.hi).enumerate().step_by(7) {
                let px = geo.grid.coord(x);
                let p = Vec3::new(px, stage1.height(px, pz), pz);
                let (clip, v) = ocean_vertex(&u, &mut rows, p);
                let i = span.offset as usize + k;
                let (got, want) = (vb.pos[i], clip);
                close3(got.truncate(), want.truncate(), 1e-3);
                assert!(close(got.w, want.w, 1e-3), "{preset:?} ({x}, {z})");
                let n = vb.varyings(i);
                close3(Vec3::new(n[0], n[1], n[2]), v.view_normal, 1e-5);
                checked += 1;
            }
        }
        assert!(checked > 5_000, "{checked} vertices");
    }
}

#[test]
fn derived_varyings_are_the_vertex_shaders_view_position_and_height() {
    // The ocean stores only its normals; the view position and wave height come back from
    // the clip position. For the presets' cameras and vertices near and far (in front of
    // the eye), they match what ocean.vert computes to 1e-6 of the distance from the eye.
    use stormsea::geometry::Camera;
    use stormsea::shaders::ocean_vertex::{derived_varyings, ocean_vertex, RowNoise};
    for preset in [Preset::Storm, Preset::Original] {
        let scene = preset.scene();
        let cam = Camera::new(&scene);
        let u = OceanVertexUniforms::new(&scene, cam.view, cam.proj, -12000.0, 12000.0);
        let d = derived_varyings(cam.view, cam.proj);
        assert_eq!(d.len(), OceanVaryings::COUNT - OceanVaryings::STORED);
        let mut rows = RowNoise::default();
        let mut seen = 0;
        for i in 0..400 {
            let (x, z) = (-6000.0 + 31.7 * i as f32, 1000.0 - 29.3 * i as f32);
            let (clip, v) = ocean_vertex(&u, &mut rows, Vec3::new(x, 2.5, z));
            if clip.w <= 0.0 {
                continue;
            }
            seen += 1;
            let got = d.at_clip(clip).to_array();
            let tol = 1e-6 * v.view_pos.length().max(1.0);
            close3(Vec3::new(got[0], got[1], got[2]), v.view_pos, tol);
            assert!(
                close(got[3], v.wave_height, tol),
                "{} vs {}",
                got[3],
                v.wave_height
            );
        }
        assert!(seen > 100, "{seen} vertices in front of the eye");
    }
}

#[test]
fn phong_clouds_derive_the_vertex_shaders_view_position() {
    // The opaque Phong clouds store only their normals; the view position comes back from
    // the clip position as cloud_light.vert computes it, to 1e-6 of the distance, for every
    // vertex of the original preset's clouds in front of the eye; the stored normal is the
    // shader's own.
    use stormsea::geometry::{Camera, CloudMesh};
    use stormsea::pipeline::vertex::Viewport;
    use stormsea::render::Geometry;
    use stormsea::shaders::cloud::{cloud_vertex, derived_varyings, CloudVertexUniforms};
    let scene = Preset::Original.scene();
    assert_eq!(scene.clouds.model, stormsea::scene::CloudModel::Phong);
    let cam = Camera::new(&scene);
    let d = derived_varyings(cam.proj);
    assert_eq!(d.len(), CloudVaryings::COUNT - CloudVaryings::NORMAL);
    let u = CloudVertexUniforms {
        view: cam.view,
        proj: cam.proj,
        normal_matrix: glam::Mat3::from_mat4(cam.view),
    };
    let mesh = CloudMesh::build(&scene.clouds);
    let mut seen = 0;
    for i in (0..mesh.vertex_count()).step_by(7) {
        let (p, n) = mesh.vertex(i);
        let (clip, v) = cloud_vertex(&u, p, n);
        if clip.w <= 0.0 {
            continue;
        }
        seen += 1;
        let got = d.at_clip(clip).to_array();
        close3(
            Vec3::new(got[0], got[1], got[2]),
            v.view_pos,
            1e-6 * v.view_pos.length().max(1.0),
        );
    }
    assert!(seen > 10_000, "{seen} cloud vertices in front of the eye");
    // The frame's buffer: normals stored, the position derived after them.
    let geo = Geometry::build(&scene);
    let vb = geo.cloud_vertices(Some(Viewport {
        width: 64,
        height: 36,
    }));
    assert_eq!((vb.stride, vb.varying_count()), (3, 6));
    let (p, n) = geo.clouds.vertex(5);
    let (_, v) = cloud_vertex(&u, p, n);
    assert_eq!(vb.varyings(5), &v.view_normal.to_array());
}
#[test]
fn report_cloud_shader_terms_at_hand_computed_points() {
    use glam::{Mat4, Vec3};
    use stormsea::shaders::cloud::CloudVaryings;
    use stormsea::shaders::cloud_report::{
        cloud_report_fragment, cloud_report_terms, turbulence, CloudReportUniforms,
    };
    let u = CloudReportUniforms {
        inv_view: Mat4::IDENTITY,
        light_dir: Vec3::Z,
        noise_scale: 0.01,
        octaves: 3,
        // Every turbulence value (in [0, 1]) is above the range: density 1.
        density: [-2.0, -1.0],
        core: Vec3::splat(0.05),
        storm: Vec3::new(0.3, 0.32, 0.36),
        rim: 0.1,
        directional: 0.08,
        alpha: [0.88, 0.98],
        edge: 0.7,
        flash: None,
        off: stormsea::shaders::TermsOff::default(),
    };
    // One octave is ofNoise itself; more are the normalized weighted sum.
    let p = Vec3::new(0.3, 1.7, -2.2);
    assert_eq!(turbulence(p, 1), stormsea::noise::of_noise3(p.x, p.y, p.z));
    let n3 = |q: Vec3| stormsea::noise::of_noise3(q.x, q.y, q.z);
    let want = (n3(p) + 0.5 * n3(p * 2.0) + 0.25 * n3(p * 4.0)) / 1.75;
    assert!((turbulence(p, 3) - want).abs() < 1e-6);

    // Facing the eye, lit head-on: no rim, full edge alpha, directional term 1. Screen x
    // runs along +x; rows run down the screen, so the row derivative points along -y.
    let v = CloudVaryings {
        view_pos: Vec3::new(0.0, 0.0, -10.0),
        view_normal: Vec3::Z,
    };
    let t = cloud_report_terms(&u, &v, Vec3::X, -Vec3::Y);
    assert_eq!(t.density, 1.0);
    assert_eq!(t.rim, 0.0);
    assert_eq!(t.edge, 1.0);
    assert!((t.directional - 1.0).abs() < 1e-6);
    let c = cloud_report_fragment(&u, &t);
    let rgb = u.storm * 1.08;
    assert!((c.truncate() - rgb).abs().max_element() < 1e-6, "{c:?}");
    assert!((c.w - 0.98).abs() < 1e-6);
    // The derivative normal is turned to face the eye whatever the derivatives' order.
    let t2 = cloud_report_terms(&u, &v, -Vec3::Y, Vec3::X);
    assert!((t2.directional - 1.0).abs() < 1e-6);

    // At a silhouette (normal across the view): full rim, alpha faded to 0.
    let v = CloudVaryings {
        view_pos: Vec3::new(0.0, 0.0, -10.0),
        view_normal: Vec3::X,
    };
    let t = cloud_report_terms(&u, &v, Vec3::X, -Vec3::Y);
    assert_eq!(t.rim, 1.0);
    assert_eq!(t.edge, 0.0);
    assert_eq!(cloud_report_fragment(&u, &t).w, 0.0);

    // Between them, the normal 60 degrees off the view: facing 1/2, rim (1/2)^3, edge
    // smoothstep(0, 0.7, 0.5) = (5/7)^2 (3 - 10/7).
    let v = CloudVaryings {
        view_pos: Vec3::new(0.0, 0.0, -10.0),
        view_normal: Vec3::new(0.75f32.sqrt(), 0.0, 0.5),
    };
    let t = cloud_report_terms(&u, &v, Vec3::X, -Vec3::Y);
    assert!((t.rim - 0.125).abs() < 1e-6, "{}", t.rim);
    let edge = (5.0f32 / 7.0).powi(2) * (3.0 - 10.0 / 7.0);
    assert!((t.edge - edge).abs() < 1e-6, "{}", t.edge);
    let c = cloud_report_fragment(&u, &t);
    assert!((c.w - 0.98 * edge).abs() < 1e-6);
    let rgb = u.storm * (1.0 + 0.08 * t.directional) + u.storm * (0.1 * 0.125);
    assert!((c.truncate() - rgb).abs().max_element() < 1e-6, "{c:?}");
}

#[test]
fn report_cloud_shader_in_batches_equals_one_fragment_at_a_time() {
    use stormsea::pipeline::{Fragment, FragmentShader};
    use stormsea::shaders::cloud_report::{CloudReportUniforms, TURBULENCE};
    // The storm preset's uniforms (and a flash) at random fragments, batches of 1 to 8,
    // turbulence on and off, on the AVX2 and the baseline lane builds: every bit the same.
    let mut scene = Preset::Storm.scene();
    scene.lightning.enabled = true;
    let view = Mat4::look_at_rh(Vec3::new(0.0, 40.0, 200.0), Vec3::ZERO, Vec3::Y);
    let mut u = CloudReportUniforms::new(&scene, view);
    assert!(u.flash.is_some());
    let mut next = common_pipeline::uniform(0x2545_f491_4f6c_dd1d);
    let mut checked = 0;
    for baseline in [false, true] {
        stormsea::lane::set_baseline_only(baseline);
        for off in [0, TURBULENCE] {
            u.off = stormsea::shaders::TermsOff(off);
            for len in 1..=8 {
                let data: Vec<[f32; 18]> = (0..len)
                    .map(|_| std::array::from_fn(|k| next() * if k < 3 { 900.0 } else { 1.0 }))
                    .collect();
                let frags: Vec<Fragment> = data
                    .iter()
                    .enumerate()
                    .map(|(k, d)| Fragment {
                        x: k as u32,
                        y: 3,
                        depth: 0.5,
                        var: &d[..6],
                        ddx: &d[6..12],
                        ddy: &d[12..18],
                    })
                    .collect();
                let mut out = vec![glam::Vec4::ZERO; len];
                u.shade_rgba_many(&frags, &mut out);
                for (f, o) in frags.iter().zip(&out) {
                    let one = u.shade_rgba(f);
                    assert_eq!(
                        one.to_array().map(f32::to_bits),
                        o.to_array().map(f32::to_bits)
                    );
                    checked += 1;
                }
            }
        }
    }
    stormsea::lane::set_baseline_only(false);
    assert_eq!(checked, 2 * 2 * 36);
}

#[test]
fn streaky_foam_at_hand_computed_points() {
    use glam::{Mat4, Vec2, Vec3};
    use stormsea::noise::{fbm, HashMode, FRAGMENT_HASH};
    use stormsea::shaders::ocean_fragment::{streak_foam, StreakUniforms};
    use stormsea::shaders::ocean_vertex::OceanVaryings;
    let s = StreakUniforms {
        inv_view: Mat4::IDENTITY,
        slope: [0.1, 0.5],
        height: [0.0, 10.0],
        noise: [-1.0, -0.5], // every fbm value passes: streak factor 1
        scale: [0.02, 0.3],
        direction: Vec2::new(0.6, 0.8),
        speed: 2.0,
        strength: 0.9,
    };
    let at = |normal: Vec3, h: f32| OceanVaryings {
        view_pos: Vec3::new(30.0, 0.0, -40.0),
        view_normal: normal,
        wave_height: h,
    };
    // Flat water has no slope: no foam, however high.
    assert_eq!(
        streak_foam(&s, HashMode::Integer, 0.0, &at(Vec3::Y, 20.0)),
        0.0
    );
    // Slope 1 - cos(60 deg) = 0.5 is the top of the ramp; height 5 is halfway (0.5).
    let n = Vec3::new(3f32.sqrt() / 2.0, 0.5, 0.0);
    let f = streak_foam(&s, HashMode::Integer, 0.0, &at(n, 5.0));
    assert!((f - 0.9 * 1.0 * 0.5).abs() < 1e-5, "{f}");
    // With a real noise threshold: the fbm at the wind coordinates, drifting with time.
    let s2 = StreakUniforms {
        noise: [0.4, 0.6],
        ..s.clone()
    };
    let t = 3.0;
    let p = Vec2::new(30.0, -40.0);
    let q = Vec2::new(
        p.dot(Vec2::new(0.6, 0.8)) * 0.02 - 2.0 * t,
        p.dot(Vec2::new(-0.8, 0.6)) * 0.3,
    );
    let v = fbm(HashMode::Integer, FRAGMENT_HASH, q);
    let want = 0.9 * 0.5 * stormsea::shaders::smoothstep(0.4, 0.6, v);
    let f = streak_foam(&s2, HashMode::Integer, t, &at(n, 5.0));
    assert!((f - want).abs() < 1e-5, "{f} vs {want}");
}

#[test]
fn ocean_and_cloud_shaders_in_lanes_equal_one_fragment_at_a_time() {
    use stormsea::pipeline::{Fragment, FragmentShader};
    use stormsea::shaders::{cloud, ocean_fragment};
    // Both presets' ocean uniforms (shipped foam and the report's streaks, with a flash) and
    // the cloud shader, every term off in turn, at random fragments (half of them with the
    // normal near the half vector, so the specular lobe is lit), in batches of 1 to 8 on the
    // AVX2 and the baseline lane builds: every bit as shading one fragment at a time.
    let view = Mat4::look_at_rh(Vec3::new(0.0, 40.0, 200.0), Vec3::ZERO, Vec3::Y);
    let mut next = common_pipeline::uniform(0x9e37_79b9_7f4a_7c15);
    let mut shaders: Vec<(Box<dyn FragmentShader>, Vec3)> = Vec::new();
    for preset in [Preset::Original, Preset::Storm] {
        let mut scene = preset.scene();
        scene.lightning.enabled = preset == Preset::Storm;
        for &(_, bit) in [("none", 0)].iter().chain(ocean_fragment::TERMS) {
            let mut u = OceanFragmentUniforms::new(&scene, view);
            u.off = stormsea::shaders::TermsOff(bit);
            let light = u.light_pos;
            shaders.push((Box::new(u), light));
        }
        for &(_, bit) in [("none", 0)].iter().chain(cloud::TERMS) {
            let mut u = CloudFragmentUniforms::new(&scene, view);
            u.off = stormsea::shaders::TermsOff(bit);
            let light = u.light_pos;
            shaders.push((Box::new(u), light));
        }
    }
    let (mut checked, mut lit, mut foamy) = (0, 0, 0);
    for baseline in [false, true] {
        stormsea::lane::set_baseline_only(baseline);
        for (shader, light) in &shaders {
            for len in 1..=8 {
                let data: Vec<[f32; 24]> = (0..len)
                    .map(|k| {
                        let pos = Vec3::new(next() * 900.0, next() * 30.0, -400.0 - next() * 500.0);
                        let mut n = Vec3::new(next(), next().abs() + 0.2, next());
                        if k % 2 == 0 {
                            // Near the half vector of the light and the eye.
                            let h = (*light - pos).normalize() + (-pos).normalize();
                            n = h.normalize() + n * 0.01;
                        }
                        let mut d = [0.0; 24];
                        d[..3].copy_from_slice(&pos.to_array());
                        d[3..6].copy_from_slice(&n.to_array());
                        d[6] = next() * 30.0;
                        for v in &mut d[8..] {
                            *v = next() * 2.0;
                        }
                        d
                    })
                    .collect();
                let frags: Vec<Fragment> = data
                    .iter()
                    .enumerate()
                    .map(|(k, d)| Fragment {
                        x: k as u32,
                        y: 3,
                        depth: 0.5,
                        var: &d[..8],
                        ddx: &d[8..16],
                        ddy: &d[16..24],
                    })
                    .collect();
                let mut out = vec![Vec3::ZERO; len];
                shader.shade_many(&frags, &mut out);
                for (f, o) in frags.iter().zip(&out) {
                    let one = shader.shade(f);
                    assert_eq!(
                        one.to_array().map(f32::to_bits),
                        o.to_array().map(f32::to_bits),
                        "{} at {:?}",
                        shader.name(),
                        f.var
                    );
                    checked += 1;
                }
            }
        }
        // The terms the lanes must get right are exercised: a lit specular lobe, foam.
        let u = OceanFragmentUniforms::new(&Preset::Original.scene(), view);
        for _ in 0..2000 {
            let pos = Vec3::new(next() * 900.0, next() * 30.0, -400.0 - next() * 500.0);
            let h = ((u.light_pos - pos).normalize() + (-pos).normalize()).normalize();
            let v = OceanVaryings {
                view_pos: pos,
                view_normal: h,
                wave_height: next() * 30.0,
            };
            let t = ocean_terms(&u, &v, Vec2::ZERO);
            lit += (t.specular.max_element() > 0.01) as u32;
            foamy += (t.crest_foam > 0.0) as u32;
        }
    }
    stormsea::lane::set_baseline_only(false);
    assert_eq!(checked, 2 * shaders.len() * 36);
    assert!(lit > 100 && foamy > 100, "lit {lit}, foamy {foamy}");
}

#[test]
fn stage_one_height_by_hand() {
    // ofApp::gerstnerWave as SCENE.md writes it ("Displacement, stage 1"), term by term with
    // the same ofNoise calls, at a few points and a clock off zero: the stage's own form
    // (one division for the five wavelengths, the rotation hoisted) agrees.
    use stormsea::geometry::Stage1;
    use stormsea::noise::{of_noise1, of_noise2, of_noise3};
    let mut scene = Preset::Original.scene();
    scene.ocean.t0 = 0.75;
    let stage1 = Stage1::new(&scene);
    let w = &scene.waves;
    let tau = std::f32::consts::TAU;
    for (x, z) in [
        (0.0f32, 0.0f32),
        (120.5, -75.25),
        (-640.0, 310.0),
        (999.0, -999.0),
    ] {
        let t = scene.ocean.t0;
        let mut y = 0.0f32;
        for j in 0..w.amplitude.len() {
            let lambda = w.wavelength[j] * (0.9 + 0.6 * of_noise2(0.01 * x, 0.01 * z));
            let k = tau / lambda;
            let phase = of_noise1(0.1 * j as f32) * tau;
            let angle = of_noise2(0.02 * x, 0.02 * z) * 0.2;
            let d = Vec2::from(w.direction[j]);
            let dir = Vec2::new(
                d.x * angle.cos() - d.y * angle.sin(),
                d.x * angle.sin() + d.y * angle.cos(),
            );
            let a = w.amplitude[j] * (0.8 + 0.4 * of_noise2(0.01 * x, 0.01 * z));
            y += a * (k * dir.dot(Vec2::new(x, z)) - w.speed[j] * t + phase).sin();
        }
        let amp = 1.0 + 2.0 * of_noise3(0.1 * x, 0.1 * z, 0.5 * t);
        let lambda_c = 10.0 + 5.0 * of_noise2(0.05 * x, 0.05 * z);
        y += amp * (tau / lambda_c * (x + z) - 10.0 * t).sin();
        let hm = scene.ocean.height_mod;
        y *= hm[0] + hm[1] * of_noise2(0.005 * x, 0.005 * z);
        let got = stage1.height(x, z);
        assert!(close(got, y, 2e-4), "({x}, {z}): {got} vs {y}");
    }
}

#[test]
fn zero_amplitude_wave_is_nan_as_in_the_shader() {
    // ocean.vert divides by k A 5: with an amplitude of 0, Q is infinite and Q A is NaN, so
    // the GPU path draws no ocean; the CPU path keeps that rather than a finite limit.
    let mut scene = Preset::Original.scene();
    scene.waves.amplitude[4] = 0.0;
    let u = OceanVertexUniforms::new(&scene, Mat4::IDENTITY, Mat4::IDENTITY, -1000.0, 1000.0);
    let (p, n) = displace(&u, Vec3::new(120.0, 0.0, -75.0));
    assert!(p.x.is_nan() && p.z.is_nan() && n.is_nan(), "{p} {n}");
    scene.waves.amplitude[4] = 0.8;
    let u = OceanVertexUniforms::new(&scene, Mat4::IDENTITY, Mat4::IDENTITY, -1000.0, 1000.0);
    let (p, n) = displace(&u, Vec3::new(120.0, 0.0, -75.0));
    assert!(p.is_finite() && n.is_finite(), "{p} {n}");
}
