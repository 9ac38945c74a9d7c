//! The pinhole camera: pixel centres to rays, world points to camera coordinates, and the exact
//! ray–sphere hit.

use super::math::{self, Vec3};

/// A perspective camera with its orthonormal frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Where it looks from.
    pub eye: Vec3,
    /// Unit view direction (toward the target).
    pub forward: Vec3,
    /// Unit image-right direction.
    pub right: Vec3,
    /// Unit image-up direction, orthogonal to the other two.
    pub up: Vec3,
    /// tan(fov_y / 2) · width / height: the half-width of the image at distance 1.
    pub tan_x: f64,
    /// tan(fov_y / 2): the half-height of the image at distance 1.
    pub tan_y: f64,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Nearest camera depth drawn (triangles are clipped there).
    pub near: f64,
}

impl Camera {
    /// A camera looking from `eye` toward `target`; `None` when the view direction is zero or
    /// `up` is parallel to it (no image-up direction).
    pub fn new(
        eye: Vec3,
        target: Vec3,
        up: Vec3,
        fov_y: f64,
        width: usize,
        height: usize,
    ) -> Option<Camera> {
        let view = math::sub(target, eye);
        let forward = math::normalize(view)?;
        let right = math::normalize(math::cross(forward, up))?;
        let up = math::cross(right, forward);
        let tan_y = (fov_y.to_radians() / 2.0).tan();
        Some(Camera {
            eye,
            forward,
            right,
            up,
            tan_x: tan_y * width as f64 / height as f64,
            tan_y,
            width,
            height,
            near: 1e-3 * math::length(view),
        })
    }

    /// Normalised device coordinates of pixel (x, y)'s centre.
    pub fn ndc(&self, x: usize, y: usize) -> (f64, f64) {
        (
            2.0 * (x as f64 + 0.5) / self.width as f64 - 1.0,
            1.0 - 2.0 * (y as f64 + 0.5) / self.height as f64,
        )
    }

    /// The unit direction of the ray through pixel (x, y)'s centre.
    pub fn ray(&self, x: usize, y: usize) -> Vec3 {
        let (u, v) = self.ndc(x, y);
        let d = math::add(
            self.forward,
            math::add(
                math::scale(self.right, u * self.tan_x),
                math::scale(self.up, v * self.tan_y),
            ),
        );
        math::normalize(d).expect("forward is a unit vector orthogonal to the others")
    }

    /// Camera coordinates (right, up, depth) of a world point.
    pub fn to_camera(&self, p: Vec3) -> Vec3 {
        let d = math::sub(p, self.eye);
        [
            math::dot(d, self.right),
            math::dot(d, self.up),
            math::dot(d, self.forward),
        ]
    }

    /// Screen coordinates in pixels (x from the left, y from the top) of a camera-space point
    /// in front of the camera.
    pub fn to_screen(&self, c: Vec3) -> [f64; 2] {
        let u = c[0] / (c[2] * self.tan_x);
        let v = c[1] / (c[2] * self.tan_y);
        [
            (u + 1.0) * self.width as f64 / 2.0,
            (1.0 - v) * self.height as f64 / 2.0,
        ]
    }
}

/// The nearest hit of the ray from the eye along unit `dir` on a sphere, beyond the near
/// distance: its camera depth and the unit normal facing the viewer (an eye inside the sphere
/// sees the inside).
pub fn hit_sphere(cam: &Camera, dir: Vec3, center: Vec3, radius: f64) -> Option<(f64, Vec3)> {
    let oc = math::sub(cam.eye, center);
    let b = math::dot(oc, dir);
    let c = math::dot(oc, oc) - radius * radius;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let cos_forward = math::dot(dir, cam.forward);
    let t = [-b - root, -b + root]
        .into_iter()
        .find(|&t| t * cos_forward > cam.near)?;
    let point = math::add(cam.eye, math::scale(dir, t));
    let mut normal = math::scale(math::sub(point, center), 1.0 / radius);
    if math::dot(normal, dir) > 0.0 {
        normal = math::scale(normal, -1.0);
    }
    Some((t * cos_forward, normal))
}
