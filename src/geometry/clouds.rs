//! Cloud layout (ofApp::setup and build_Cloud) and the UV spheres that make each cloud.
//!
//! Placement draws from [`Rng`] in a fixed order, so a seed gives the same sky everywhere.
//! Each sphere is a correct, watertight UV sphere (the shipped code's wrong index offsets are
//! not reproduced). All spheres share one topology, so indices are implicit:
//! sphere `s`, local triangle `k` uses `topology[k] + s * vertices_per_sphere`.

use super::rng::Rng;
use crate::scene::Clouds;
use glam::Vec3;

/// One sphere of a cloud, in world space (cloud scale already applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
}

/// One cloud: its centre and the spheres that make it.
#[derive(Clone, Debug, PartialEq)]
pub struct Cloud {
    pub center: Vec3,
    pub scale: f32,
    pub spheres: Vec<Sphere>,
}

/// Places `count` clouds as SCENE.md describes.
pub fn layout(c: &Clouds) -> Vec<Cloud> {
    let mut rng = Rng::new(c.seed);
    (0..c.count)
        .map(|_| {
            let center = Vec3::new(
                rng.range(c.center_x),
                rng.range(c.center_y),
                rng.range(c.center_z),
            );
            let scale = rng.range(c.scale);
            let mut spheres = vec![Sphere {
                center,
                radius: rng.range(c.core_radius) * scale,
            }];
            let extra = rng.range(c.spheres) as u32;
            for _ in 0..extra {
                let angle = rng.uniform(0.0, std::f32::consts::TAU);
                let dist = rng.range(c.distance);
                let height = rng.range(c.height);
                let radius = rng.range(c.radius);
                let offset = Vec3::new(angle.cos() * dist, height, angle.sin() * dist);
                spheres.push(Sphere {
                    center: center + offset * scale,
                    radius: radius * scale,
                });
            }
            Cloud {
                center,
                scale,
                spheres,
            }
        })
        .collect()
}

/// A unit UV sphere: `rings` latitude bands and `segments` longitude segments, poles shared.
#[derive(Clone, Debug, PartialEq)]
pub struct UvSphere {
    /// Unit positions, which are also the normals.
    pub points: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl UvSphere {
    pub fn new(rings: u32, segments: u32) -> Self {
        let mut points = vec![Vec3::Y];
        for r in 1..rings {
            let phi = std::f32::consts::PI * r as f32 / rings as f32;
            let (sp, cp) = phi.sin_cos();
            for s in 0..segments {
                let theta = std::f32::consts::TAU * s as f32 / segments as f32;
                let (st, ct) = theta.sin_cos();
                points.push(Vec3::new(sp * ct, cp, sp * st));
            }
        }
        let south = points.len() as u32;
        points.push(Vec3::NEG_Y);
        let ring = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
        let mut triangles = Vec::new();
        for s in 0..segments {
            triangles.push([0, ring(1, s + 1), ring(1, s)]);
        }
        for r in 1..rings - 1 {
            for s in 0..segments {
                let (a, b) = (ring(r, s), ring(r, s + 1));
                let (c, d) = (ring(r + 1, s), ring(r + 1, s + 1));
                triangles.push([a, b, d]);
                triangles.push([a, d, c]);
            }
        }
        for s in 0..segments {
            triangles.push([south, ring(rings - 1, s), ring(rings - 1, s + 1)]);
        }
        UvSphere { points, triangles }
    }
}

/// The cloud spheres a frame draws, in layout order, with the shared sphere topology.
#[derive(Clone, Debug)]
pub struct CloudMesh {
    pub spheres: Vec<Sphere>,
    pub unit: UvSphere,
    /// Spheres dropped because they lie wholly outside the view (their triangles could not
    /// cover a sample, so dropping them changes nothing but the work).
    pub culled: usize,
}

impl CloudMesh {
    /// Every sphere of the layout.
    pub fn build(c: &Clouds) -> Self {
        Self::build_visible(c, |_| true)
    }

    /// The spheres `visible` accepts, in layout order.
    pub fn build_visible(c: &Clouds, visible: impl Fn(&Sphere) -> bool) -> Self {
        Self::from_clouds(c, layout(c), visible)
    }

    /// [`CloudMesh::build_visible`] sorted back to front from `eye`, for blending: clouds by
    /// the distance of their centres, the spheres of each cloud by theirs, farthest first
    /// (ties keep layout order, so the order is the same on every run).
    pub fn build_sorted(c: &Clouds, eye: Vec3, visible: impl Fn(&Sphere) -> bool) -> Self {
        let mut clouds = layout(c);
        let far_first =
            |a: Vec3, b: Vec3| b.distance_squared(eye).total_cmp(&a.distance_squared(eye));
        clouds.sort_by(|a, b| far_first(a.center, b.center));
        for cl in &mut clouds {
            cl.spheres.sort_by(|a, b| far_first(a.center, b.center));
        }
        Self::from_clouds(c, clouds, visible)
    }

    fn from_clouds(c: &Clouds, clouds: Vec<Cloud>, visible: impl Fn(&Sphere) -> bool) -> Self {
        let all: Vec<Sphere> = clouds.into_iter().flat_map(|c| c.spheres).collect();
        let total = all.len();
        let spheres: Vec<Sphere> = all.into_iter().filter(|s| visible(s)).collect();
        CloudMesh {
            culled: total - spheres.len(),
            spheres,
            unit: UvSphere::new(c.rings, c.segments),
        }
    }

    /// Triangles of the whole layout, culled spheres included.
    pub fn scene_triangle_count(&self) -> usize {
        (self.spheres.len() + self.culled) * self.unit.triangles.len()
    }

    /// Vertices of the whole layout, culled spheres included.
    pub fn scene_vertex_count(&self) -> usize {
        (self.spheres.len() + self.culled) * self.unit.points.len()
    }

    pub fn vertex_count(&self) -> usize {
        self.spheres.len() * self.unit.points.len()
    }

    pub fn triangle_count(&self) -> usize {
        self.spheres.len() * self.unit.triangles.len()
    }

    /// World position and normal of vertex `i`.
    #[inline]
    pub fn vertex(&self, i: usize) -> (Vec3, Vec3) {
        let per = self.unit.points.len();
        let s = &self.spheres[i / per];
        let n = self.unit.points[i % per];
        (s.center + n * s.radius, n)
    }

    #[inline]
    pub fn triangle(&self, t: usize) -> [u32; 3] {
        let per_t = self.unit.triangles.len();
        let base = ((t / per_t) * self.unit.points.len()) as u32;
        let k = self.unit.triangles[t % per_t];
        [k[0] + base, k[1] + base, k[2] + base]
    }
}
