//! The camera: glm::lookAt and glm::perspective (OpenGL clip conventions), and the frustum
//! planes used to cull geometry conservatively before the vertex stage.

use crate::scene::Scene;
use glam::{Mat4, Vec3, Vec4};

/// Window-depth units (`2^-24`, the spacing of floats just below 1) that
/// [`Camera::depth_separation`] keeps between two points: far more than the rounding of a
/// vertex's window depth and of the interpolation between vertices.
pub const DEPTH_ORDER_ULPS: u32 = 16;

#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub view: Mat4,
    pub proj: Mat4,
    pub eye: Vec3,
    /// Frustum planes `(a, b, c, d)` with `a x + b y + c z + d >= 0` inside (world space).
    pub planes: [Vec4; 6],
    /// Near and far plane distances.
    pub near: f32,
    pub far: f32,
    /// Cosine of the widest angle between a ray through the viewport and the view axis (a
    /// corner ray's).
    pub corner_cos: f32,
}

impl Camera {
    pub fn new(scene: &Scene) -> Self {
        let c = &scene.camera;
        let eye = Vec3::from(c.eye);
        let view = Mat4::look_at_rh(eye, Vec3::from(c.target), Vec3::from(c.up));
        let aspect = scene.frame.width as f32 / scene.frame.height as f32;
        let proj = Mat4::perspective_rh_gl(c.fov_y.to_radians(), aspect, c.near, c.far);
        let m = proj * view;
        let (r0, r1, r2, r3) = (m.row(0), m.row(1), m.row(2), m.row(3));
        // Gribb-Hartmann: left, right, bottom, top, near, far.
        let planes = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r3 + r2, r3 - r2];
        let ty = (c.fov_y.to_radians() * 0.5).tan();
        let corner_tan_sq = ty * ty * (1.0 + aspect * aspect);
        Camera {
            view,
            proj,
            eye,
            planes,
            near: c.near,
            far: c.far,
            corner_cos: 1.0 / (1.0 + corner_tan_sq).sqrt(),
        }
    }

    /// Distance of `p` in front of the eye along the view axis (view-space `-z`).
    pub fn view_depth(&self, p: Vec3) -> f32 {
        -self.view.transform_point3(p).z
    }

    /// A distance that orders depths surely: two points on one ray through the viewport,
    /// at least this far apart and both no deeper than `depth` (view-axis distance), have
    /// window depths [`DEPTH_ORDER_ULPS`] units of `2^-24` or more apart, so however a
    /// rasterizer rounds them (a few units each: the clip z, the divide, the plane) the
    /// nearer one wins the depth test.
    ///
    /// Window depth is `f/(f-n) - f n / ((f-n) d)` at view-axis distance `d`, so a view-axis
    /// gap `g` at distances up to `depth` separates it by at least `f n g / ((f-n) depth^2)`;
    /// along a ray the view-axis gap is the distance times at least [`Camera::corner_cos`].
    pub fn depth_separation(&self, depth: f32) -> f32 {
        let (n, f) = (self.near as f64, self.far as f64);
        let dz = DEPTH_ORDER_ULPS as f64 * (-24f64).exp2();
        let d = depth as f64;
        // Rounded up well past the f32 rounding of the inputs (the bound is tight at the
        // corner rays).
        (dz * d * d * (f - n) / (f * n * self.corner_cos as f64) * 1.001) as f32
    }

    /// False only when the ball lies wholly outside one frustum plane.
    pub fn may_see_sphere(&self, center: Vec3, radius: f32) -> bool {
        self.planes.iter().all(|p| {
            let n = p.truncate();
            n.dot(center) + p.w >= -radius * n.length()
        })
    }

    /// False only when the box `[lo, hi]` lies wholly outside one frustum plane.
    pub fn may_see_box(&self, lo: Vec3, hi: Vec3) -> bool {
        self.planes.iter().all(|p| {
            // The box corner furthest along the plane normal.
            let c = Vec3::new(
                if p.x >= 0.0 { hi.x } else { lo.x },
                if p.y >= 0.0 { hi.y } else { lo.y },
                if p.z >= 0.0 { hi.z } else { lo.z },
            );
            p.x * c.x + p.y * c.y + p.z * c.z + p.w >= 0.0
        })
    }
}
