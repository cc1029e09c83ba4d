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

/// A mesh of the given spheres (the preset's tessellation) seen by `scene`'s camera.
fn spheres(list: &[(glam::Vec3, f32)]) -> stormsea::geometry::CloudMesh {
    let c = Preset::Original.scene().clouds;
    stormsea::geometry::CloudMesh {
        spheres: list
            .iter()
            .map(|&(center, radius)| stormsea::geometry::Sphere { center, radius })
            .collect(),
        unit: UvSphere::new(c.rings, c.segments),
        culled: 0,
        faces: None,
    }
}

#[test]
fn sphere_inner_radius_touches_the_nearest_face_plane() {
    // 16 x 32 UV sphere: the least face-plane distance is the pole fans' (or the bands'),
    // just under cos(pi/32)^2; no vertex pair can be nearer the centre than it.
    let u = UvSphere::new(16, 32);
    let r = u.inner_radius();
    let pi = std::f32::consts::PI;
    assert!(r < 1.0 && r > (pi / 32.0).cos().powi(2) - 1e-3, "{r}");
    for t in &u.triangles {
        let [a, b, c] = t.map(|k| u.points[k as usize]);
        let n = (b - a).cross(c - a).normalize();
        assert!(n.dot(a).abs() >= r, "a face plane nearer than {r}");
    }
}

#[test]
fn enclosed_cloud_triangles_lie_inside_another_sphere() {
    use glam::Vec3;
    use stormsea::geometry::Camera;
    let scene = Preset::Original.scene();
    let camera = Camera::new(&scene);
    let o = Vec3::new(0.0, 380.0, 0.0);
    // B; A wholly inside it; C half in and half out; D inside A only, A being too small
    // to hide anything at this distance (its inner ball shrinks by the depth separation).
    let m = spheres(&[
        (o, 100.0),
        (o + Vec3::new(10.0, 0.0, 0.0), 30.0),
        (o + Vec3::new(95.0, 0.0, 0.0), 30.0),
    ]);
    let per = m.unit.triangles.len();
    let faces = m.unenclosed_faces(&camera);
    let by_sphere = |s: usize| (s * per..(s + 1) * per).filter(|&t| faces.keeps(t)).count();
    let (b, c) = (by_sphere(0), by_sphere(2));
    assert!(
        b < per && b > per * 9 / 10,
        "B keeps {b} of {per}: all but its cap inside C"
    );
    assert_eq!(by_sphere(1), 0, "A lies wholly inside B");
    assert!(c > per / 4 && c < per * 3 / 4, "C keeps {c} of {per}");
    assert_eq!(faces.enclosed, 3 * per - b - c);
    // Given to the mesh, its triangles keep their numbers and corners, its vertices are
    // those the kept triangles use (in mesh order: A's are all gone), and its live runs are
    // the kept ones, in order, from any start to any end.
    use stormsea::pipeline::Indices;
    let mut drawn = m.clone();
    drawn.faces = Some(faces.clone());
    assert_eq!(Indices::triangle_count(&drawn), 3 * per);
    let mut used = vec![false; m.vertex_count()];
    for t in (0..3 * per).filter(|&t| faces.keeps(t)) {
        for k in m.triangle(t) {
            used[k as usize] = true;
        }
    }
    let numbered: Vec<usize> = (0..used.len()).filter(|&k| used[k]).collect();
    assert_eq!(drawn.vertex_count(), numbered.len());
    assert_eq!(faces.used_count(), numbered.len());
    assert!(
        numbered.len() < m.vertex_count() * 2 / 3,
        "A's vertices and C's inner cap"
    );
    let per_v = m.unit.points.len();
    assert!(numbered.iter().all(|&k| !(per_v..2 * per_v).contains(&k)));
    for (i, &k) in numbered.iter().enumerate() {
        assert_eq!(faces.mesh_vertex(i), k);
        assert_eq!(faces.vertex_number(k), Some(i as u32));
        assert_eq!(
            drawn.vertex(i),
            m.vertex(k),
            "vertex {i} is mesh vertex {k}"
        );
    }
    for t in 0..3 * per {
        let (got, mesh) = (Indices::triangle(&drawn, t), m.triangle(t));
        for (g, k) in got.into_iter().zip(mesh) {
            match used[k as usize] {
                true => assert_eq!(drawn.vertex(g as usize), m.vertex(k as usize)),
                false => assert_eq!(g, u32::MAX, "triangle {t}: an unused corner"),
            }
        }
    }
    // Batches (the rasterizer's fetch) from any start hold what triangle gives one by one.
    for (start, len) in [(0, 3 * per), (1, 5), (per - 2, 4), (2 * per - 1, per + 1)] {
        let mut batch = vec![[0u32; 3]; len];
        Indices::fill(&drawn, start, &mut batch);
        for (k, tri) in batch.iter().enumerate() {
            assert_eq!(*tri, Indices::triangle(&drawn, start + k), "{start} + {k}");
        }
    }
    let mut all = Vec::new();
    m.live_runs(0, 3 * per, &mut |a, b| all.push((a, b)));
    assert_eq!(all, [(0, 3 * per)], "without faces, one run");
    for (start, end) in [
        (0, 3 * per),
        (0, 1),
        (5, 900),
        (per - 3, 2 * per + 70),
        (64, 128),
    ] {
        let mut runs = Vec::new();
        drawn.live_runs(start, end, &mut |a, b| runs.push((a, b)));
        let listed: Vec<usize> = runs.iter().flat_map(|&(a, b)| a..b).collect();
        let want: Vec<usize> = (start..end).filter(|&t| faces.keeps(t)).collect();
        assert_eq!(listed, want, "{start}..{end}");
        assert!(runs.iter().all(|&(a, b)| a < b));
        assert!(runs.windows(2).all(|w| w[0].1 < w[1].0), "runs apart");
    }
    // Every left-out triangle has its corners inside another sphere's inner ball less the
    // depth separation at that sphere's far side.
    let limit = |s: &stormsea::geometry::Sphere| {
        s.radius * m.unit.inner_radius()
            - camera.depth_separation(camera.view_depth(s.center) + s.radius)
    };
    for t in (0..3 * per).filter(|&t| !faces.keeps(t)) {
        let own = t / per;
        let inside = m.spheres.iter().enumerate().any(|(j, s)| {
            j != own
                && m.triangle(t)
                    .iter()
                    .all(|&k| m.vertex(k as usize).0.distance(s.center) < limit(s))
        });
        assert!(inside, "triangle {t} left out but inside no other sphere");
    }
    // From inside B (and A) neither hides the other: the eye is not outside them.
    let mut inside = scene.clone();
    inside.camera.eye = o.into();
    inside.camera.target = (o + Vec3::X).into();
    let ab = spheres(&[(o, 100.0), (o + Vec3::new(10.0, 0.0, 0.0), 30.0)]);
    assert_eq!(ab.unenclosed_faces(&Camera::new(&inside)).enclosed, 0);
    // C, ahead of that eye, still hides the part of B inside it.
    let inside_faces = m.unenclosed_faces(&Camera::new(&inside));
    assert!(inside_faces.enclosed > 0 && inside_faces.enclosed < per / 2);
    // Far away the separation exceeds A's inner ball: D inside A alone stays.
    let mut far = scene.clone();
    far.camera.eye = [0.0, 380.0, 2900.0];
    far.camera.target = o.into();
    let ad = spheres(&[(o, 30.0), (o + Vec3::new(2.0, 0.0, 0.0), 20.0)]);
    let cam = Camera::new(&far);
    let inner = m.unit.inner_radius();
    assert!(cam.depth_separation(cam.view_depth(o) + 30.0) > 30.0 * inner - 22.0);
    assert_eq!(ad.unenclosed_faces(&cam).enclosed, 0);
    assert_eq!(ad.unenclosed_faces(&camera).enclosed, per);
}

#[test]
fn depth_separation_orders_window_depths() {
    // Two points a depth separation apart along a ray through any part of the viewport,
    // at any distance, have window depths (OpenGL, glDepthRange 0..1, computed in f64) at
    // least DEPTH_ORDER_ULPS * 2^-24 apart; half the separation is not always enough.
    use glam::DVec3;
    use stormsea::geometry::camera::DEPTH_ORDER_ULPS;
    use stormsea::geometry::Camera;
    let camera = Camera::new(&Preset::Original.scene());
    let m = (camera.proj * camera.view).as_dmat4();
    let window_z = |p: DVec3| {
        let c = m * p.extend(1.0);
        c.z / c.w * 0.5 + 0.5
    };
    let inv = camera.view.as_dmat4().inverse();
    let need = DEPTH_ORDER_ULPS as f64 * (-24f64).exp2();
    let ty = (30f64).to_radians().tan();
    let tx = ty * 1920.0 / 1080.0;
    let mut tight = f64::INFINITY;
    for (sx, sy) in [
        (0.0, 0.0),
        (1.0, 1.0),
        (-1.0, 1.0),
        (0.5, -0.7),
        (-1.0, -1.0),
    ] {
        // The ray in view space, then world space (all in f64: the gaps are tiny).
        let dir = DVec3::new(sx * tx, sy * ty, -1.0).normalize();
        for depth in [1.0f32, 10.0, 100.0, 700.0, 1500.0, 2900.0] {
            let gap = camera.depth_separation(depth) as f64;
            let far_t = depth as f64 / -dir.z;
            let at = |t: f64| inv.transform_point3(dir * t);
            let dz = window_z(at(far_t)) - window_z(at(far_t - gap));
            assert!(dz >= need * (1.0 - 1e-6), "({sx}, {sy}) at {depth}: {dz:e}");
            tight = tight.min(dz / need);
        }
    }
    // At a corner ray the bound is nearly exact.
    assert!(tight < 1.05, "{tight}");
}
