//! Determinism: the same frame, byte for byte, for any thread count.

use stormsea::{render, with_threads, Preset, Scene, View};

fn small(preset: Preset) -> Scene {
    Scene::preset_with_overrides(
        preset,
        &[
            "ocean.n=192".into(),
            "frame.width=240".into(),
            "frame.height=135".into(),
            "clouds.count=30".into(),
        ],
    )
    .unwrap()
}

#[test]
fn one_two_and_three_threads_give_identical_png_bytes() {
    for preset in [Preset::Storm, Preset::Original] {
        let scene = small(preset);
        let png = |threads| {
            let frame = with_threads(Some(threads), || render(&scene, View::Shaded))
                .unwrap()
                .unwrap();
            stormsea::output::encode_png(&frame.image).unwrap()
        };
        let one = png(1);
        assert_eq!(one, png(2), "{preset:?}: 1 vs 2 threads");
        assert_eq!(one, png(3), "{preset:?}: 1 vs 3 threads");
    }
}

#[test]
fn counters_do_not_depend_on_threads() {
    let scene = small(Preset::Storm);
    let stats = |threads| {
        with_threads(Some(threads), || render(&scene, View::Shaded))
            .unwrap()
            .unwrap()
            .stats
            .counters
    };
    // All but the depth-test rejections, the triangles the coarse depth buffer skipped, the
    // setup outcomes of those it did not skip before setup, and the fragments tested, which
    // count what happened when tested, and so the order chunks ran in (documented on the
    // fields).
    let (mut a, mut b) = (stats(1), stats(2));
    for c in [&mut a, &mut b] {
        assert!(c.depth_rejected > 0 && c.triangles_hidden > 0 && c.fragments > 0);
        (c.depth_rejected, c.triangles_hidden, c.fragments) = (0, 0, 0);
        (c.triangles_set_up, c.triangles_no_sample) = (0, 0);
        (c.triangles_degenerate, c.triangles_backface) = (0, 0);
    }
    assert_eq!(a, b);
}

#[test]
fn wireframe_is_deterministic_too() {
    let scene = small(Preset::Original);
    let img = |threads| {
        with_threads(Some(threads), || render(&scene, View::Wireframe))
            .unwrap()
            .unwrap()
            .image
    };
    let a = img(1);
    assert_eq!(a, img(2));
    // Ocean edge colour appears, over the background.
    let ocean = (0..a.height)
        .flat_map(|y| (0..a.width).map(move |x| (x, y)))
        .filter(|&(x, y)| a.pixel(x, y) == [100, 150, 200])
        .count();
    assert!(ocean > 100, "only {ocean} pixels in the ocean edge colour");
}

#[test]
fn culling_never_changes_the_image() {
    // Grid blocks and cloud spheres outside the view are dropped before the vertex stage;
    // the bounds are conservative, so the frame must be byte-identical without culling.
    use stormsea::{render_with, Culling};
    let mut cases = vec![small(Preset::Storm), small(Preset::Original)];
    // A grazing camera, slightly raised and narrow: grid blocks up to ~850 units ahead lie
    // below the view at rest height and only their crests rise into it, so a bound that
    // ignored the waves' height would change this image (checked: zero padding alters
    // 1823 of its pixels).
    cases.push(
        Scene::preset_with_overrides(
            Preset::Original,
            &[
                "ocean.n=1024".into(),
                "frame.width=200".into(),
                "frame.height=120".into(),
                "clouds.count=0".into(),
                "camera.eye=[0.0, 40.0, 600.0]".into(),
                "camera.target=[20.0, 62.0, 100.0]".into(),
                "camera.fov_y=10.0".into(),
            ],
        )
        .unwrap(),
    );
    // The same with far rows left out (ocean.lod), where a vertex's cells reach the kept
    // rows beside it.
    for k in [1, 2] {
        let mut thinned = cases[k].clone();
        thinned.ocean.lod = 1.0;
        let rows = stormsea::render::Geometry::build(&thinned).grid.rows.len() as u32;
        assert!(rows < thinned.ocean.n / 2, "{rows} rows kept");
        cases.push(thinned);
    }
    // Opaque cloud triangles inside other spheres are left out too: close up, where the
    // spheres are large on screen, at 4 samples, and with the eye inside a cloud (its own
    // spheres then hide nothing; the others still do).
    let close = |eye: &str, target: &str| {
        Scene::preset_with_overrides(
            Preset::Original,
            &[
                "ocean.n=128".into(),
                "frame.width=240".into(),
                "frame.height=135".into(),
                "frame.samples=4".into(),
                format!("camera.eye={eye}"),
                format!("camera.target={target}"),
            ],
        )
        .unwrap()
    };
    let first = stormsea::geometry::layout(&Preset::Original.scene().clouds)[0].center;
    let at = |p: glam::Vec3| format!("[{}, {}, {}]", p.x, p.y, p.z);
    let enclosing = cases.len();
    cases.push(close(
        &at(first + glam::Vec3::new(0.0, -150.0, 300.0)),
        &at(first),
    ));
    cases.push(close(
        &at(first),
        &at(first + glam::Vec3::new(300.0, 0.0, 0.0)),
    ));
    cases.push(close("[0.0, 100.0, 600.0]", "[20.0, 380.0, 0.0]"));
    // The whole sky at full size: here leaving out triangles that are inside another
    // sphere by any depth at all (DEPTH_ORDER_ULPS = 0) changes one pixel.
    cases.push(Scene::preset_with_overrides(Preset::Original, &["ocean.n=128".into()]).unwrap());
    for (k, scene) in cases.iter().enumerate() {
        let on = render_with(scene, View::Shaded, Culling::On).unwrap();
        let off = render_with(scene, View::Shaded, Culling::Off).unwrap();
        assert!(
            on.stats.counters.vertices_culled > 0,
            "culling must drop something here"
        );
        assert_eq!(off.stats.counters.vertices_culled, 0);
        assert_eq!(off.stats.counters.triangles_enclosed, 0);
        if k == 1 || k >= enclosing {
            assert!(
                on.stats.counters.triangles_enclosed > 0,
                "case {k}: no cloud triangle left out"
            );
        }
        assert_eq!(on.image, off.image, "case {k}");
    }
}
