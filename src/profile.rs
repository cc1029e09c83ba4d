//! The profiler: what each stage, each shader and each shader term of a frame costs.
//!
//! [`profile`] renders a scene `repeat` times end to end (scene load to PNG bytes) and
//! reports each stage's median, min and max; then, on one rasterized frame kept aside, it
//! times each shader alone ([`Only`]) and each shader term by shading with that term
//! switched off ([`TermsOff`](crate::shaders::TermsOff)), the variants interleaved run by
//! run so that drift of the machine's speed hits them alike. The [`Report`] serializes to a
//! versioned JSON schema (README, "Profiling"); [`Report::trace_json`] writes the last run as
//! Chrome trace events (Perfetto, chrome://tracing).

use crate::output::{encode_png, HeatKind};
use crate::pipeline::{self, timed, Counters, Draw, Only, PixelMaps, Probe, Span, StageTimes};
use crate::render::{render_probed, Culling, FrameStats, Prepared, Shading, View};
use crate::scene::{CloudModel, Scene};
use crate::shaders::{cloud, cloud_report, ocean_fragment};
use crate::{Error, Image};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// Version of the JSON report's schema; raised when a field changes meaning or goes away.
pub const SCHEMA_VERSION: u32 = 1;

/// What to profile.
#[derive(Clone, Debug)]
pub struct Options {
    /// End-to-end runs (median, min and max are over these); at least 1.
    pub repeat: usize,
    /// Time each shader term (one extra shading pass per term and run).
    pub terms: bool,
    /// Record tile spans of the last run for [`Report::trace_json`].
    pub trace: bool,
    /// Also render this heat map (one more run, not timed).
    pub heatmap: Option<HeatKind>,
}

/// Median, least and greatest of some timings, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
}

impl Timing {
    /// Of durations (empty: zeros).
    pub fn of(d: &[Duration]) -> Timing {
        let mut ms: Vec<f64> = d.iter().map(|d| d.as_secs_f64() * 1e3).collect();
        if ms.is_empty() {
            return Timing::default();
        }
        ms.sort_by(f64::total_cmp);
        let n = ms.len();
        let median = if n % 2 == 1 {
            ms[n / 2]
        } else {
            (ms[n / 2 - 1] + ms[n / 2]) / 2.0
        };
        Timing {
            median_ms: median,
            min_ms: ms[0],
            max_ms: ms[n - 1],
        }
    }
}

/// One end-to-end run's wall time and the sum of its stages' times.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunTotal {
    pub total_ms: f64,
    pub stages_ms: f64,
}

/// One stage of the end-to-end runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageRow {
    pub name: String,
    pub time: Timing,
    /// Median over the median total.
    pub share: f64,
    /// Nanoseconds per item of the stage's work, at the median (see `per`).
    pub ns_per_item: Option<f64>,
    /// What an item is (`vertex`, `triangle`, `shaded pixel`, ...).
    pub per: Option<String>,
}

/// One shader timed alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShaderRow {
    pub shader: String,
    /// `shade` (opaque pass) or `blend` (blended pass).
    pub pass: String,
    /// Pixels it shaded (opaque pass) or samples it blended into (blended pass).
    pub items: u64,
    pub time: Timing,
    pub ns_per_item: f64,
}

/// One shader term's cost: shading time with everything on, minus with the term off.
///
/// Each run with the term off sits between two runs with every term on; the run's cost is
/// the mean of those two minus the term-off time, so slow drift of the machine cancels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TermRow {
    pub shader: String,
    pub term: String,
    /// Shading time with the term off.
    pub time_off: Timing,
    /// Median over the runs of the paired difference (all on minus term off).
    pub cost_ms: f64,
    /// Half the spread (max - min) of the paired differences: the noise of `cost_ms`.
    pub noise_ms: f64,
    /// `cost_ms` over the all-on median, in percent.
    pub percent: f64,
}

/// The frame that was profiled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameInfo {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub supersample: u32,
    pub ocean_n: u32,
    pub threads: usize,
    pub vertices: u64,
    pub triangles: u64,
}

/// Ratios derived from the counters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Derived {
    /// Opaque fragments per covered pixel (depth complexity as rasterized).
    pub fragments_per_covered_pixel: f64,
    /// Fragment shader runs per covered pixel (1 with one sample: shading is deferred).
    pub shader_runs_per_covered_pixel: f64,
    /// Share of opaque fragments that failed the depth test when tested.
    pub depth_reject_share: f64,
    /// 2x2-quad efficiency: `None`, as shading runs per pixel (derivatives come from the
    /// triangle's plane, not from quad neighbours).
    pub quad_efficiency: Option<f64>,
}

/// Everything [`profile`] measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Always `"stormsea-profile"`.
    pub schema: String,
    pub version: u32,
    pub frame: FrameInfo,
    pub runs: usize,
    /// Wall time of a whole run: scene load to encoded PNG.
    pub total: Timing,
    /// Sum of the stage medians (stages run one after another, so this is close to the
    /// total's median; the difference is untimed glue).
    pub stage_sum_ms: f64,
    /// Per run: its total and the sum of its stage times, in ms.
    pub run_totals: Vec<RunTotal>,
    pub stages: Vec<StageRow>,
    /// The `setup+raster` stage's classify, clip and set-up work timed alone (a pass that
    /// rasterizes nothing), on one frame, over the shading runs; the rest of the stage is
    /// rasterization (edge walking, depth tests).
    pub setup_alone: Timing,
    /// Counters of the last run.
    pub counters: Counters,
    pub derived: Derived,
    /// Each shader alone, on one rasterized frame.
    pub shaders: Vec<ShaderRow>,
    /// Shading time (opaque and blended passes) with every term on, over the term runs.
    pub shading_all_on: Timing,
    pub terms: Vec<TermRow>,
    /// The trace of the last run, kept for [`Report::trace_json`] (not serialized).
    #[serde(skip)]
    pub trace: Vec<TraceSpan>,
}

/// A span of the trace, relative to the start of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceSpan {
    pub name: String,
    /// 0: the frame's stages; 1 + i: rayon worker i.
    pub tid: u32,
    pub start_us: f64,
    pub dur_us: f64,
    pub tile: Option<[u32; 4]>,
}

/// What item each stage's per-item cost counts.
fn per_item(stage: &str, s: &FrameStats, pixels: u64) -> Option<(u64, &'static str)> {
    let pick = |n: u64, what| (n > 0).then_some((n, what));
    let c = &s.counters;
    match stage {
        "geometry" | "vertex:ocean" => pick(s.ocean_vertices_shaded, "ocean vertex"),
        "vertex:clouds" => pick(c.vertices_shaded - s.ocean_vertices_shaded, "vertex"),
        "bin" => pick(c.triangles_in, "triangle"),
        "setup+raster" => pick(c.triangles_in, "triangle"),
        "shade" => pick(c.shader_invocations, "shader run"),
        "blend" => pick(c.blended_samples, "blended sample"),
        "resolve" | "downsample" | "encode" | "heat map" => pick(pixels, "pixel"),
        _ => None,
    }
}

/// One end-to-end run: load, render, encode; its stage times include "scene" and "encode".
fn run_once(
    load: &dyn Fn() -> Result<Scene, Error>,
    view: View,
    probe: &Probe,
) -> Result<(Scene, crate::Rendered, Vec<u8>, Duration, Instant), Error> {
    let t0 = Instant::now();
    let mut times = StageTimes::default();
    let scene = timed(&mut times, "scene", load)?;
    let mut frame = render_probed(&scene, view, Culling::On, probe)?;
    let png = timed(&mut frame.stats.times, "encode", || {
        encode_png(&frame.image)
    })?;
    let total = t0.elapsed();
    times.stages.append(&mut frame.stats.times.stages);
    frame.stats.times = times;
    Ok((scene, frame, png, total, t0))
}

/// Profiles the scene `load` returns (loading is timed as stage "scene"), on the current
/// rayon pool. Returns the report, the last run's PNG bytes, and the heat map if asked.
pub fn profile(
    load: &dyn Fn() -> Result<Scene, Error>,
    opts: &Options,
) -> Result<(Report, Vec<u8>, Option<Image>), Error> {
    let repeat = opts.repeat.max(1);
    let mut totals = Vec::new();
    let mut run_totals = Vec::new();
    let mut stage_runs: Vec<(&'static str, Vec<Duration>)> = Vec::new();
    let mut last = None;
    for k in 0..repeat {
        let probe = Probe::new(opts.trace && k + 1 == repeat, false);
        let (scene, frame, png, total, t0) = run_once(load, View::Shaded, &probe)?;
        totals.push(total);
        run_totals.push(RunTotal {
            total_ms: total.as_secs_f64() * 1e3,
            stages_ms: frame.stats.times.total().as_secs_f64() * 1e3,
        });
        for st in &frame.stats.times.stages {
            match stage_runs.iter_mut().find(|(n, _)| *n == st.name) {
                Some((_, v)) => v.push(st.time),
                None => stage_runs.push((st.name, vec![st.time])),
            }
        }
        last = Some((scene, frame, png, t0, probe.take_spans()));
    }
    let (scene, frame, png, t0, spans) = last.expect("at least one run");
    let c = frame.stats.counters;
    let pixels = frame.image.width as u64 * frame.image.height as u64;
    let total = Timing::of(&totals);
    let stages: Vec<StageRow> = stage_runs
        .iter()
        .map(|(name, d)| {
            let time = Timing::of(d);
            let item = per_item(name, &frame.stats, pixels);
            StageRow {
                name: name.to_string(),
                time,
                share: time.median_ms / total.median_ms.max(f64::MIN_POSITIVE),
                ns_per_item: item.map(|(n, _)| time.median_ms * 1e6 / n as f64),
                per: item.map(|(_, what)| what.to_string()),
            }
        })
        .collect();
    let covered = c.pixels_shaded.max(1) as f64;
    let derived = Derived {
        fragments_per_covered_pixel: c.fragments as f64 / covered,
        shader_runs_per_covered_pixel: c.shader_invocations as f64 / covered,
        depth_reject_share: c.depth_rejected as f64 / c.fragments.max(1) as f64,
        quad_efficiency: None,
    };
    let trace = trace_spans(&frame.stats.times, &spans, t0);

    let (shaders, shading_all_on, terms, setup_alone) = shading_costs(&scene, repeat, opts.terms);

    let heat = match opts.heatmap {
        Some(kind) => {
            let view = match kind {
                HeatKind::Cost => View::Cost,
                HeatKind::Overdraw => View::Overdraw,
                HeatKind::TriangleSize => View::TriangleSize,
                HeatKind::Nan => View::Nan,
            };
            let probe = Probe::new(false, true);
            Some(render_probed(&scene, view, Culling::On, &probe)?.image)
        }
        None => None,
    };

    let report = Report {
        schema: "stormsea-profile".into(),
        version: SCHEMA_VERSION,
        frame: FrameInfo {
            width: scene.frame.width,
            height: scene.frame.height,
            samples: scene.frame.samples,
            supersample: scene.frame.supersample,
            ocean_n: scene.ocean.n,
            threads: rayon::current_num_threads(),
            vertices: frame.stats.vertices,
            triangles: frame.stats.triangles,
        },
        runs: repeat,
        total,
        stage_sum_ms: stages.iter().map(|s| s.time.median_ms).sum(),
        run_totals,
        stages,
        setup_alone,
        counters: c,
        derived,
        shaders,
        shading_all_on,
        terms,
        trace,
    };
    Ok((report, png, heat))
}

/// The last run's stages (track 0) and tiles (their workers' tracks), from its start.
fn trace_spans(times: &StageTimes, tiles: &[Span], t0: Instant) -> Vec<TraceSpan> {
    let us = |i: Instant| i.saturating_duration_since(t0).as_secs_f64() * 1e6;
    let mut out: Vec<TraceSpan> = times
        .stages
        .iter()
        .map(|s| TraceSpan {
            name: s.name.to_string(),
            tid: 0,
            start_us: us(s.start),
            dur_us: s.time.as_secs_f64() * 1e6,
            tile: None,
        })
        .collect();
    out.extend(tiles.iter().map(|s| TraceSpan {
        name: s.name.to_string(),
        tid: match s.track {
            pipeline::Track::Frame => 0,
            pipeline::Track::Worker(i) => i + 1,
        },
        start_us: us(s.start),
        dur_us: s.dur.as_secs_f64() * 1e6,
        tile: s.tile,
    }));
    out.sort_by(|a, b| {
        (a.tid, a.start_us)
            .partial_cmp(&(b.tid, b.start_us))
            .unwrap()
    });
    out
}

/// A shading variant: which pixels, with which uniforms.
struct Variant {
    shading: Shading,
    only: Only,
}

/// Shading time (stages "shade" + "blend") of one variant on the rasterized frame, and its
/// counters.
fn shade_once(
    p: &Prepared,
    r: &pipeline::Rasterized,
    v: &Variant,
) -> (Duration, Counters, StageTimes) {
    let draws: Vec<Draw> = p.draws(&v.shading);
    let bg = |x: u32, y: u32| p.background(x, y);
    let (mut c, mut times) = (Counters::default(), StageTimes::default());
    let t = Instant::now();
    let colors = pipeline::shade_frame(
        &draws,
        r,
        &bg,
        p.target,
        v.only,
        pipeline::Store::Samples,
        &mut c,
        &mut times,
        &Probe::off(),
    );
    let d = t.elapsed();
    drop(colors);
    (d, c, times)
}

type ShadingCosts = (Vec<ShaderRow>, Timing, Vec<TermRow>, Timing);

/// Per-shader and per-term shading costs on one rasterized frame of `scene` (at the size it
/// renders at, supersampling included).
fn shading_costs(scene: &Scene, repeat: usize, with_terms: bool) -> ShadingCosts {
    let mut big = scene.clone();
    let k = scene.frame.supersample;
    big.frame.width *= k;
    big.frame.height *= k;
    big.frame.supersample = 1;
    let p = Prepared::new(&big, Culling::On, k as f32, true, &Probe::off());
    let (mut c, mut times) = (Counters::default(), StageTimes::default());
    let draws = p.draws(&p.shading);
    let r = pipeline::raster_frame(&draws, p.target, &mut c, &mut times, &Probe::off());
    // Setup alone, on the same chunks and buffer shape.
    let chunks = pipeline::bin::bin(&draws);
    let setup_runs: Vec<Duration> = (0..repeat)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(pipeline::raster::setup_only(
                &draws, &r.bases, &chunks, &r.vis,
            ));
            t.elapsed()
        })
        .collect();
    let names: Vec<(&'static str, pipeline::Blend)> =
        draws.iter().map(|d| (d.shader.name(), d.blend)).collect();
    drop(draws);

    // Each opaque shader alone, the background alone, the blended pass (everything: its time
    // is the "blend" stage's).
    let mut passes: Vec<(String, &'static str, Variant)> = Vec::new();
    for (d, (name, blend)) in names.iter().enumerate() {
        if *blend == pipeline::Blend::Opaque {
            let v = Variant {
                shading: p.shading.clone(),
                only: Only::Draw(d),
            };
            passes.push((name.to_string(), "shade", v));
        }
    }
    passes.push((
        "background".into(),
        "shade",
        Variant {
            shading: p.shading.clone(),
            only: Only::Background,
        },
    ));
    let blended: Vec<&str> = names
        .iter()
        .filter(|(_, b)| *b != pipeline::Blend::Opaque)
        .map(|(n, _)| *n)
        .collect();
    if !blended.is_empty() {
        let v = Variant {
            shading: p.shading.clone(),
            only: Only::All,
        };
        passes.push((blended.join(" + "), "blend", v));
    }

    // All terms on, then each term off.
    let mut variants = vec![(
        String::new(),
        String::new(),
        Variant {
            shading: p.shading.clone(),
            only: Only::All,
        },
    )];
    if with_terms {
        // One variant per term the scene uses: a copy of the uniforms with that bit off.
        let sh = &p.shading;
        let mut add =
            |name: &str,
             terms: &[(&str, u32)],
             uses: &dyn Fn(u32) -> bool,
             off: fn(&mut Shading) -> &mut crate::shaders::TermsOff| {
                for &(term, bit) in terms.iter().filter(|t| uses(t.1)) {
                    let mut s = sh.clone();
                    off(&mut s).0 |= bit;
                    let v = Variant {
                        shading: s,
                        only: Only::All,
                    };
                    variants.push((name.into(), term.into(), v));
                }
            };
        add(
            "ocean.frag",
            ocean_fragment::TERMS,
            &|bit| sh.ocean.uses(bit),
            |s| &mut s.ocean.off,
        );
        match sh.cloud_model {
            CloudModel::Phong => add("cloud_light.frag", cloud::TERMS, &|_| true, |s| {
                &mut s.clouds.off
            }),
            CloudModel::Report => add(
                "cloud (report C.5)",
                cloud_report::TERMS,
                &|bit| sh.clouds_report.uses(bit),
                |s| &mut s.clouds_report.off,
            ),
        }
    }

    let mut pass_times = vec![Vec::new(); passes.len()];
    let mut pass_items = vec![0u64; passes.len()];
    let mut on_times = Vec::new();
    let mut off_times = vec![Vec::new(); variants.len()];
    let mut diffs = vec![Vec::new(); variants.len()];
    for _ in 0..repeat {
        for (i, (_, pass, v)) in passes.iter().enumerate() {
            let (_, c, times) = shade_once(&p, &r, v);
            let stage = if *pass == "blend" { "blend" } else { "shade" };
            pass_times[i].push(times.get(stage).unwrap_or_default());
            pass_items[i] = match (*pass, v.only) {
                ("blend", _) => c.blended_samples,
                (_, Only::Background) => c.background_pixels,
                _ => c.shader_invocations,
            };
        }
        // on, off 1, on, off 2, ..., on: each term-off run between two all-on runs.
        let secs = |d: Duration| d.as_secs_f64();
        let mut before = shade_once(&p, &r, &variants[0].2).0;
        on_times.push(before);
        for (i, (_, _, v)) in variants.iter().enumerate().skip(1) {
            let off = shade_once(&p, &r, v).0;
            let after = shade_once(&p, &r, &variants[0].2).0;
            on_times.push(after);
            off_times[i].push(off);
            diffs[i].push((secs(before) + secs(after)) / 2.0 - secs(off));
            before = after;
        }
    }
    let shaders = passes
        .iter()
        .zip(&pass_times)
        .zip(&pass_items)
        .map(|(((name, pass, _), t), &items)| {
            let time = Timing::of(t);
            ShaderRow {
                shader: name.clone(),
                pass: pass.to_string(),
                items,
                time,
                ns_per_item: time.median_ms * 1e6 / items.max(1) as f64,
            }
        })
        .collect();
    let on = Timing::of(&on_times);
    let terms = variants
        .iter()
        .zip(off_times.iter().zip(&diffs))
        .skip(1)
        .map(|((shader, term, _), (t, d))| {
            let mut ms: Vec<f64> = d.iter().map(|s| s * 1e3).collect();
            ms.sort_by(f64::total_cmp);
            let n = ms.len();
            let cost = if n % 2 == 1 {
                ms[n / 2]
            } else {
                (ms[n / 2 - 1] + ms[n / 2]) / 2.0
            };
            TermRow {
                shader: shader.clone(),
                term: term.clone(),
                time_off: Timing::of(t),
                cost_ms: cost,
                noise_ms: (ms[n - 1] - ms[0]) / 2.0,
                percent: 100.0 * cost / on.median_ms.max(f64::MIN_POSITIVE),
            }
        })
        .collect();
    (shaders, on, terms, Timing::of(&setup_runs))
}

impl Report {
    /// The report as pretty JSON (the documented schema).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a report serializes")
    }

    /// A report read back from [`Report::to_json`]; names what is wrong otherwise.
    pub fn from_json(text: &str) -> Result<Report, String> {
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
        if v.get("schema").and_then(|s| s.as_str()) != Some("stormsea-profile") {
            return Err(
                "not a stormsea profile report (no \"schema\": \"stormsea-profile\")".into(),
            );
        }
        match v.get("version").and_then(|s| s.as_u64()) {
            Some(n) if n == SCHEMA_VERSION as u64 => {}
            n => {
                return Err(format!(
                    "report schema version {n:?}, this stormsea reads version {SCHEMA_VERSION}"
                ))
            }
        }
        serde_json::from_value(v).map_err(|e| e.to_string())
    }

    /// The last run as Chrome trace-event JSON: one track per thread (the frame's stages,
    /// each rayon worker's tiles), complete events in microseconds.
    pub fn trace_json(&self) -> String {
        use serde_json::json;
        let mut events = Vec::new();
        let mut tids: Vec<u32> = self.trace.iter().map(|s| s.tid).collect();
        tids.sort_unstable();
        tids.dedup();
        events.push(json!({"ph": "M", "pid": 1, "name": "process_name",
            "args": {"name": "stormsea"}}));
        for &tid in &tids {
            let name = if tid == 0 {
                "frame (stages)".to_string()
            } else {
                format!("worker {}", tid - 1)
            };
            events.push(
                json!({"ph": "M", "pid": 1, "tid": tid, "name": "thread_name",
                "args": {"name": name}}),
            );
        }
        for s in &self.trace {
            let mut e = json!({"ph": "X", "pid": 1, "tid": s.tid, "name": s.name,
                "cat": if s.tid == 0 { "stage" } else { "tile" },
                "ts": s.start_us, "dur": s.dur_us});
            if let Some([x0, y0, x1, y1]) = s.tile {
                e["args"] = json!({"x0": x0, "y0": y0, "x1": x1, "y1": y1});
            }
            events.push(e);
        }
        serde_json::to_string(&json!({"traceEvents": events, "displayTimeUnit": "ms"}))
            .expect("a trace serializes")
    }

    /// The human-readable tables.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let f = &self.frame;
        let _ = writeln!(
            o,
            "stormsea profile: {}x{}, {} sample(s), supersample {}, N={}, {} thread(s), {} run(s)",
            f.width, f.height, f.samples, f.supersample, f.ocean_n, f.threads, self.runs
        );
        let _ = writeln!(
            o,
            "\n{:<16}{:>10}{:>9}{:>9}{:>8}   per item",
            "stage", "median ms", "min", "max", "share"
        );
        for s in &self.stages {
            let per = match (s.ns_per_item, &s.per) {
                (Some(ns), Some(what)) => format!("{ns:.1} ns/{what}"),
                _ => String::new(),
            };
            let _ = writeln!(
                o,
                "{:<16}{:>10.1}{:>9.1}{:>9.1}{:>7.1}%   {per}",
                s.name,
                s.time.median_ms,
                s.time.min_ms,
                s.time.max_ms,
                s.share * 100.0
            );
            if s.name == "setup+raster" {
                let sa = &self.setup_alone;
                let _ = writeln!(
                    o,
                    "  of which setup{:>10.1}{:>9.1}{:>9.1}           classify, clip, coarse test, set \
                     up, timed alone on the finished frame; the rest is rasterization",
                    sa.median_ms, sa.min_ms, sa.max_ms
                );
            }
        }
        let t = &self.total;
        let _ = writeln!(
            o,
            "{:<16}{:>10.1}{:>9.1}{:>9.1}\n{:<16}{:>10.1}  ({:.1} % of the total)",
            "total",
            t.median_ms,
            t.min_ms,
            t.max_ms,
            "sum of stages",
            self.stage_sum_ms,
            100.0 * self.stage_sum_ms / t.median_ms.max(f64::MIN_POSITIVE)
        );
        o.push_str("\ncounters (last run)\n");
        o.push_str(&counters_text(&self.counters));
        let _ = writeln!(
            o,
            "\nshaders, each alone (median of {} on one rasterized frame)",
            self.runs
        );
        for s in &self.shaders {
            let unit = if s.pass == "blend" { "sample" } else { "pixel" };
            let _ = writeln!(
                o,
                "  {:<22}{:<7}{:>10} {unit}s {:>9.1} ms ({:.1}-{:.1}) {:>8.1} ns/{unit}",
                s.shader,
                s.pass,
                s.items,
                s.time.median_ms,
                s.time.min_ms,
                s.time.max_ms,
                s.ns_per_item
            );
        }
        if !self.terms.is_empty() {
            let a = &self.shading_all_on;
            let _ = writeln!(
                o,
                "\nshader terms: all-on shading minus shading with the term off, paired run by \
                 run\n(all on: {:.1} ms median, {:.1}-{:.1}; +- is half the spread of the pairs{})",
                a.median_ms,
                a.min_ms,
                a.max_ms,
                if self.runs < 2 {
                    "; one run: no noise estimate, use --repeat"
                } else {
                    ""
                }
            );
            for t in &self.terms {
                let _ = writeln!(
                    o,
                    "  {:<20}{:<16}{:>8.1} ms +-{:<6.1}{:>6.1} %",
                    t.shader, t.term, t.cost_ms, t.noise_ms, t.percent
                );
            }
        }
        o
    }

    /// This report against an earlier one: total, stages, shaders and terms, with deltas.
    pub fn compare_table(&self, base: &Report) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "{:<30}{:>10}{:>10}{:>10}{:>8}",
            "against baseline", "now ms", "before", "delta", "%"
        );
        let mut row = |name: &str, now: f64, before: Option<f64>| {
            match before {
                Some(b) => {
                    let pct = 100.0 * (now - b) / b.abs().max(f64::MIN_POSITIVE);
                    let _ = writeln!(
                        o,
                        "{name:<30}{now:>10.1}{b:>10.1}{:>+10.1}{pct:>+7.1}%",
                        now - b
                    );
                }
                None => {
                    let _ = writeln!(o, "{name:<30}{now:>10.1}{:>10}", "-");
                }
            };
        };
        row("total", self.total.median_ms, Some(base.total.median_ms));
        for s in &self.stages {
            let b = base.stages.iter().find(|x| x.name == s.name);
            row(&s.name, s.time.median_ms, b.map(|x| x.time.median_ms));
        }
        for s in &self.shaders {
            let b = base
                .shaders
                .iter()
                .find(|x| x.shader == s.shader && x.pass == s.pass);
            let name = format!("{} ({})", s.shader, s.pass);
            row(&name, s.time.median_ms, b.map(|x| x.time.median_ms));
        }
        for t in &self.terms {
            let b = base
                .terms
                .iter()
                .find(|x| x.shader == t.shader && x.term == t.term);
            let name = format!("{}: {}", t.shader, t.term);
            row(&name, t.cost_ms, b.map(|x| x.cost_ms));
        }
        o
    }
}

/// The counters as indented lines of text (the profile table's, `render --stats`'s).
pub fn counters_text(c: &Counters) -> String {
    let covered = c.pixels_shaded.max(1) as f64;
    format!(
        "  vertices      {} shaded, {} culled{}\n  \
         triangles     {} in, {} culled (outside{}), {} clipped, {} back-facing, {} degenerate, \
         {} cover no sample, {} set up, {} hidden (coarse depth)\n  \
         binning       {} chunks, {} shading tiles\n  \
         fragments     {} ({:.2} per covered pixel), {} failed the depth test ({:.1} %)\n  \
         pixels        {} covered, {} shader runs ({:.3} per covered pixel), {} background, \
         {} blended samples\n  \
         quads         not used (derivatives from each triangle's plane)\n",
        c.vertices_shaded,
        c.vertices_culled,
        match c.vertices_left_out {
            0 => String::new(),
            k => format!(", {k} left out (ocean.lod)"),
        },
        c.triangles_in,
        c.triangles_culled,
        match c.triangles_enclosed {
            0 => String::new(),
            k => format!(", or {k} inside other cloud spheres"),
        },
        c.triangles_clipped,
        c.triangles_backface,
        c.triangles_degenerate,
        c.triangles_no_sample,
        c.triangles_set_up,
        c.triangles_hidden,
        c.chunks,
        c.tiles,
        c.fragments,
        c.fragments as f64 / covered,
        c.depth_rejected,
        100.0 * c.depth_rejected as f64 / c.fragments.max(1) as f64,
        c.pixels_shaded,
        c.shader_invocations,
        c.shader_invocations as f64 / covered,
        c.background_pixels,
        c.blended_samples
    )
}

/// The pixel maps of one frame of `scene` (for tests and tools that want the numbers
/// behind the heat maps).
pub fn pixel_maps(scene: &Scene) -> Result<PixelMaps, Error> {
    let probe = Probe::new(false, true);
    render_probed(scene, View::Shaded, Culling::On, &probe)?;
    Ok(probe.take_maps().expect("pixels were asked for"))
}
