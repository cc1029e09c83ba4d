//! Counters and stage times of one frame, filled in by the stages that own them.

use std::time::{Duration, Instant};

/// Event counts of one frame. Sums over chunks and rows, so exact for any thread count, all
/// but the counts of what a coarse or fine depth test found when it ran:
/// [`Counters::triangles_hidden`], [`Counters::fragments`], [`Counters::depth_rejected`],
/// and the setup outcomes of the triangles the coarse test did not skip before setup
/// ([`Counters::triangles_set_up`], `_no_sample`, `_degenerate`, `_backface`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Counters {
    pub vertices_shaded: u64,
    /// Vertices not shaded: outside the view, or used only by opaque cloud triangles left
    /// out inside other spheres.
    pub vertices_culled: u64,
    /// Grid vertices in the rows level of detail left out (`ocean.lod`; 0 without it).
    #[serde(default)]
    pub vertices_left_out: u64,
    pub triangles_in: u64,
    /// Opaque cloud triangles left out of the draw as hidden inside another sphere
    /// ([`CloudMesh::unenclosed_faces`](crate::geometry::CloudMesh::unenclosed_faces));
    /// the rasterizer counts them among `triangles_culled`, unfetched.
    #[serde(default)]
    pub triangles_enclosed: u64,
    pub triangles_culled: u64,
    /// Set-up triangles dropped for facing ([`Cull::Back`](super::draw::Cull)).
    pub triangles_backface: u64,
    pub triangles_clipped: u64,
    pub triangles_degenerate: u64,
    pub triangles_no_sample: u64,
    pub triangles_set_up: u64,
    /// Work chunks the triangle stream was cut into.
    pub chunks: u64,
    /// Triangles the coarse depth buffer showed hidden, skipped before setup (by their
    /// widened float bounds) or after it (by their exact bounds), before any sample was
    /// tested. Like [`Counters::depth_rejected`] this depends on the order chunks ran in.
    #[serde(default)]
    pub triangles_hidden: u64,
    /// Samples that passed the edge test and were depth-tested (each once). Samples in tiles
    /// the coarse depth buffer showed hidden are not tested, so this too depends on the order
    /// chunks ran in, except with the profiler's maps on: then every covered sample is
    /// tested (depth complexity).
    pub fragments: u64,
    /// Opaque fragments that failed the depth test when tested. Unlike the other counts this
    /// depends on the order chunks ran in (nearest first, split between threads).
    pub depth_rejected: u64,
    /// Shading tiles (blocks of pixels) of the opaque pass.
    pub tiles: u64,
    pub pixels_shaded: u64,
    /// Pixels the background shader ran for (a sample no primitive covers).
    pub background_pixels: u64,
    /// Fragment shader runs: one per pixel per primitive covering any of its samples.
    pub shader_invocations: u64,
    /// Samples that blended draws wrote (passed coverage and depth).
    pub blended_samples: u64,
}

impl Counters {
    pub fn add(&mut self, o: &Counters) {
        self.vertices_shaded += o.vertices_shaded;
        self.vertices_culled += o.vertices_culled;
        self.vertices_left_out += o.vertices_left_out;
        self.triangles_in += o.triangles_in;
        self.triangles_enclosed += o.triangles_enclosed;
        self.triangles_culled += o.triangles_culled;
        self.triangles_backface += o.triangles_backface;
        self.triangles_clipped += o.triangles_clipped;
        self.triangles_degenerate += o.triangles_degenerate;
        self.triangles_no_sample += o.triangles_no_sample;
        self.triangles_set_up += o.triangles_set_up;
        self.chunks += o.chunks;
        self.triangles_hidden += o.triangles_hidden;
        self.fragments += o.fragments;
        self.depth_rejected += o.depth_rejected;
        self.tiles += o.tiles;
        self.pixels_shaded += o.pixels_shaded;
        self.background_pixels += o.background_pixels;
        self.shader_invocations += o.shader_invocations;
        self.blended_samples += o.blended_samples;
    }
}

/// One stage's wall time.
#[derive(Clone, Copy, Debug)]
pub struct Stage {
    pub name: &'static str,
    pub start: Instant,
    pub time: Duration,
}

/// Wall time of each stage of one frame, in the order they ran.
#[derive(Clone, Debug, Default)]
pub struct StageTimes {
    pub stages: Vec<Stage>,
}

impl StageTimes {
    pub fn push(&mut self, name: &'static str, start: Instant, time: Duration) {
        self.stages.push(Stage { name, start, time });
    }

    pub fn total(&self) -> Duration {
        self.stages.iter().map(|s| s.time).sum()
    }

    /// The time of the stage called `name` (summed if it ran more than once).
    pub fn get(&self, name: &str) -> Option<Duration> {
        let mut found = self.stages.iter().filter(|s| s.name == name).peekable();
        found.peek()?;
        Some(found.map(|s| s.time).sum())
    }
}

/// Times a closure and records it under `name`.
pub fn timed<T>(times: &mut StageTimes, name: &'static str, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let r = f();
    times.push(name, t, t.elapsed());
    r
}
