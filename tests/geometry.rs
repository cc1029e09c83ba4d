//! Geometry: grid counts and indices, watertight spheres, deterministic cloud layout.

use std::collections::HashMap;
use stormsea::geometry::{layout, OceanGrid, UvSphere};
use stormsea::scene::Scene;
use stormsea::Preset;

#[test]
fn grid_counts_for_the_headline_n() {
    // SCENE.md: N = 2048 gives 4,194,304 vertices, 8,380,418 triangles, 25,141,254 indices.
    let g = OceanGrid::flat(2048, 2000.0);
    assert_eq!(g.vertex_count(), 4_194_304);
    assert_eq!(g.triangle_count(), 8_380_418);
    assert_eq!(g.triangle_count() * 3, 25_141_254);
    // Grid spans -1000 .. +999.02 on both axes.
    let (lo, hi) = g.extent();
    assert_eq!(lo, -1000.0);
    assert!((hi - 999.0234).abs() < 1e-3);
}

#[test]
fn grid_triangles_follow_scene_md() {
    let g = OceanGrid::flat(4, 4.0);
    // Cell (0,0): (i, i+1, i+N) and (i+1, i+N+1, i+N).
    assert_eq!(g.triangle(0), [0, 1, 4]);
    assert_eq!(g.triangle(1), [1, 5, 4]);
    // Cell (1, 2) = 2*(2*3 + 1) = triangle 14: i = 2*4 + 1 = 9.
    assert_eq!(g.triangle(14), [9, 10, 13]);
    assert_eq!(g.triangle(15), [10, 14, 13]);
}

#[test]
fn grid_is_watertight() {
    let g = OceanGrid::flat(9, 9.0);
    let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
    for t in 0..g.triangle_count() {
        let [a, b, c] = g.triangle(t);
        for (p, q) in [(a, b), (b, c), (c, a)] {
            *edges.entry((p.min(q), p.max(q))).or_default() += 1;
        }
    }
    // Interior edges are shared by exactly two triangles, border edges by one.
    let border = |(p, q): (u32, u32)| {
        let on = |v: u32, f: fn(u32) -> bool| f(v % 9) && f(q % 9) || f(v / 9) && f(q / 9);
        on(p, |c| c == 0) || on(p, |c| c == 8)
    };
    for (&e, &n) in &edges {
        assert_eq!(n, if border(e) { 1 } else { 2 }, "edge {e:?}");
    }
}

#[test]
fn uv_sphere_is_watertight_and_consistently_wound() {
    for (rings, segments) in [(16, 32), (3, 3), (7, 11)] {
        let s = UvSphere::new(rings, segments);
        assert_eq!(s.points.len() as u32, (rings - 1) * segments + 2);
        assert_eq!(s.triangles.len() as u32, 2 * segments * (rings - 1));
        let mut directed: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &s.triangles {
            for (p, q) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *directed.entry((p, q)).or_default() += 1;
            }
            // Counter-clockwise seen from outside: the face normal points away from the centre.
            let [a, b, c] = t.map(|i| s.points[i as usize]);
            assert!(
                (b - a).cross(c - a).dot(a + b + c) > 0.0,
                "inward face {t:?}"
            );
        }
        // Every directed edge appears once and its reverse once: closed, orientable.
        for (&(p, q), &n) in &directed {
            assert_eq!(n, 1, "edge ({p},{q}) repeated");
            assert_eq!(
                directed.get(&(q, p)),
                Some(&1),
                "edge ({p},{q}) has no twin"
            );
        }
        for p in &s.points {
            assert!((p.length() - 1.0).abs() < 1e-6);
        }
    }
}

#[test]
fn cloud_layout_is_seeded_and_in_range() {
    let scene: Scene = Preset::Original.scene();
    let c = &scene.clouds;
    let a = layout(c);
    let b = layout(c);
    assert_eq!(a, b);
    assert_eq!(a.len(), 100);
    for cloud in &a {
        assert!((-1000.0..1000.0).contains(&cloud.center.x));
        assert!((350.0..400.0).contains(&cloud.center.y));
        assert!((1.0..2.0).contains(&cloud.scale));
        // A centre sphere plus 12..19 more.
        assert!((13..=20).contains(&cloud.spheres.len()));
        let core = cloud.spheres[0];
        assert_eq!(core.center, cloud.center);
        assert!((60.0 * cloud.scale..80.0 * cloud.scale).contains(&core.radius));
        for s in &cloud.spheres[1..] {
            let off = (s.center - cloud.center) / cloud.scale;
            let horizontal = off.x.hypot(off.z);
            assert!((24.99..75.01).contains(&horizontal), "{horizontal}");
            assert!((-25.01..25.01).contains(&off.y));
        }
    }
    let mut other = c.clone();
    other.seed = 1;
    assert_ne!(layout(&other), a);
}

#[test]
fn grid_batches_match_single_triangles() {
    // The rasterizer reads indices in batches (Indices::fill); every batch start, odd or
    // even, and every length must give what triangle(t) gives, spans and sentinel included.
    let s = Scene::preset_with_overrides(Preset::Original, &["ocean.n=96".into()]).unwrap();
    let g = stormsea::render::Geometry::build(&s).grid;
    assert!(
        g.stored_count() < g.vertex_count(),
        "culling must drop some vertices"
    );
    let n = g.triangle_count();
    let mut cases = vec![(0, n), (1, 7), (189, 190), (190, 1), (n - 3, 3), (5, 0)];
    // Starts all over the grid (odd and even, near every span's ends) and lengths that end
    // inside, at and past a run of whole cells.
    for start in (0..n).step_by(37) {
        for len in [1, 2, 3, 4, 5, 64, 256] {
            cases.push((start, len.min(n - start)));
        }
    }
    for (start, len) in cases {
        let mut out = vec![[0u32; 3]; len];
        g.fill_triangles(start, &mut out);
        for (k, tri) in out.iter().enumerate() {
            assert_eq!(*tri, g.triangle(start + k), "start {start}, k {k}");
        }
    }
}

#[test]
fn blended_clouds_are_sorted_back_to_front() {
    // Clouds by centre distance, then each cloud's spheres, farthest first; the same spheres
    // as the layout order.
    use stormsea::geometry::CloudMesh;
    let c = Preset::Storm.scene().clouds;
    let eye = glam::Vec3::new(0.0, 100.0, 600.0);
    let sorted = CloudMesh::build_sorted(&c, eye, |_| true);
    let mut clouds = layout(&c);
    let d = |p: glam::Vec3| p.distance(eye);
    clouds.sort_by(|a, b| d(b.center).total_cmp(&d(a.center)));
    let mut at = 0;
    for cl in &clouds {
        let mine = &sorted.spheres[at..at + cl.spheres.len()];
        for w in mine.windows(2) {
            assert!(d(w[0].center) >= d(w[1].center));
        }
        let mut a: Vec<_> = mine
            .iter()
            .map(|s| s.center.to_array().map(f32::to_bits))
            .collect();
        let mut b: Vec<_> = cl
            .spheres
            .iter()
            .map(|s| s.center.to_array().map(f32::to_bits))
            .collect();
        a.sort();
        b.sort();
        assert_eq!(a, b, "a cloud's spheres stay together");
        at += cl.spheres.len();
    }
    assert_eq!(at, sorted.spheres.len());
}

#[test]
fn grid_with_rows_left_out_is_watertight_and_batches_match() {
    // ocean.lod drops far rows: the kept rows still form a grid, every edge is shared by
    // two triangles but the outline's, and batches give what single triangles give.
    use stormsea::render::{Culling, Geometry};
    let s = Scene::preset_with_overrides(
        Preset::Original,
        &["ocean.n=512".into(), "ocean.lod=1".into()],
    )
    .unwrap();
    let g = Geometry::build_with(&s, Culling::Off).grid;
    let (n, rows) = (g.n, g.rows.len() as u32);
    assert!(rows < n * 3 / 4, "{rows} of {n} rows kept");
    assert_eq!(g.stored_count() as u32, n * rows);
    assert_eq!(g.triangle_count() as u32, 2 * (n - 1) * (rows - 1));
    let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
    for t in 0..g.triangle_count() {
        let [a, b, c] = g.triangle(t);
        assert!(a != b && b != c && c != a);
        for (p, q) in [(a, b), (b, c), (c, a)] {
            *edges.entry((p.min(q), p.max(q))).or_default() += 1;
        }
    }
    let outline = edges.values().filter(|&&k| k == 1).count() as u32;
    assert!(edges.values().all(|&k| k == 1 || k == 2));
    assert_eq!(outline, 2 * (n - 1) + 2 * (rows - 1));
    let total = g.triangle_count();
    for (start, len) in [(0, total), (1, 7), (1021, 1024), (total - 3, 3)] {
        let mut out = vec![[0u32; 3]; len];
        g.fill_triangles(start, &mut out);
        for (k, tri) in out.iter().enumerate() {
            assert_eq!(*tri, g.triangle(start + k), "start {start}, k {k}");
        }
    }
    // With culling the rows are the same and each keeps a part of its columns.
    let culled = Geometry::build(&s).grid;
    assert_eq!(culled.rows, g.rows);
    assert!(culled.stored_count() < g.stored_count());
}
