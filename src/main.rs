//! The `stormsea` command line: parses arguments, calls the library, prints errors.
//! Exit status: 0 on success, 2 for bad input (arguments, scene values), 1 for I/O failures.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use stormsea::output::HeatKind;
use stormsea::profile::Report;
use stormsea::{Error, Preset, Scene, View};

// Huge pages for the frame's big buffers where Linux offers them (see the module).
#[global_allocator]
static ALLOC: stormsea::alloc::HugePages = stormsea::alloc::HugePages;

#[derive(Parser)]
#[command(name = "stormsea", version, about = "Render a stormy sea on the CPU")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a still to PNG.
    Render(RenderArgs),
    /// Measure what each stage, shader and shader term costs.
    Profile(ProfileArgs),
    /// Say how a test image differs from a reference (FLIP, PSNR, SSIM); exit 1 past a gate.
    Compare(CompareArgs),
    /// Print a preset as a complete, commented scene file.
    Scene {
        /// Which preset.
        #[arg(long, value_enum, default_value = "storm")]
        preset: Preset,
    },
}

#[derive(Args)]
struct RenderArgs {
    /// Output PNG path (written atomically).
    #[arg(short, long, default_value = "storm.png")]
    output: PathBuf,
    #[command(flatten)]
    scene: SceneArgs,
    /// What to draw: the frame, its wireframe, or a heat map (cost, overdraw,
    /// triangle-size, nan) with its legend.
    #[arg(long, value_enum, default_value = "shaded")]
    view: View,
    /// Print per-stage times and counters.
    #[arg(long)]
    stats: bool,
    /// Which renderer: this CPU rasterizer, or the GPU path through wgpu (needs the `gpu`
    /// cargo feature).
    #[arg(long, value_enum, default_value = "cpu")]
    backend: Backend,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Backend {
    Cpu,
    Gpu,
}

#[derive(Args)]
struct ProfileArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// End-to-end runs; the table gives their median, min and max.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
    /// Write the report as JSON (schema in README, "Profiling").
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write the last run as a Chrome trace (open in https://ui.perfetto.dev or chrome://tracing).
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Also render a heat map (written to --out).
    #[arg(long, value_enum, requires = "out")]
    heatmap: Option<HeatKind>,
    /// Where the heat map goes.
    #[arg(long, value_name = "FILE", requires = "heatmap")]
    out: Option<PathBuf>,
    /// Print the deltas against an earlier `--json` report.
    #[arg(long, value_name = "FILE")]
    baseline: Option<PathBuf>,
    /// Skip timing each shader term (one shading pass per term and run).
    #[arg(long)]
    no_terms: bool,
    /// Also write the last run's frame to this PNG.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

#[derive(Args)]
struct CompareArgs {
    /// The reference image (PNG 8 or 16 bit, JPEG, BMP, TGA, TIFF, WebP, PNM, QOI).
    reference: PathBuf,
    /// The image to judge against it.
    test: PathBuf,
    /// Write the metrics as JSON to FILE (`-`: standard output, instead of the summary).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write the FLIP error map (magma, with a colour bar).
    #[arg(long, value_name = "FILE")]
    diff: Option<PathBuf>,
    /// Write reference | difference | test side by side, labelled.
    #[arg(long, value_name = "FILE")]
    panel: Option<PathBuf>,
    /// Exit 1 if the mean FLIP error exceeds this.
    #[arg(long, value_name = "X")]
    max_mean: Option<f64>,
    /// Exit 1 if the 99th percentile of the FLIP error exceeds this.
    #[arg(long, value_name = "Y")]
    max_p99: Option<f64>,
    /// Scale the test image to the reference's size instead of refusing a mismatch.
    #[arg(long)]
    resize: bool,
}

/// Which scene, at which size and time, on how many threads.
#[derive(Args)]
struct SceneArgs {
    /// Embedded preset to start from.
    #[arg(long, value_enum, conflicts_with = "scene")]
    preset: Option<Preset>,
    /// Scene file (TOML); missing keys come from its `base` preset.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Override a scene value, e.g. `--set ocean.n=512` (repeatable, applied in order).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Frame width (overrides frame.width).
    #[arg(long)]
    width: Option<u32>,
    /// Frame height (overrides frame.height).
    #[arg(long)]
    height: Option<u32>,
    /// Samples per pixel, 1, 2, 4, 8 or 16 (overrides frame.samples).
    #[arg(long)]
    samples: Option<u32>,
    /// Supersampling factor 1..=16 (overrides frame.supersample).
    #[arg(long)]
    supersample: Option<u32>,
    /// Shader time t in seconds (overrides time).
    #[arg(long)]
    time: Option<f32>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
}

fn load_scene(a: &SceneArgs) -> Result<Scene, Error> {
    let mut sets = a.sets.clone();
    if let Some(w) = a.width {
        sets.push(format!("frame.width={w}"));
    }
    if let Some(n) = a.samples {
        sets.push(format!("frame.samples={n}"));
    }
    if let Some(k) = a.supersample {
        sets.push(format!("frame.supersample={k}"));
    }
    if let Some(h) = a.height {
        sets.push(format!("frame.height={h}"));
    }
    if let Some(t) = a.time {
        sets.push(format!("time={t:?}"));
    }
    match (&a.scene, a.preset) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })?;
            Scene::from_toml_with_overrides(&text, &sets).map_err(|e| match e {
                Error::Scene(m) => Error::Scene(format!("{}: {m}", path.display())),
                e => e,
            })
        }
        (None, preset) => Scene::preset_with_overrides(preset.unwrap_or(Preset::Storm), &sets),
    }
}

#[cfg(feature = "gpu")]
fn run_render_gpu(a: &RenderArgs, scene: &Scene) -> Result<(), Error> {
    let start = std::time::Instant::now();
    if a.view != View::Shaded {
        return Err(Error::Invalid(
            "--backend gpu draws the shaded view only".into(),
        ));
    }
    let frame = stormsea::gpu::render(scene)?;
    stormsea::output::write_png(&a.output, &frame.image)?;
    if a.stats {
        eprintln!("stage              ms");
        for (name, d) in &frame.times {
            eprintln!("{name:<14} {:>7.1}", d.as_secs_f64() * 1e3);
        }
    }
    eprintln!(
        "stormsea: gpu backend on {}: {}x{}, {:.2} s -> {}",
        frame.adapter,
        frame.image.width,
        frame.image.height,
        start.elapsed().as_secs_f64(),
        a.output.display()
    );
    Ok(())
}

#[cfg(not(feature = "gpu"))]
fn run_render_gpu(_a: &RenderArgs, _scene: &Scene) -> Result<(), Error> {
    Err(Error::Invalid(
        "this stormsea was built without the gpu backend: build with `--features gpu`".into(),
    ))
}

fn run_render(a: RenderArgs) -> Result<(), Error> {
    let start = std::time::Instant::now();
    let scene = load_scene(&a.scene)?;
    if a.backend == Backend::Gpu {
        return stormsea::with_threads(a.scene.threads, || run_render_gpu(&a, &scene))?;
    }
    let frame = stormsea::with_threads(a.scene.threads, || stormsea::render(&scene, a.view))??;
    let t = std::time::Instant::now();
    let png = stormsea::output::encode_png(&frame.image)?;
    let encode = t.elapsed();
    stormsea::output::write_atomic(&a.output, &png)?;
    let s = &frame.stats;
    if a.stats {
        let total = start.elapsed();
        eprintln!("stage              ms");
        for st in &s.times.stages {
            eprintln!("{:<14} {:>7.1}", st.name, st.time.as_secs_f64() * 1e3);
        }
        eprintln!("{:<14} {:>7.1}", "encode", encode.as_secs_f64() * 1e3);
        eprintln!("{:<14} {:>7.1}", "total", total.as_secs_f64() * 1e3);
        eprint!(
            "counters\n{}",
            stormsea::profile::counters_text(&s.counters)
        );
    }
    eprintln!(
        "stormsea: {}x{}, {} vertices, {} triangles, {:.2} s -> {}",
        frame.image.width,
        frame.image.height,
        s.vertices,
        s.triangles,
        start.elapsed().as_secs_f64(),
        a.output.display()
    );
    Ok(())
}

fn read_file(path: &PathBuf) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.clone(),
        source,
    })
}

fn run_profile(a: ProfileArgs) -> Result<(), Error> {
    // Read the baseline first: a bad one should fail before minutes of measuring.
    let baseline = match &a.baseline {
        Some(path) => Some(
            Report::from_json(&read_file(path)?)
                .map_err(|e| Error::Invalid(format!("{}: {e}", path.display())))?,
        ),
        None => None,
    };
    let opts = stormsea::profile::Options {
        repeat: a.repeat as usize,
        terms: !a.no_terms,
        trace: a.trace.is_some(),
        heatmap: a.heatmap,
    };
    let load = || load_scene(&a.scene);
    let (report, png, heat) =
        stormsea::with_threads(a.scene.threads, || stormsea::profile::profile(&load, &opts))??;
    print!("{}", report.table());
    if let Some(base) = &baseline {
        println!();
        print!("{}", report.compare_table(base));
    }
    if let Some(path) = &a.json {
        stormsea::output::write_atomic(path, report.to_json().as_bytes())?;
    }
    if let Some(path) = &a.trace {
        stormsea::output::write_atomic(path, report.trace_json().as_bytes())?;
    }
    if let (Some(img), Some(path)) = (&heat, &a.out) {
        stormsea::output::write_png(path, img)?;
    }
    if let Some(path) = &a.output {
        stormsea::output::write_atomic(path, &png)?;
    }
    Ok(())
}

/// Compares; `Ok(false)` when a gate failed (the reason is printed).
fn run_compare(a: CompareArgs) -> Result<bool, Error> {
    use stormsea::compare;
    for (name, v) in [("--max-mean", a.max_mean), ("--max-p99", a.max_p99)] {
        if let Some(v) = v {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::Invalid(format!("{name} must be in 0..=1, got {v}")));
            }
        }
    }
    let reference = compare::load(&a.reference)?;
    let mut test = compare::load(&a.test)?;
    if a.resize && (test.width, test.height) != (reference.width, reference.height) {
        test = compare::resize(&test, reference.width, reference.height);
    }
    let (c, map) = compare::compare(&reference, &test)?;
    match &a.json {
        Some(p) if p.as_os_str() == "-" => {
            println!("{}", serde_json::to_string_pretty(&c).expect("serializes"))
        }
        Some(p) => {
            let json = serde_json::to_string_pretty(&c).expect("serializes");
            stormsea::output::write_atomic(p, json.as_bytes())?;
            print!("{}", c.text());
        }
        None => print!("{}", c.text()),
    }
    if let Some(p) = &a.diff {
        let img = compare::diff_image(&map, c.width, c.height, &c.flip);
        stormsea::output::write_png(p, &img)?;
    }
    if let Some(p) = &a.panel {
        stormsea::output::write_png(p, &compare::panel(&reference, &test, &map, &c.flip))?;
    }
    let mut ok = true;
    if let Some(x) = a.max_mean.filter(|&x| c.flip.mean > x) {
        eprintln!(
            "stormsea: compare: FLIP mean {:.5} exceeds --max-mean {x}",
            c.flip.mean
        );
        ok = false;
    }
    if let Some(y) = a.max_p99.filter(|&y| c.flip.p99 > y) {
        eprintln!(
            "stormsea: compare: FLIP p99 {:.5} exceeds --max-p99 {y}",
            c.flip.p99
        );
        ok = false;
    }
    Ok(ok)
}

fn main() -> ExitCode {
    stormsea::alloc::configure();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => run_render(a),
        Command::Profile(a) => run_profile(a),
        Command::Compare(a) => match run_compare(a) {
            Ok(false) => return ExitCode::from(1),
            r => r.map(|_| ()),
        },
        Command::Scene { preset } => {
            print!("{}", preset.toml());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stormsea: error: {e}");
            match e {
                Error::Io { .. } | Error::Encode(_) => ExitCode::from(1),
                Error::Scene(_) | Error::Invalid(_) => ExitCode::from(2),
            }
        }
    }
}
