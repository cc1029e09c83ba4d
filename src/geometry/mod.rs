//! Geometry: what the vertex stage consumes. The camera, the ocean grid with its culling
//! blocks and stage 1 (heights computed row by row where they are read), and the cloud
//! spheres; all built from a [`Scene`](crate::Scene).

pub mod blocks;
pub mod camera;
pub mod clouds;
pub mod lightning;
pub mod lod;
pub mod ocean;
pub(crate) mod rng;

pub use blocks::BlockMask;
pub use camera::Camera;
pub use clouds::{layout, Cloud, CloudFaces, CloudMesh, Sphere, UvSphere};
pub use lod::lod_rows;
pub use ocean::{displacement_bounds, grid_coord, OceanGrid, Stage1};
pub use rng::Rng;

impl crate::pipeline::Indices for OceanGrid {
    fn triangle_count(&self) -> usize {
        OceanGrid::triangle_count(self)
    }
    fn triangle(&self, t: usize) -> [u32; 3] {
        OceanGrid::triangle(self, t)
    }
    fn fill(&self, start: usize, out: &mut [[u32; 3]]) {
        OceanGrid::fill_triangles(self, start, out)
    }
    fn live_runs(&self, start: usize, end: usize, each: &mut dyn FnMut(usize, usize)) {
        OceanGrid::live_runs(self, start, end, each)
    }
}

impl crate::pipeline::Indices for CloudMesh {
    fn triangle_count(&self) -> usize {
        CloudMesh::triangle_count(self)
    }
    fn triangle(&self, t: usize) -> [u32; 3] {
        CloudMesh::triangle(self, t)
    }
    fn fill(&self, start: usize, out: &mut [[u32; 3]]) {
        CloudMesh::fill_triangles(self, start, out)
    }
    fn live_runs(&self, start: usize, end: usize, each: &mut dyn FnMut(usize, usize)) {
        match &self.faces {
            Some(f) => f.kept_runs(start, end, each),
            None if start < end => each(start, end),
            None => {}
        }
    }
}
