//! One frame from a scene: geometry, vertex stage, then the pipeline (or the wireframe view).
//! This is the only module that knows both the scene's contents and the pipeline.

use crate::geometry::{BlockMask, Camera, CloudMesh, OceanGrid};
use crate::output::{wireframe, WireLayer};
use crate::pipeline::{self, timed, Counters, Draw, StageTimes};
use crate::scene::Scene;
use crate::shaders::background::{background, BackgroundUniforms};
use crate::shaders::cloud::{
    cloud_vertex, CloudFragmentUniforms, CloudVaryings, CloudVertexUniforms,
};
use crate::shaders::ocean_fragment::OceanFragmentUniforms;
use crate::shaders::ocean_vertex::{ocean_vertex, OceanVaryings, OceanVertexUniforms, RowNoise};
use crate::{Error, Image};
use glam::Mat3;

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

/// Renders `scene` on the current rayon pool.
pub fn render(scene: &Scene, view: View) -> Result<Rendered, Error> {
    scene.validate()?;
    let (width, height) = (scene.frame.width, scene.frame.height);
    let mut times = StageTimes::default();
    let camera = Camera::new(scene);
    let mask = BlockMask::new(scene, &camera);
    let n = scene.ocean.n;
    let (grid, clouds) = timed(&mut times, "geometry", || {
        rayon::join(
            || OceanGrid::build_where(scene, |x, z| mask.vertex_needed(x, z, n)),
            || CloudMesh::build(&scene.clouds),
        )
    });

    let (lo, hi) = grid.extent();
    let ocean_u = OceanVertexUniforms::new(scene, camera.view, camera.proj, lo, hi);
    let ocean_vb = timed(&mut times, "vertex:ocean", || {
        pipeline::vertex::run_with(
            grid.vertex_count(),
            OceanVaryings::COUNT,
            RowNoise::default,
            |rows, i, out| {
                let (x, z) = (i as u32 % n, i as u32 / n);
                if !mask.vertex_needed(x, z, n) {
                    return None;
                }
                let (clip, v) = ocean_vertex(&ocean_u, rows, grid.position(x, z));
                v.write(out);
                Some(clip)
            },
        )
    });
    let cloud_u = CloudVertexUniforms {
        view: camera.view,
        proj: camera.proj,
        normal_matrix: Mat3::from_mat4(camera.view),
    };
    let cloud_vb = timed(&mut times, "vertex:clouds", || {
        pipeline::vertex::run(clouds.vertex_count(), CloudVaryings::COUNT, |i, out| {
            let (p, nrm) = clouds.vertex(i);
            let (clip, v) = cloud_vertex(&cloud_u, p, nrm);
            v.write(out);
            Some(clip)
        })
    });
    let mut counters = Counters::default();
    let culled = ocean_vb.culled() as u64;
    counters.vertices_culled = culled;
    counters.vertices_shaded = (ocean_vb.len() + cloud_vb.len()) as u64 - culled;

    let bg = BackgroundUniforms::new(&scene.background, height);
    let image = match view {
        View::Shaded => {
            let ocean_f = OceanFragmentUniforms::new(scene, camera.view);
            let cloud_f = CloudFragmentUniforms::new(scene, camera.view);
            let draws = [
                Draw {
                    vertices: &ocean_vb,
                    indices: &grid,
                    shader: &ocean_f,
                },
                Draw {
                    vertices: &cloud_vb,
                    indices: &clouds,
                    shader: &cloud_f,
                },
            ];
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
