//! The camera: glm::lookAt and glm::perspective (OpenGL clip conventions), and the frustum
//! planes used to cull geometry conservatively before the vertex stage.

use crate::scene::Scene;
use glam::{Mat4, Vec3, Vec4};

#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub view: Mat4,
    pub proj: Mat4,
    pub eye: Vec3,
    /// Frustum planes `(a, b, c, d)` with `a x + b y + c z + d >= 0` inside (world space).
    pub planes: [Vec4; 6],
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
        Camera {
            view,
            proj,
            eye,
            planes,
        }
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
