//! One frame from a scene: geometry, vertex stage, then the pipeline (or the wireframe view).
//! This is the only module that knows both the scene's contents and the pipeline.

use crate::geometry::{lightning, lod_rows, BlockMask, Camera, CloudMesh, OceanGrid, Sphere};
use crate::lane::{load_clamped, Lane};
use crate::output::{heatmap, wireframe, HeatKind, WireLayer};
use crate::pipeline::vertex::{store_codes, Derived, RowOut, Viewport};
use crate::pipeline::VertexBuffer;
use crate::pipeline::{self, timed, Counters, Draw, Probe, StageTimes};
use crate::scene::{CloudModel, Scene};
use crate::shaders::background::{background, BackgroundUniforms};
use crate::shaders::cloud::{
    cloud_vertex, CloudFragmentUniforms, CloudVaryings, CloudVertexUniforms,
};
use crate::shaders::cloud_report::CloudReportUniforms;
use crate::shaders::lightning::{BoltShader, Flash};
use crate::shaders::ocean_fragment::OceanFragmentUniforms;
use crate::shaders::ocean_vertex::{
    derived_varyings, ocean_vertex_lanes, OceanVaryings, OceanVertexUniforms, RowNoise,
};
use crate::{Error, Image};
use glam::{Mat3, Vec3, Vec4};
use rayon::prelude::*;

/// What to draw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum View {
    /// The shaded frame.
    #[default]
    Shaded,
    /// Triangle edges over the background (the report's Enable_WF fallback).
    Wireframe,
    /// Heat map of shading time per pixel.
    Cost,
    /// Heat map of fragments per sample (depth complexity).
    Overdraw,
    /// Heat map of the visible triangles' area, log scale.
    TriangleSize,
    /// NaN, infinite and negative shader output marked over the frame.
    Nan,
}

impl View {
    /// The heat map this view shows, if it is one.
    pub fn heat(self) -> Option<HeatKind> {
        match self {
            View::Cost => Some(HeatKind::Cost),
            View::Overdraw => Some(HeatKind::Overdraw),
            View::TriangleSize => Some(HeatKind::TriangleSize),
            View::Nan => Some(HeatKind::Nan),
            View::Shaded | View::Wireframe => None,
        }
    }
}

/// Sizes and measurements of one rendered frame.
#[derive(Clone, Debug, Default)]
pub struct FrameStats {
    pub vertices: u64,
    pub triangles: u64,
    /// Ocean vertices the vertex stage shaded (the rest of `counters.vertices_shaded` are
    /// clouds' and the bolt's).
    pub ocean_vertices_shaded: u64,
    pub counters: Counters,
    pub times: StageTimes,
}

/// A rendered frame and how it went.
pub struct Rendered {
    pub image: Image,
    pub stats: FrameStats,
}

/// Whether geometry outside the view is dropped before the vertex stage. Culling is
/// conservative, so every setting gives the same image (tested); `Off` exists to show that.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Culling {
    /// What lies outside the view, and opaque clouds' triangles hidden inside other spheres
    /// ([`CloudMesh::unenclosed_faces`]) with the vertices only they use.
    #[default]
    On,
    /// Only what lies outside the view: for views of the whole mesh that is there (the
    /// wireframe, the GPU backend), which draw hidden triangles too.
    Outside,
    Off,
}

/// The scene's geometry, ready for the vertex stage (the "geometry" stage's output).
pub struct Geometry {
    pub camera: Camera,
    pub grid: OceanGrid,
    pub clouds: CloudMesh,
    /// How the clouds are shaded (the vertex stage stores what that shader reads).
    pub cloud_model: CloudModel,
    /// The lightning bolt's ribbons (positions, triangles); empty without lightning.
    pub bolt: (Vec<Vec3>, Vec<[u32; 3]>),
}

impl Geometry {
    /// Culling blocks, the grid rows they keep (with stage 1, which the vertex stage runs
    /// row by row), and the cloud spheres.
    pub fn build(scene: &Scene) -> Self {
        Self::build_with(scene, Culling::On)
    }

    pub fn build_with(scene: &Scene, culling: Culling) -> Self {
        let camera = Camera::new(scene);
        let mask = BlockMask::new(scene, &camera);
        let n = scene.ocean.n;
        let cull = culling != Culling::Off;
        let (grid, clouds) = rayon::join(
            || {
                let rows = lod_rows(scene, &camera);
                // The block rows of each kept row's cells (up to the kept rows beside it),
                // which only culling asks about.
                let blocks: Vec<_> = match cull {
                    true => (0..rows.len())
                        .map(|r| {
                            let prev = r.checked_sub(1).map(|p| rows[p]);
                            BlockMask::block_rows(prev, rows[r], rows.get(r + 1).copied(), n)
                        })
                        .collect(),
                    false => Vec::new(),
                };
                let hull = |r: usize| match cull {
                    true => mask.row_span(blocks[r], n),
                    false => (0, n),
                };
                OceanGrid::build_rows(scene, rows, hull)
            },
            // A UV sphere lies inside its ball, so the ball test is conservative.
            || {
                let visible = |s: &Sphere| !cull || camera.may_see_sphere(s.center, s.radius);
                match scene.clouds.model {
                    // Opaque: the triangles inside other spheres left out when culling.
                    CloudModel::Phong => {
                        let mut mesh = CloudMesh::build_visible(&scene.clouds, visible);
                        mesh.faces =
                            (culling == Culling::On).then(|| mesh.unenclosed_faces(&camera));
                        mesh
                    }
                    // Blended: submitted back to front.
                    CloudModel::Report => {
                        let eye = Vec3::from(scene.camera.eye);
                        CloudMesh::build_sorted(&scene.clouds, eye, visible)
                    }
                }
            },
        );
        let bolt = if scene.lightning.enabled {
            let eye = Vec3::from(scene.camera.eye);
            lightning::ribbons(&lightning::bolt(&scene.lightning), eye)
        } else {
            (Vec::new(), Vec::new())
        };
        Geometry {
            camera,
            grid,
            clouds,
            cloud_model: scene.clouds.model,
            bolt,
        }
    }

    /// The bolt's vertex stage: positions only (one unused varying); projected into
    /// `viewport` if given.
    pub fn bolt_vertices(&self, viewport: Option<Viewport>) -> VertexBuffer {
        let vp = self.camera.proj * self.camera.view;
        let pos = &self.bolt.0;
        pipeline::vertex::run(pos.len(), 1, viewport, |i, out| {
            out[0] = 1.0;
            Some(vp * pos[i].extend(1.0))
        })
    }

    /// The ocean's vertex stage; projected into `viewport` if given.
    pub fn ocean_vertices(&self, scene: &Scene, viewport: Option<Viewport>) -> VertexBuffer {
        self.ocean_vertices_probed(scene, viewport, &Probe::off())
    }

    /// [`Geometry::ocean_vertices`], tracing its rows into `probe`.
    pub fn ocean_vertices_probed(
        &self,
        scene: &Scene,
        viewport: Option<Viewport>,
        probe: &Probe,
    ) -> VertexBuffer {
        let (lo, hi) = self.grid.extent();
        let u = OceanVertexUniforms::new(scene, self.camera.view, self.camera.proj, lo, hi);
        ocean_vertex_stage(&u, &self.grid, viewport, probe)
    }

    /// The clouds' vertex stage; projected into `viewport` if given. The opaque Phong
    /// clouds store only the normal and derive the view position
    /// ([`cloud::derived_varyings`](crate::shaders::cloud::derived_varyings)); the blended
    /// report clouds, which shade several fragments per pixel and read the position's
    /// derivatives, store both.
    pub fn cloud_vertices(&self, viewport: Option<Viewport>) -> VertexBuffer {
        let u = CloudVertexUniforms {
            view: self.camera.view,
            proj: self.camera.proj,
            normal_matrix: Mat3::from_mat4(self.camera.view),
        };
        let clouds = &self.clouds;
        let (stored, derived) = match self.cloud_model {
            CloudModel::Phong => (
                CloudVaryings::NORMAL,
                crate::shaders::cloud::derived_varyings(u.proj),
            ),
            CloudModel::Report => (CloudVaryings::COUNT, Derived::default()),
        };
        // A sphere per row: with faces, a sphere's vertices are the ones its kept triangles
        // use, found walking its bits.
        let lens = clouds.sphere_vertex_counts();
        let shade = |_: &mut (), s: usize, out: RowOut<'_>| {
            for (k, (p, nrm)) in clouds.sphere_vertices(s).enumerate() {
                let (clip, v) = cloud_vertex(&u, p, nrm);
                v.write(&mut out.var[k * stored..(k + 1) * stored]);
                out.pos[k] = clip;
            }
            if let Some(vp) = out.viewport {
                vp.project(out.pos, out.code);
            }
        };
        pipeline::vertex::run_rows(&lens, stored, viewport, || (), shade, &Probe::off())
            .with_derived(derived)
    }
}

/// The fragment-stage uniforms of a scene.
#[derive(Clone)]
pub struct Shading {
    pub ocean: OceanFragmentUniforms,
    pub clouds: CloudFragmentUniforms,
    pub clouds_report: CloudReportUniforms,
    pub cloud_model: CloudModel,
    pub bolt: BoltShader,
    pub background: BackgroundUniforms,
}

impl Shading {
    pub fn new(scene: &Scene, camera: &Camera) -> Self {
        Shading {
            ocean: OceanFragmentUniforms::new(scene, camera.view),
            clouds: CloudFragmentUniforms::new(scene, camera.view),
            clouds_report: CloudReportUniforms::new(scene, camera.view),
            cloud_model: scene.clouds.model,
            bolt: BoltShader {
                color: Flash::new(scene, camera.view).map_or(Vec3::ZERO, |f| f.color * 2.0),
            },
            background: BackgroundUniforms::new(&scene.background, scene.frame.height),
        }
    }

    /// The frame's draws in submission order: the ocean, the bolt (if any), the clouds.
    pub fn draws<'a>(
        &'a self,
        geometry: &'a Geometry,
        ocean: &'a VertexBuffer,
        bolt: &'a VertexBuffer,
        clouds: &'a VertexBuffer,
    ) -> Vec<Draw<'a>> {
        let mut draws = vec![
            Draw {
                vertices: ocean,
                indices: &geometry.grid,
                shader: &self.ocean,
                blend: pipeline::Blend::Opaque,
                cull: pipeline::Cull::None,
            },
            match self.cloud_model {
                CloudModel::Phong => Draw {
                    vertices: clouds,
                    indices: &geometry.clouds,
                    shader: &self.clouds,
                    blend: pipeline::Blend::Opaque,
                    cull: pipeline::Cull::Back,
                },
                CloudModel::Report => Draw {
                    vertices: clouds,
                    indices: &geometry.clouds,
                    shader: &self.clouds_report,
                    blend: pipeline::Blend::Over,
                    cull: pipeline::Cull::Back,
                },
            },
        ];
        if !geometry.bolt.1.is_empty() {
            draws.insert(
                1,
                Draw {
                    vertices: bolt,
                    indices: &geometry.bolt.1,
                    shader: &self.bolt,
                    blend: pipeline::Blend::Opaque,
                    cull: pipeline::Cull::None,
                },
            );
        }
        draws
    }
}

/// Renders `scene` on the current rayon pool.
pub fn render(scene: &Scene, view: View) -> Result<Rendered, Error> {
    render_with(scene, view, Culling::On)
}

/// [`render`] with culling chosen explicitly.
pub fn render_with(scene: &Scene, view: View, culling: Culling) -> Result<Rendered, Error> {
    render_probed(scene, view, culling, &Probe::off())
}

/// [`render_with`] under a profiler's probe (which collects pixel maps for the heat-map
/// views whatever it was asked). The probe's maps are those of the displayed frame.
pub fn render_probed(
    scene: &Scene,
    view: View,
    culling: Culling,
    probe: &Probe,
) -> Result<Rendered, Error> {
    scene.validate()?;
    let own;
    let probe = if view.heat().is_some() && !probe.pixels {
        own = Probe::new(probe.trace, true);
        &own
    } else {
        probe
    };
    let k = scene.frame.supersample;
    let mut r = if k == 1 {
        render_frame(scene, view, culling, 1.0, probe)?
    } else {
        // Supersampled: k times the size (same aspect, so the same camera), derivatives
        // scaled back to a displayed pixel, then a k x k box filter.
        let mut big = scene.clone();
        big.frame.width *= k;
        big.frame.height *= k;
        big.frame.supersample = 1;
        let mut r = render_frame(&big, view, culling, k as f32, probe)?;
        r.image = timed(&mut r.stats.times, "downsample", || {
            if let Some(m) = probe.take_maps() {
                probe.set_maps(m.downsample(k));
            }
            downsample(&r.image, k)
        });
        r
    };
    if let Some(kind) = view.heat() {
        let maps = probe.take_maps().expect("the probe collected pixel maps");
        r.image = timed(&mut r.stats.times, "heat map", || {
            heatmap(kind, &maps, &r.image)
        });
        probe.set_maps(maps);
    }
    Ok(r)
}

/// The `k x k` box filter of an image whose sides are multiples of `k` (means rounded to
/// nearest).
pub fn downsample(img: &Image, k: u32) -> Image {
    let (w, h) = (img.width / k, img.height / k);
    let mut data = vec![0u8; w as usize * h as usize * 3];
    let n = k * k;
    data.par_chunks_mut(w as usize * 3)
        .enumerate()
        .for_each(|(y, row)| {
            for (x, px) in row.chunks_exact_mut(3).enumerate() {
                let mut sum = [0u32; 3];
                for j in 0..k {
                    for i in 0..k {
                        let p = img.pixel(x as u32 * k + i, y as u32 * k + j);
                        for c in 0..3 {
                            sum[c] += p[c] as u32;
                        }
                    }
                }
                px.copy_from_slice(&pipeline::resolve::resolve_box(sum, n));
            }
        });
    Image {
        width: w,
        height: h,
        data,
    }
}

/// A frame up to rasterization: geometry, vertex buffers (in window form unless for the
/// wireframe) and the fragment-stage uniforms, with the stages' times and counts so far.
pub struct Prepared {
    pub geometry: Geometry,
    pub ocean: VertexBuffer,
    pub clouds: VertexBuffer,
    pub bolt: VertexBuffer,
    pub shading: Shading,
    pub target: pipeline::Target,
    pub counters: Counters,
    pub times: StageTimes,
}

impl Prepared {
    /// Stages "geometry", "vertex:ocean" and "vertex:clouds" of `scene` at its own size,
    /// the vertex stages projecting into the viewport as they go if `viewport`.
    pub fn new(
        scene: &Scene,
        culling: Culling,
        derivative_scale: f32,
        viewport: bool,
        probe: &Probe,
    ) -> Self {
        let (width, height) = (scene.frame.width, scene.frame.height);
        let mut times = StageTimes::default();
        let vp = viewport.then_some(Viewport { width, height });
        let geo = timed(&mut times, "geometry", || {
            Geometry::build_with(scene, culling)
        });
        let ocean = timed(&mut times, "vertex:ocean", || {
            geo.ocean_vertices_probed(scene, vp, probe)
        });
        let (clouds, bolt) = timed(&mut times, "vertex:clouds", || {
            (geo.cloud_vertices(vp), geo.bolt_vertices(vp))
        });
        let mut counters = Counters::default();
        let stored = geo.grid.stored_count();
        let kept = geo.grid.kept_vertex_count();
        counters.vertices_culled =
            (kept - stored + geo.clouds.scene_vertex_count() - clouds.len()) as u64;
        counters.vertices_left_out = (geo.grid.vertex_count() - kept) as u64;
        counters.triangles_enclosed = geo.clouds.faces.as_ref().map_or(0, |f| f.enclosed) as u64;
        counters.vertices_shaded = (stored + clouds.len() + bolt.len()) as u64;
        let shading = Shading::new(scene, &geo.camera);
        Prepared {
            geometry: geo,
            ocean,
            clouds,
            bolt,
            shading,
            target: pipeline::Target {
                width,
                height,
                samples: scene.frame.samples,
                derivative_scale,
            },
            counters,
            times,
        }
    }

    /// The frame's draws with the fragment stage of `shading` (the profiler passes copies
    /// with terms switched off).
    pub fn draws<'a>(&'a self, shading: &'a Shading) -> Vec<Draw<'a>> {
        shading.draws(&self.geometry, &self.ocean, &self.bolt, &self.clouds)
    }

    /// The background colour of pixel `(x, y)`.
    pub fn background(&self, _x: u32, y: u32) -> Vec3 {
        background(&self.shading.background, y)
    }

    /// Scene vertex and triangle totals (before culling).
    fn sizes(&self) -> (u64, u64) {
        let (grid, clouds) = (&self.geometry.grid, &self.geometry.clouds);
        (
            (grid.vertex_count() + clouds.scene_vertex_count()) as u64,
            (grid.triangle_count() + clouds.scene_triangle_count()) as u64,
        )
    }
}

/// One frame at the scene's own size; `derivative_scale` as [`pipeline::Target`].
fn render_frame(
    scene: &Scene,
    view: View,
    culling: Culling,
    derivative_scale: f32,
    probe: &Probe,
) -> Result<Rendered, Error> {
    let wire = view == View::Wireframe;
    let culling = match culling {
        // The wireframe draws every triangle of the visible spheres.
        Culling::On if wire => Culling::Outside,
        c => c,
    };
    let mut p = Prepared::new(scene, culling, derivative_scale, !wire, probe);
    let (vertices, triangles) = p.sizes();
    let ocean_vertices_shaded = p.geometry.grid.stored_count() as u64;
    let (mut counters, mut times) = (p.counters, std::mem::take(&mut p.times));
    let image = if wire {
        timed(&mut times, "wireframe", || wireframe_view(&p))
    } else {
        let (r, opaque) = {
            let draws = p.draws(&p.shading);
            let r = pipeline::raster_frame(&draws, p.target, &mut counters, &mut times, probe);
            (r, pipeline::all_opaque(&draws))
        };
        // The outcodes' memory back before shading takes the colours' (peak RSS).
        if opaque {
            for vb in [&mut p.ocean, &mut p.clouds, &mut p.bolt] {
                vb.release_codes();
            }
            crate::alloc::trim();
        }
        let draws = p.draws(&p.shading);
        let bgf = |x: u32, y: u32| p.background(x, y);
        pipeline::finish_frame(&draws, r, &bgf, p.target, &mut counters, &mut times, probe)
    };
    Ok(Rendered {
        image,
        stats: FrameStats {
            vertices,
            triangles,
            ocean_vertices_shaded,
            counters,
            times,
        },
    })
}

/// The wireframe of a frame prepared without the viewport transform.
fn wireframe_view(p: &Prepared) -> Image {
    let (grid, clouds, n) = (&p.geometry.grid, &p.geometry.clouds, p.geometry.grid.n);
    let ocean_edges = |f: &mut dyn FnMut(u32, u32)| {
        let at = |x, z| grid.index(x, z);
        for z in 0..grid.rows.len() as u32 {
            for x in 0..n {
                if x + 1 < n {
                    f(at(x, z), at(x + 1, z));
                }
                if z + 1 < grid.rows.len() as u32 {
                    f(at(x, z), at(x, z + 1));
                    if x + 1 < n {
                        f(at(x + 1, z), at(x, z + 1));
                    }
                }
            }
        }
    };
    let cloud_edges = |f: &mut dyn FnMut(u32, u32)| {
        for t in 0..clouds.triangle_count() {
            let [a, b, c] = clouds.triangle(t);
            f(a, b);
            f(b, c);
            f(c, a);
        }
    };
    wireframe(
        p.target.width,
        p.target.height,
        &|y| background(&p.shading.background, y),
        &[
            WireLayer {
                clip: &p.ocean.pos,
                edges: &ocean_edges,
                color: [100, 150, 200],
            },
            WireLayer {
                clip: &p.clouds.pos,
                edges: &cloud_edges,
                color: [255, 255, 255],
            },
        ],
    )
}

/// The ocean's vertex stage: each stored row span in groups of [`F8`] lanes (the last
/// group repeats its final vertex in the spare lanes), then the NaN sentinel.
fn ocean_vertex_stage(
    u: &OceanVertexUniforms,
    grid: &OceanGrid,
    viewport: Option<Viewport>,
    probe: &Probe,
) -> VertexBuffer {
    let mut lens: Vec<usize> = grid.spans.iter().map(|s| s.len()).collect();
    lens.push(1);
    pipeline::vertex::run_rows(
        &lens,
        OceanVaryings::STORED,
        viewport,
        Default::default,
        |(rows, heights): &mut (RowNoise, Vec<f32>), z, out| {
            // Stage 1 of the row, then ocean.vert over it: the heights stay in this
            // worker's cache instead of a frame-sized buffer.
            if let Some(span) = grid.spans.get(z) {
                heights.resize(span.len(), 0.0);
                grid.row_heights(z, heights);
            }
            vertex_row(u, grid, rows, heights, z, out)
        },
        probe,
    )
    .with_derived(derived_varyings(u.view, u.proj))
}

crate::lane::simd_kernel_avx512! {
    /// The ocean vertex shader over stored row `z` of the grid (`z` past the last row: the
    /// sentinel) with its stage-1 `heights`, eight vertices at a time, projected in lanes too
    /// where `out` has a viewport.
    fn vertex_row(
        u: &OceanVertexUniforms,
        grid: &OceanGrid,
        rows: &mut RowNoise,
        heights: &[f32],
        z: usize,
        out: RowOut<'_>,
    ) => vertex_row_lanes
}

#[inline(always)]
fn vertex_row_lanes<L: Lane>(
    u: &OceanVertexUniforms,
    grid: &OceanGrid,
    rows: &mut RowNoise,
    heights: &[f32],
    z: usize,
    out: RowOut<'_>,
) {
    let Some(span) = grid.spans.get(z) else {
        // The sentinel.
        out.pos.fill(Vec4::NAN);
        if let Some(vp) = out.viewport {
            vp.project(out.pos, out.code);
        }
        return;
    };
    let stride = OceanVaryings::STORED;
    let n = out.pos.len();
    let coords = grid.row_coords(*span);
    for k0 in (0..n).step_by(L::LANES) {
        let count = L::LANES.min(n - k0);
        let xs = load_clamped::<L>(&coords[..n], k0);
        let ys = load_clamped::<L>(&heights[..n], k0);
        let (c, v) = ocean_vertex_lanes(u, rows, xs, ys, grid.row_coord(z));
        let (c, code) = match out.viewport {
            Some(vp) => {
                let (p, code) = vp.project_lanes(c);
                // Whole numbers 0..=128, converted in lanes: a float-to-u8 cast per lane
                // saturates and tests for NaN.
                (p, Some(code.to_i32_array()))
            }
            None => (c, None),
        };
        let (c, v) = (c.map(L::to_array), v.map(L::to_array));
        // Positions and varyings in one loop over the group's slices, taken once: indexing
        // each store into the whole buffers cost a bounds test per value, and
        // `vertex::store_positions` plus a loop of its own for the varyings took 8 M more
        // instructions a frame.
        let pos = &mut out.pos[k0..k0 + count];
        let var = &mut out.var[k0 * stride..(k0 + count) * stride];
        for (j, (p, vars)) in pos.iter_mut().zip(var.chunks_exact_mut(stride)).enumerate() {
            *p = Vec4::new(
                c[0].as_ref()[j],
                c[1].as_ref()[j],
                c[2].as_ref()[j],
                c[3].as_ref()[j],
            );
            // The rest of the varyings follow from the position (`derived_varyings`).
            for (d, comp) in vars.iter_mut().zip(&v) {
                *d = comp.as_ref()[j];
            }
        }
        if let Some(code) = &code {
            store_codes::<L>(code, &mut out.code[k0..k0 + count]);
        }
    }
}

/// Runs `f` on a rayon pool of `threads` workers (`None`: rayon's default).
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, Error> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(Error::Invalid("--threads must be at least 1, got 0".into())),
        Some(n) if n > 1024 => Err(Error::Invalid(format!(
            "--threads must be in 1..=1024, got {n}"
        ))),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| Error::Invalid(format!("cannot start {n} threads: {e}"))),
    }
}
