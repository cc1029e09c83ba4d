//! Counters and stage times of one frame, filled in by the stages that own them.

use std::time::Duration;

/// Event counts of one frame. Sums over chunks and rows, so exact for any thread count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub vertices_shaded: u64,
    pub vertices_culled: u64,
    pub triangles_in: u64,
    pub triangles_culled: u64,
    /// Set-up triangles dropped for facing ([`Cull::Back`](super::draw::Cull)).
    pub triangles_backface: u64,
    pub triangles_clipped: u64,
    pub triangles_degenerate: u64,
    pub triangles_no_sample: u64,
    pub triangles_set_up: u64,
    /// Work chunks the triangle stream was cut into.
    pub chunks: u64,
    /// Samples that passed the edge test (each then depth-tested once).
    pub fragments: u64,
    pub pixels_shaded: u64,
    /// Fragment shader runs: one per pixel per primitive covering any of its samples.
    pub shader_invocations: u64,
    /// Samples that blended draws wrote (passed coverage and depth).
    pub blended_samples: u64,
}

impl Counters {
    pub fn add(&mut self, o: &Counters) {
        self.vertices_shaded += o.vertices_shaded;
        self.vertices_culled += o.vertices_culled;
        self.triangles_in += o.triangles_in;
        self.triangles_culled += o.triangles_culled;
        self.triangles_backface += o.triangles_backface;
        self.triangles_clipped += o.triangles_clipped;
        self.triangles_degenerate += o.triangles_degenerate;
        self.triangles_no_sample += o.triangles_no_sample;
        self.triangles_set_up += o.triangles_set_up;
        self.chunks += o.chunks;
        self.fragments += o.fragments;
        self.pixels_shaded += o.pixels_shaded;
        self.shader_invocations += o.shader_invocations;
        self.blended_samples += o.blended_samples;
    }
}

/// Wall time of each stage of one frame.
#[derive(Clone, Debug, Default)]
pub struct StageTimes {
    pub stages: Vec<(&'static str, Duration)>,
}

impl StageTimes {
    pub fn push(&mut self, name: &'static str, d: Duration) {
        self.stages.push((name, d));
    }

    pub fn total(&self) -> Duration {
        self.stages.iter().map(|s| s.1).sum()
    }
}

/// Times a closure and records it under `name`.
pub fn timed<T>(times: &mut StageTimes, name: &'static str, f: impl FnOnce() -> T) -> T {
    let t = std::time::Instant::now();
    let r = f();
    times.push(name, t.elapsed());
    r
}
