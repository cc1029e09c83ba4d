//! The profiler: exact counters on tiny scenes, per-pixel maps, heat-map sizes, the JSON
//! report and the Chrome trace.

mod common_pipeline;

use common_pipeline::{draw_with, screen_to_clip};
use glam::Vec3;
use std::process::Command;
use stormsea::output::legend::legend_height;
use stormsea::pipeline::probe::{CLASS_INF, CLASS_NAN, CLASS_NEGATIVE};
use stormsea::pipeline::{self, Counters, Fragment, FragmentShader, Probe};
use stormsea::profile::{profile, Options, Report};
use stormsea::{Preset, Scene, View};

/// Outputs its first varying in red, NaN where the second varying is above one half, +inf
/// where the third is, and a negative value otherwise when the first is above one half.
struct Marked;

impl FragmentShader for Marked {
    fn shade(&self, f: &Fragment) -> Vec3 {
        if f.var[1] > 0.5 {
            Vec3::new(f32::NAN, 0.0, 0.0)
        } else if f.var[2] > 0.5 {
            Vec3::new(f32::INFINITY, 0.0, 0.0)
        } else if f.var[0] > 0.5 {
            Vec3::new(-1.0, 0.0, 0.0)
        } else {
            Vec3::new(f.var[0], 0.0, 0.0)
        }
    }
}

/// A screen-space vertex: pixel x, y, NDC depth and three varyings.
type ScreenVertex = (f32, f32, f32, [f32; 3]);

/// Draws screen-space triangles on a `w x h` frame with a probe
/// that collects pixel maps.
fn probed(tris: &[[ScreenVertex; 3]], w: u32, h: u32) -> (Counters, pipeline::PixelMaps) {
    let vertices = tris.iter().flatten();
    let pos = vertices
        .clone()
        .map(|&(x, y, z, _)| screen_to_clip(x, y, z, w, h))
        .collect();
    let var = vertices.map(|v| v.3).collect();
    let idx = (0..tris.len() as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    let probe = Probe::new(true, true);
    let (_, c) = draw_with(pos, var, idx, w, h, 1, &Marked, &probe);
    (c, probe.take_maps().expect("maps were asked for"))
}

/// The right triangle with legs of 8.25 pixels from the corner: pixel centres
/// `(x + 0.5, y + 0.5)` inside `x + y + 1 < 8.25`, so `x + y <= 7`: 36 pixels, none on an edge.
fn corner(z: f32, v: [f32; 3]) -> [ScreenVertex; 3] {
    corner_at(0.0, 0.0, z, v)
}

/// [`corner`] with its right angle at `(x, y)`.
fn corner_at(x: f32, y: f32, z: f32, v: [f32; 3]) -> [ScreenVertex; 3] {
    [(x, y, z, v), (x + 8.25, y, z, v), (x, y + 8.25, z, v)]
}

#[test]
fn counters_and_maps_of_one_triangle_are_exact() {
    let (c, m) = probed(&[corner(0.0, [0.25, 0.0, 0.0])], 16, 16);
    assert_eq!(c.triangles_in, 1);
    assert_eq!(c.triangles_set_up, 1);
    assert_eq!(c.fragments, 36);
    assert_eq!(c.depth_rejected, 0);
    assert_eq!(c.pixels_shaded, 36);
    assert_eq!(c.shader_invocations, 36);
    assert_eq!(c.background_pixels, 256 - 36);
    assert_eq!(c.tiles, 1);
    let covered = |x: u32, y: u32| x + y <= 7;
    // 8.25^2 / 2 pixels, up to the 1/256-pixel snapping (exact here).
    let area = 8.25f32 * 8.25 / 2.0;
    for y in 0..16 {
        for x in 0..16 {
            let i = (y * 16 + x) as usize;
            let inside = covered(x, y);
            assert_eq!(m.overdraw[i], inside as u32 as f32, "({x}, {y})");
            assert_eq!(m.triangle_area[i], if inside { area } else { 0.0 });
            assert_eq!(
                m.cost_ns[i] > 0.0,
                inside,
                "cost only where shaded ({x}, {y})"
            );
            assert_eq!(m.class[i], 0);
        }
    }
}

#[test]
fn overdraw_counts_every_fragment_and_depth_rejections() {
    // The same triangle three times, nearest last: every fragment of the first two is
    // tested; the nearest wins whatever the order, so overdraw is 3 over the 36 pixels.
    let tris = [
        corner(0.5, [0.1, 0.0, 0.0]),
        corner(0.25, [0.2, 0.0, 0.0]),
        corner(0.0, [0.3, 0.0, 0.0]),
    ];
    let (c, m) = probed(&tris, 16, 16);
    assert_eq!(c.fragments, 3 * 36);
    assert_eq!(c.pixels_shaded, 36);
    // One chunk, in submission order: the two nearer triangles each replace the last.
    assert_eq!(c.depth_rejected, 0);
    assert_eq!(m.overdraw.iter().sum::<f32>(), 108.0);
    assert_eq!(m.overdraw[0], 3.0);
    // Submitted nearest first instead, the two farther ones fail at every pixel.
    let rev = [tris[2], tris[1], tris[0]];
    let (c, _) = probed(&rev, 16, 16);
    assert_eq!(c.depth_rejected, 2 * 36);
}

#[test]
fn nan_inf_and_negative_output_are_marked_where_they_happen() {
    // Quarter-frame triangles: one NaN, one infinite, one negative, one fine.
    let tris = [
        corner_at(0.0, 0.0, 0.0, [0.0, 1.0, 0.0]),
        corner_at(16.0, 0.0, 0.0, [0.0, 0.0, 1.0]),
        corner_at(0.0, 16.0, 0.0, [1.0, 0.0, 0.0]),
        corner_at(16.0, 16.0, 0.0, [0.2, 0.0, 0.0]),
    ];
    let (_, m) = probed(&tris, 32, 32);
    let count = |bit: u8| m.class.iter().filter(|&&c| c & bit != 0).count();
    assert_eq!(count(CLASS_NAN), 36);
    assert_eq!(count(CLASS_INF), 36);
    assert_eq!(count(CLASS_NEGATIVE), 36);
    assert_eq!(m.class[0], CLASS_NAN);
    assert_eq!(m.class[16], CLASS_INF);
    assert_eq!(m.class[16 * 32], CLASS_NEGATIVE);
    assert_eq!(m.class[16 * 32 + 16], 0);
}

fn tiny_ocean() -> Scene {
    // N = 3: 9 vertices, 8 triangles, a flat-on view of the grid from above.
    let mut s = Scene::preset_with_overrides(
        Preset::Original,
        &[
            "ocean.n=3".into(),
            "ocean.l=100".into(),
            "frame.width=64".into(),
            "frame.height=36".into(),
            "clouds.count=0".into(),
        ],
    )
    .unwrap();
    s.camera.eye = [0.0, 300.0, 1.0];
    s.camera.target = [0.0, 0.0, 0.0];
    s
}

#[test]
fn counters_exact_on_an_ocean_of_three_by_three() {
    let r = stormsea::render_with(&tiny_ocean(), View::Shaded, stormsea::Culling::Off).unwrap();
    let c = r.stats.counters;
    assert_eq!(r.stats.vertices, 9);
    assert_eq!(r.stats.triangles, 8);
    assert_eq!(c.vertices_shaded, 9);
    assert_eq!(c.vertices_culled, 0);
    assert_eq!(c.triangles_in, 8);
    assert_eq!(
        c.triangles_set_up + c.triangles_culled + c.triangles_no_sample + c.triangles_degenerate,
        8
    );
    // Every covered pixel is shaded once; the rest take the background.
    assert_eq!(c.pixels_shaded + c.background_pixels, 64 * 36);
    assert_eq!(c.shader_invocations, c.pixels_shaded);
    assert!(c.pixels_shaded > 0);
}

fn small(preset: Preset, n: u32) -> Scene {
    Scene::preset_with_overrides(
        preset,
        &[
            format!("ocean.n={n}"),
            "frame.width=160".into(),
            "frame.height=90".into(),
        ],
    )
    .unwrap()
}

#[test]
fn heat_maps_have_the_frame_size_plus_their_legend() {
    for preset in [Preset::Original, Preset::Storm] {
        let s = small(preset, 64);
        let shaded = stormsea::render(&s, View::Shaded).unwrap().image;
        for view in [View::Cost, View::Overdraw, View::TriangleSize, View::Nan] {
            let img = stormsea::render(&s, view).unwrap().image;
            assert_eq!(img.width, 160, "{view:?}");
            assert_eq!(img.height, 90 + legend_height(160), "{view:?}");
            assert_ne!(&img.data[..shaded.data.len()], &shaded.data[..], "{view:?}");
        }
    }
}

#[test]
fn heat_maps_of_a_supersampled_frame_have_the_displayed_size() {
    let mut s = small(Preset::Original, 32);
    s.frame.supersample = 2;
    let img = stormsea::render(&s, View::Overdraw).unwrap().image;
    assert_eq!((img.width, img.height), (160, 90 + legend_height(160)));
}

fn profiled(s: &Scene, threads: usize, repeat: usize) -> Report {
    let opts = Options {
        repeat,
        terms: true,
        trace: true,
        heatmap: None,
    };
    let load = || Ok(s.clone());
    stormsea::with_threads(Some(threads), || profile(&load, &opts))
        .unwrap()
        .unwrap()
        .0
}

#[test]
fn report_json_has_every_documented_field_and_reads_back() {
    let r = profiled(&small(Preset::Storm, 32), 2, 2);
    let v: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    for key in [
        "schema",
        "version",
        "frame",
        "runs",
        "total",
        "stage_sum_ms",
        "stages",
        "counters",
        "derived",
        "shaders",
        "shading_all_on",
        "terms",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["schema"], "stormsea-profile");
    assert_eq!(v["version"], stormsea::profile::SCHEMA_VERSION);
    for key in [
        "width",
        "height",
        "samples",
        "supersample",
        "ocean_n",
        "threads",
        "vertices",
        "triangles",
    ] {
        assert!(v["frame"].get(key).is_some(), "missing frame.{key}");
    }
    for key in ["median_ms", "min_ms", "max_ms"] {
        assert!(v["total"].get(key).is_some(), "missing total.{key}");
    }
    let stage = &v["stages"][0];
    for key in ["name", "time", "share", "ns_per_item", "per"] {
        assert!(stage.get(key).is_some(), "missing stages[].{key}");
    }
    for key in ["shader", "pass", "items", "time", "ns_per_item"] {
        assert!(
            v["shaders"][0].get(key).is_some(),
            "missing shaders[].{key}"
        );
    }
    for key in [
        "shader", "term", "time_off", "cost_ms", "noise_ms", "percent",
    ] {
        assert!(v["terms"][0].get(key).is_some(), "missing terms[].{key}");
    }
    for key in [
        "vertices_shaded",
        "triangles_in",
        "fragments",
        "depth_rejected",
        "pixels_shaded",
        "shader_invocations",
        "tiles",
        "chunks",
    ] {
        assert!(v["counters"].get(key).is_some(), "missing counters.{key}");
    }
    let names: Vec<&str> = v["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    for stage in [
        "scene",
        "geometry",
        "vertex:ocean",
        "setup+raster",
        "shade",
        "blend",
        "resolve",
        "encode",
    ] {
        assert!(names.contains(&stage), "no stage {stage} in {names:?}");
    }
    // The storm preset's terms: the ocean's and the report clouds'.
    let terms: Vec<String> = r
        .terms
        .iter()
        .map(|t| format!("{}: {}", t.shader, t.term))
        .collect();
    assert!(
        terms.contains(&"ocean.frag: specular".to_string()),
        "{terms:?}"
    );
    assert!(
        terms.contains(&"cloud (report C.5): turbulence".to_string()),
        "{terms:?}"
    );
    assert!(
        !terms.iter().any(|t| t.contains("steepness")),
        "storm has no steepness foam"
    );
    let mut back = Report::from_json(&r.to_json()).unwrap();
    back.trace = r.trace.clone();
    assert_eq!(back, r);
    assert!(Report::from_json("{\"schema\": \"other\"}").is_err());
    let wrong = r.to_json().replace("\"version\": 1", "\"version\": 99");
    assert!(Report::from_json(&wrong).unwrap_err().contains("99"));
    // Against itself every delta is zero.
    let t = r.compare_table(&r);
    assert!(t.contains("total") && t.contains("+0.0"), "{t}");
}

#[test]
fn stage_times_add_up_to_the_total() {
    let r = profiled(&small(Preset::Original, 128), 2, 3);
    // Run by run: the stages run one after another and every piece of work is in one.
    assert_eq!(r.run_totals.len(), 3);
    for run in &r.run_totals {
        let ratio = run.stages_ms / run.total_ms;
        assert!((0.9..=1.0).contains(&ratio), "stages {run:?}");
    }
    for s in &r.stages {
        assert!((0.0..=1.0).contains(&s.share), "{s:?}");
    }
    assert_eq!(r.runs, 3);
    for s in &r.stages {
        assert!(
            s.time.min_ms <= s.time.median_ms && s.time.median_ms <= s.time.max_ms,
            "{s:?}"
        );
    }
}

#[test]
fn trace_parses_and_has_spans_on_every_thread() {
    let threads = 2;
    let r = profiled(&small(Preset::Original, 256), threads, 1);
    let v: serde_json::Value = serde_json::from_str(&r.trace_json()).unwrap();
    let events = v["traceEvents"].as_array().unwrap();
    let spans: Vec<&serde_json::Value> = events.iter().filter(|e| e["ph"] == "X").collect();
    for e in &spans {
        assert!(e["ts"].as_f64().unwrap() >= 0.0 && e["dur"].as_f64().unwrap() >= 0.0);
        assert!(e["name"].is_string() && e["pid"] == 1);
    }
    // Track 0 has every stage; each worker has tiles and a name.
    let on = |tid: u64| spans.iter().filter(|e| e["tid"] == tid).count();
    let stages: Vec<&str> = spans
        .iter()
        .filter(|e| e["tid"] == 0)
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    for s in [
        "scene",
        "geometry",
        "vertex:ocean",
        "setup+raster",
        "shade",
        "encode",
    ] {
        assert!(stages.contains(&s), "no {s} span");
    }
    for w in 1..=threads as u64 {
        assert!(on(w) > 0, "no spans on worker {}", w - 1);
        assert!(events
            .iter()
            .any(|e| e["ph"] == "M" && e["tid"] == w && e["name"] == "thread_name"));
    }
    let kinds: std::collections::BTreeSet<&str> = spans
        .iter()
        .filter(|e| e["tid"] != 0)
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    for k in ["vertex row", "raster chunk", "shade block"] {
        assert!(kinds.contains(k), "no {k} tiles: {kinds:?}");
    }
    assert!(spans
        .iter()
        .filter(|e| e["name"] == "shade block")
        .all(|e| e["args"]["x1"].as_u64() > e["args"]["x0"].as_u64()));
}

#[test]
fn terms_off_change_only_their_term() {
    use stormsea::shaders::ocean_fragment::{ocean_terms, OceanFragmentUniforms, FOG, SPECULAR};
    use stormsea::shaders::ocean_vertex::OceanVaryings;
    let scene = Preset::Original.scene();
    let cam = stormsea::geometry::Camera::new(&scene);
    let mut u = OceanFragmentUniforms::new(&scene, cam.view);
    let v = OceanVaryings {
        view_pos: Vec3::new(10.0, -80.0, -300.0),
        view_normal: Vec3::new(0.1, 0.9, 0.3),
        wave_height: 5.0,
    };
    let dh = glam::Vec2::new(0.1, 0.2);
    let all = ocean_terms(&u, &v, dh);
    assert!(all.specular.length() > 0.0 && all.fog > 0.0);
    u.off.0 = SPECULAR;
    let t = ocean_terms(&u, &v, dh);
    assert_eq!(t.specular, Vec3::ZERO);
    assert_eq!(
        (t.diffuse, t.fog, t.fresnel, t.water),
        (all.diffuse, all.fog, all.fresnel, all.water)
    );
    u.off.0 = FOG;
    assert_eq!(ocean_terms(&u, &v, dh).fog, 0.0);
    assert_eq!(ocean_terms(&u, &v, dh).specular, all.specular);
}

fn stormsea_cmd() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stormsea"))
}

#[test]
fn cli_profile_writes_json_trace_and_heat_map() {
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    let args = [
        "profile",
        "--preset",
        "original",
        "--set",
        "ocean.n=64",
        "--width",
        "160",
        "--height",
        "90",
        "--repeat",
        "2",
    ];
    let out = stormsea_cmd()
        .args(args)
        .args([
            "--json",
            &p("a.json"),
            "--trace",
            &p("t.json"),
            "--heatmap",
            "overdraw",
            "--out",
            &p("h.png"),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    for s in [
        "setup+raster",
        "sum of stages",
        "counters",
        "ocean.frag",
        "specular",
    ] {
        assert!(table.contains(s), "no {s} in\n{table}");
    }
    Report::from_json(&std::fs::read_to_string(p("a.json")).unwrap()).unwrap();
    let _: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p("t.json")).unwrap()).unwrap();
    let h = image::open(p("h.png")).unwrap();
    assert_eq!((h.width(), h.height()), (160, 90 + legend_height(160)));
    // Against the first run as a baseline.
    let out = stormsea_cmd()
        .args(args)
        .args(["--no-terms", "--baseline", &p("a.json")])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("against baseline"));
    // A bad baseline fails before measuring, naming the file.
    std::fs::write(p("bad.json"), "{}").unwrap();
    let out = stormsea_cmd()
        .args(args)
        .args(["--baseline", &p("bad.json")])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.json"));
    // A heat map needs somewhere to go.
    let out = stormsea_cmd()
        .args(args)
        .args(["--heatmap", "cost"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
