//! `ocean.lod`: far grid rows left out, for speed; off by default and then the image is the
//! full grid's. Tolerance: at `lod = 0.25` on this small frame of `original` the mean FLIP
//! error against the full render stays at most 0.012 (measured 0.0060) with at most three
//! quarters of the vertices shaded (measured 65 %).

use stormsea::compare::{flip_map, flip_stats};
use stormsea::{render, Preset, Rendered, Scene, View};

fn frame(lod: f32) -> Rendered {
    let s = Scene::preset_with_overrides(
        Preset::Original,
        &[
            "ocean.n=1024".into(),
            "frame.width=480".into(),
            "frame.height=270".into(),
            format!("ocean.lod={lod}"),
        ],
    )
    .unwrap();
    render(&s, View::Shaded).unwrap()
}

#[test]
fn lod_trades_vertices_for_a_bounded_error() {
    let full = frame(0.0);
    assert_eq!(full.stats.counters.vertices_left_out, 0);
    let mut last = (f64::INFINITY, 0.0);
    // lod, most mean FLIP error, most share of the vertices shaded (measured: 0.0060 and
    // 65 %, 0.027 and 51 %).
    for (lod, max_mean, max_share) in [(0.25, 0.012, 0.75), (1.0, 0.06, 0.6)] {
        let r = frame(lod);
        let c = &r.stats.counters;
        let flip = flip_stats(&flip_map(&full.image, &r.image).unwrap()).mean;
        let share = c.vertices_shaded as f64 / full.stats.counters.vertices_shaded as f64;
        assert!(c.vertices_left_out > 0, "lod {lod}: no row left out");
        assert!(flip <= max_mean, "lod {lod}: mean FLIP {flip}");
        assert!(
            share <= max_share,
            "lod {lod}: {share} of the vertices shaded"
        );
        assert!(flip > 0.0, "lod {lod}: the image must change");
        // More left out, fewer vertices and a larger error.
        assert!(
            share < last.0 && flip > last.1,
            "lod {lod}: {share} of the vertices, {flip}"
        );
        last = (share, flip);
    }
}
