//! What the profiler asks of the pipeline: spans for a trace (one per work tile, on the
//! thread that ran it) and per-pixel maps for heat maps.
//!
//! With a probe that is off (the default) the stages skip all of it: the rasterizer is
//! compiled twice (with and without per-sample fragment counts) and shading tests one flag
//! per row of a block.

use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Which timeline a span belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Track {
    /// The thread that runs the frame's stages one after another.
    Frame,
    /// Rayon worker `i` of the pool the frame runs on.
    Worker(u32),
}

impl Track {
    /// The track of the calling thread: its rayon worker index, or [`Track::Frame`] outside
    /// a pool.
    pub fn current() -> Track {
        match rayon::current_thread_index() {
            Some(i) => Track::Worker(i as u32),
            None => Track::Frame,
        }
    }
}

/// One timed piece of work.
#[derive(Clone, Debug)]
pub struct Span {
    /// What ran: a stage name, or the kind of tile (`raster chunk`, `shade block`, ...).
    pub name: &'static str,
    pub track: Track,
    pub start: Instant,
    pub dur: Duration,
    /// The tile's pixel rectangle `[x0, y0, x1, y1)` where it has one.
    pub tile: Option<[u32; 4]>,
}

impl Span {
    /// A span of work that started at `start` and ends now, on the calling thread's track.
    pub fn since(name: &'static str, start: Instant, tile: Option<[u32; 4]>) -> Span {
        Span {
            name,
            track: Track::current(),
            start,
            dur: start.elapsed(),
            tile,
        }
    }
}

/// Bits of [`PixelMaps::class`]: what was wrong with a shader's raw output at the pixel.
pub const CLASS_NAN: u8 = 1;
pub const CLASS_INF: u8 = 2;
pub const CLASS_NEGATIVE: u8 = 4;

/// The class bits of one raw shader output.
#[inline]
pub fn classify_output(c: glam::Vec4) -> u8 {
    let mut k = 0;
    for v in c.to_array() {
        if v.is_nan() {
            k |= CLASS_NAN;
        } else if v.is_infinite() {
            k |= CLASS_INF;
        } else if v < 0.0 {
            k |= CLASS_NEGATIVE;
        }
    }
    k
}

/// Per-pixel measurements of one frame, row-major, `width * height` each.
#[derive(Clone, Debug, PartialEq)]
pub struct PixelMaps {
    pub width: u32,
    pub height: u32,
    /// Fragments (samples that passed the edge test, opaque and blended) per pixel, divided
    /// by the samples per pixel: depth complexity.
    pub overdraw: Vec<f32>,
    /// Shading time spent on the pixel in nanoseconds: each row of a shading block is
    /// timed and its time spread evenly over the pixels in it that a primitive covers;
    /// each blended triangle's time is spread over the pixels it blended into. 0 where
    /// nothing but the background was shaded.
    pub cost_ns: Vec<f32>,
    /// Area in pixels of the triangle that won the pixel's first covered sample; 0 where
    /// no triangle covers it.
    pub triangle_area: Vec<f32>,
    /// [`CLASS_NAN`] | [`CLASS_INF`] | [`CLASS_NEGATIVE`] of any shader output at the pixel.
    pub class: Vec<u8>,
}

/// Requests and results of profiling, shared by the stages of one frame.
#[derive(Debug, Default)]
pub struct Probe {
    /// Record tile spans.
    pub trace: bool,
    /// Collect [`PixelMaps`].
    pub pixels: bool,
    spans: Mutex<Vec<Span>>,
    maps: Mutex<Option<PixelMaps>>,
}

impl Probe {
    /// A probe that asks for nothing.
    pub fn off() -> Self {
        Self::default()
    }

    pub fn new(trace: bool, pixels: bool) -> Self {
        Probe {
            trace,
            pixels,
            ..Self::default()
        }
    }

    pub fn record(&self, spans: impl IntoIterator<Item = Span>) {
        if self.trace {
            self.spans
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .extend(spans);
        }
    }

    pub fn set_maps(&self, maps: PixelMaps) {
        *self.maps.lock().unwrap_or_else(|e| e.into_inner()) = Some(maps);
    }

    /// The tile spans recorded so far (in no particular order), leaving none.
    pub fn take_spans(&self) -> Vec<Span> {
        std::mem::take(&mut *self.spans.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// The last frame's pixel maps, if [`Probe::pixels`] was set.
    pub fn take_maps(&self) -> Option<PixelMaps> {
        self.maps.lock().unwrap_or_else(|e| e.into_inner()).take()
    }
}

/// Per-sample fragment counts, kept by the visibility buffer when a probe asks for pixels.
#[derive(Debug, Default)]
pub struct FragmentCounts {
    cells: Vec<AtomicU32>,
}

impl FragmentCounts {
    pub fn new(n: usize) -> Self {
        FragmentCounts {
            cells: (0..n).map(|_| AtomicU32::new(0)).collect(),
        }
    }

    pub fn is_on(&self) -> bool {
        !self.cells.is_empty()
    }

    #[inline(always)]
    pub fn add(&self, cell: usize) {
        self.cells[cell].fetch_add(1, Relaxed);
    }

    /// Fragments per pixel divided by `samples` (cells are pixel-major).
    pub fn per_pixel(&self, samples: usize) -> Vec<f32> {
        self.cells
            .chunks_exact(samples)
            .map(|c| c.iter().map(|v| v.load(Relaxed)).sum::<u32>() as f32 / samples as f32)
            .collect()
    }
}

impl PixelMaps {
    /// The maps of a `k`-times supersampled frame at the displayed size: per displayed
    /// pixel, overdraw averaged, cost summed, triangle area averaged over the covered
    /// sub-pixels (in displayed pixels), classes combined.
    pub fn downsample(&self, k: u32) -> PixelMaps {
        let (w, h) = (self.width / k, self.height / k);
        let n = (w * h) as usize;
        let mut out = PixelMaps {
            width: w,
            height: h,
            overdraw: vec![0.0; n],
            cost_ns: vec![0.0; n],
            triangle_area: vec![0.0; n],
            class: vec![0; n],
        };
        let kk = (k * k) as f32;
        for y in 0..h {
            for x in 0..w {
                let o = (y * w + x) as usize;
                let mut covered = 0;
                for j in 0..k {
                    for i in 0..k {
                        let s = ((y * k + j) * self.width + x * k + i) as usize;
                        out.overdraw[o] += self.overdraw[s] / kk;
                        out.cost_ns[o] += self.cost_ns[s];
                        if self.triangle_area[s] > 0.0 {
                            out.triangle_area[o] += self.triangle_area[s] / kk;
                            covered += 1;
                        }
                        out.class[o] |= self.class[s];
                    }
                }
                if covered > 0 {
                    out.triangle_area[o] /= covered as f32;
                }
            }
        }
        out
    }
}
