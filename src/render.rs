//! One frame from a scene: geometry, vertex stage, then the pipeline (or the wireframe view).
//! This is the only module that knows both the scene's contents and the pipeline.

use crate::geometry::{BlockMask, Camera, CloudMesh, OceanGrid};
use crate::lane::{Lane, F8};
use crate::output::{wireframe, WireLayer};
use crate::pipeline::VertexBuffer;
use crate::pipeline::{self, timed, Counters, Draw, StageTimes};
use crate::scene::Scene;
use crate::shaders::background::{background, BackgroundUniforms};
use crate::shaders::cloud::{
    cloud_vertex, CloudFragmentUniforms, CloudVaryings, CloudVertexUniforms,
};
use crate::shaders::ocean_fragment::OceanFragmentUniforms;
use crate::shaders::ocean_vertex::{
    ocean_vertex_lanes, OceanVaryings, OceanVertexUniforms, RowNoise,
};
use crate::{Error, Image};
use glam::{Mat3, Vec4};

/// What to draw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum View {
    /// The shaded frame.
    #[default]
    Shaded,
    /// Triangle edges over the background (the report's Enable_WF fallback).
    Wireframe,
}

/// Sizes and measurements of one rendered frame.
#[derive(Clone, Debug, Default)]
pub struct FrameStats {
    pub vertices: u64,
    pub triangles: u64,
    pub counters: Counters,
    pub times: StageTimes,
}

/// A rendered frame and how it went.
pub struct Rendered {
    pub image: Image,
    pub stats: FrameStats,
}

/// The scene's geometry, ready for the vertex stage (the "geometry" stage's output).
pub struct Geometry {
    pub camera: Camera,
    pub mask: BlockMask,
    pub grid: OceanGrid,
    pub clouds: CloudMesh,
}

impl Geometry {
    /// Culling blocks, stage 1 on the vertices they keep, and the cloud spheres.
    pub fn build(scene: &Scene) -> Self {
        let camera = Camera::new(scene);
        let mask = BlockMask::new(scene, &camera);
        let n = scene.ocean.n;
        let (grid, clouds) = rayon::join(
            || OceanGrid::build_where(scene, |x, z| mask.vertex_needed(x, z, n)),
            || CloudMesh::build(&scene.clouds),
        );
        Geometry {
            camera,
            mask,
            grid,
            clouds,
        }
    }

    /// The ocean's vertex stage.
    pub fn ocean_vertices(&self, scene: &Scene) -> VertexBuffer {
        let (lo, hi) = self.grid.extent();
        let u = OceanVertexUniforms::new(scene, self.camera.view, self.camera.proj, lo, hi);
        ocean_vertex_stage(&u, &self.grid, &self.mask)
    }

    /// The clouds' vertex stage.
    pub fn cloud_vertices(&self) -> VertexBuffer {
        let u = CloudVertexUniforms {
            view: self.camera.view,
            proj: self.camera.proj,
            normal_matrix: Mat3::from_mat4(self.camera.view),
        };
        let clouds = &self.clouds;
        pipeline::vertex::run(clouds.vertex_count(), CloudVaryings::COUNT, |i, out| {
            let (p, nrm) = clouds.vertex(i);
            let (clip, v) = cloud_vertex(&u, p, nrm);
            v.write(out);
            Some(clip)
        })
    }
}

/// The fragment-stage uniforms of a scene.
pub struct Shading {
    pub ocean: OceanFragmentUniforms,
    pub clouds: CloudFragmentUniforms,
    pub background: BackgroundUniforms,
}

impl Shading {
    pub fn new(scene: &Scene, camera: &Camera) -> Self {
        Shading {
            ocean: OceanFragmentUniforms::new(scene, camera.view),
            clouds: CloudFragmentUniforms::new(scene, camera.view),
            background: BackgroundUniforms::new(&scene.background, scene.frame.height),
        }
    }

    /// The frame's draws in submission order: the ocean, then the clouds.
    pub fn draws<'a>(
        &'a self,
        geometry: &'a Geometry,
        ocean: &'a VertexBuffer,
        clouds: &'a VertexBuffer,
    ) -> [Draw<'a>; 2] {
        [
            Draw {
                vertices: ocean,
                indices: &geometry.grid,
                shader: &self.ocean,
            },
            Draw {
                vertices: clouds,
                indices: &geometry.clouds,
                shader: &self.clouds,
            },
        ]
    }
}

/// Renders `scene` on the current rayon pool.
pub fn render(scene: &Scene, view: View) -> Result<Rendered, Error> {
    scene.validate()?;
    let (width, height) = (scene.frame.width, scene.frame.height);
    let mut times = StageTimes::default();
    let geo = timed(&mut times, "geometry", || Geometry::build(scene));
    let ocean_vb = timed(&mut times, "vertex:ocean", || geo.ocean_vertices(scene));
    let cloud_vb = timed(&mut times, "vertex:clouds", || geo.cloud_vertices());
    let mut counters = Counters::default();
    let culled = ocean_vb.culled() as u64;
    counters.vertices_culled = culled;
    counters.vertices_shaded = (ocean_vb.len() + cloud_vb.len()) as u64 - culled;

    let shading = Shading::new(scene, &geo.camera);
    let bg = shading.background;
    let (grid, clouds, n) = (&geo.grid, &geo.clouds, geo.grid.n);
    let image = match view {
        View::Shaded => {
            let draws = shading.draws(&geo, &ocean_vb, &cloud_vb);
            let bgf = |_x: u32, y: u32| background(&bg, y);
            pipeline::draw_frame(&draws, &bgf, width, height, &mut counters, &mut times)
        }
        View::Wireframe => timed(&mut times, "wireframe", || {
            let ocean_edges = |f: &mut dyn FnMut(u32, u32)| {
                for z in 0..n {
                    for x in 0..n {
                        let i = z * n + x;
                        if x + 1 < n {
                            f(i, i + 1);
                        }
                        if z + 1 < n {
                            f(i, i + n);
                            if x + 1 < n {
                                f(i + 1, i + n);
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
                width,
                height,
                &|y| background(&bg, y),
                &[
                    WireLayer {
                        clip: &ocean_vb.clip,
                        edges: &ocean_edges,
                        color: [100, 150, 200],
                    },
                    WireLayer {
                        clip: &cloud_vb.clip,
                        edges: &cloud_edges,
                        color: [255, 255, 255],
                    },
                ],
            )
        }),
    };
    Ok(Rendered {
        image,
        stats: FrameStats {
            vertices: (grid.vertex_count() + clouds.vertex_count()) as u64,
            triangles: (grid.triangle_count() + clouds.triangle_count()) as u64,
            counters,
            times,
        },
    })
}

/// The ocean's vertex stage: each grid row in groups of [`F8`] lanes (the row's last group
/// repeats its final vertex in the spare lanes); vertices that culling does not need are
/// left NaN.
fn ocean_vertex_stage(u: &OceanVertexUniforms, grid: &OceanGrid, mask: &BlockMask) -> VertexBuffer {
    let n = grid.n;
    let lanes = F8::LANES as u32;
    pipeline::vertex::run_blocks(
        grid.vertex_count(),
        n as usize,
        OceanVaryings::COUNT,
        RowNoise::default,
        |rows, start, clip, var| {
            let z = (start / n as usize) as u32;
            let stride = OceanVaryings::COUNT;
            for x0 in (0..n).step_by(lanes as usize) {
                let count = lanes.min(n - x0);
                let needed: [bool; 8] = std::array::from_fn(|k| {
                    (k as u32) < count && mask.vertex_needed(x0 + k as u32, z, n)
                });
                if !needed.iter().any(|&b| b) {
                    clip[x0 as usize..(x0 + count) as usize].fill(Vec4::NAN);
                    continue;
                }
                let col = |k: usize| (x0 + k as u32).min(n - 1);
                let xs = F8::new(std::array::from_fn(|k| grid.coord(col(k))));
                let ys = F8::new(std::array::from_fn(|k| {
                    grid.heights[(z * n + col(k)) as usize]
                }));
                let (c, v) = ocean_vertex_lanes(u, rows, xs, ys, grid.coord(z));
                let (c, v) = (c.map(F8::to_array), v.map(F8::to_array));
                for k in 0..count as usize {
                    let i = x0 as usize + k;
                    if !needed[k] {
                        clip[i] = Vec4::NAN;
                        continue;
                    }
                    clip[i] = Vec4::new(c[0][k], c[1][k], c[2][k], c[3][k]);
                    for (j, comp) in v.iter().enumerate() {
                        var[i * stride + j] = comp[k];
                    }
                }
            }
        },
    )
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
