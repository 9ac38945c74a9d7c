//! Triangle rasterisation in screen space: edge functions with the top-left rule, both windings,
//! a depth test on camera depth, and perspective-correct interpolation of vertex normals.
//!
//! Screen coordinates are pixels, x from the left and y from the top; pixel (x, y) is sampled at
//! (x + ½, y + ½). Edge functions are evaluated with the edge's endpoints in a canonical order,
//! so that the two triangles sharing an edge compute exactly opposite values there: a pixel
//! centre on a shared edge belongs to exactly one of them (the one for which it is a top or left
//! edge), and no pixel is covered twice or missed between them.

use super::math::{self, Vec3};
use super::{Camera, Scene, Shape};

/// The edge function of a → b at p: positive on the right of a → b in y-down screen space
/// (the inside of a triangle wound clockwise on screen), computed the same way for b → a.
pub fn edge(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let raw =
        |a: [f64; 2], b: [f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    if (a[0], a[1]) <= (b[0], b[1]) {
        raw(a, b)
    } else {
        -raw(b, a)
    }
}

/// Whether a → b is a top edge (horizontal, the triangle below it) or a left edge (going up) of
/// a triangle wound clockwise on screen (positive area by [`edge`]).
pub fn top_left(a: [f64; 2], b: [f64; 2]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    (dy == 0.0 && dx > 0.0) || dy < 0.0
}

/// Whether point p is covered by the screen triangle `t` (either winding) by the top-left
/// rule; a triangle of zero area covers nothing. Returns the edge values (each opposite its
/// vertex) and twice the area when it is.
pub fn covers(t: [[f64; 2]; 3], p: [f64; 2]) -> Option<([f64; 3], f64)> {
    let edges = Edges::of(t)?;
    Some((edges.at(p)?, edges.area))
}

/// A triangle's three edge functions set up once: [`edge`]'s canonical endpoint order and
/// [`top_left`]'s verdict depend on the edge alone, so a pixel costs two products an edge,
/// computed exactly as [`edge`] computes them.
struct Edges {
    /// Each edge's first endpoint in canonical order.
    origin: [[f64; 2]; 3],
    /// Each edge's canonical direction (second endpoint minus first).
    direction: [[f64; 2]; 3],
    /// Whether the canonical order reverses the edge (its value is negated).
    reversed: [bool; 3],
    /// Whether a pixel centre exactly on the edge is in.
    top_left: [bool; 3],
    /// Twice the area, positive.
    area: f64,
    /// Whether the triangle is wound counter-clockwise on screen (the values are given back in
    /// its own vertex order).
    flipped: bool,
}

impl Edges {
    /// The edges of `t`, or `None` for a triangle of zero (or not finite) area.
    fn of(t: [[f64; 2]; 3]) -> Option<Edges> {
        let mut t = t;
        let mut area = edge(t[0], t[1], t[2]);
        let flipped = area < 0.0;
        if flipped {
            t.swap(1, 2);
            area = -area;
        }
        if area == 0.0 || !area.is_finite() {
            return None;
        }
        let mut edges = Edges {
            origin: [[0.0; 2]; 3],
            direction: [[0.0; 2]; 3],
            reversed: [false; 3],
            top_left: [false; 3],
            area,
            flipped,
        };
        for (i, (a, b)) in [(t[1], t[2]), (t[2], t[0]), (t[0], t[1])]
            .into_iter()
            .enumerate()
        {
            let reversed = (a[0], a[1]) > (b[0], b[1]);
            let (o, q) = if reversed { (b, a) } else { (a, b) };
            edges.origin[i] = o;
            edges.direction[i] = [q[0] - o[0], q[1] - o[1]];
            edges.reversed[i] = reversed;
            edges.top_left[i] = top_left(a, b);
        }
        Some(edges)
    }

    /// The edge values at p (each opposite its vertex, in the triangle's own order) when p is
    /// covered.
    fn at(&self, p: [f64; 2]) -> Option<[f64; 3]> {
        let mut w = [0.0; 3];
        for (i, value) in w.iter_mut().enumerate() {
            let (o, d) = (self.origin[i], self.direction[i]);
            let raw = d[0] * (p[1] - o[1]) - d[1] * (p[0] - o[0]);
            let e = if self.reversed[i] { -raw } else { raw };
            if !(e > 0.0 || (e == 0.0 && self.top_left[i])) {
                return None;
            }
            *value = e;
        }
        if self.flipped {
            w.swap(1, 2);
        }
        Some(w)
    }
}

/// A triangle projected for rasterisation.
#[derive(Clone, Debug)]
pub struct Projected {
    screen: [[f64; 2]; 3],
    /// 1 / camera depth of each vertex.
    inv_depth: [f64; 3],
    normals: [Vec3; 3],
    /// The geometric normal, turned toward the viewer's side of the face.
    facing: Vec3,
    /// The object's material.
    pub material: u32,
}

impl Projected {
    /// The rows (first, last) whose pixel centres the triangle may cover, within an image
    /// `height` rows high.
    pub fn rows(&self, height: usize) -> Option<(usize, usize)> {
        self.span(1, height)
    }

    /// The columns (first, last) whose pixel centres the triangle may cover, within an image
    /// `width` columns wide.
    pub fn columns(&self, width: usize) -> Option<(usize, usize)> {
        self.span(0, width)
    }

    /// The pixels (first, last) along screen axis `axis` whose centres lie within the
    /// triangle's extent, within `0..n`.
    fn span(&self, axis: usize, n: usize) -> Option<(usize, usize)> {
        let lo = self
            .screen
            .iter()
            .map(|p| p[axis])
            .fold(f64::INFINITY, f64::min);
        let hi = self
            .screen
            .iter()
            .map(|p| p[axis])
            .fold(f64::NEG_INFINITY, f64::max);
        let first = (lo - 0.5).ceil().max(0.0);
        let last = (hi - 0.5).floor().min(n as f64 - 1.0);
        (first <= last).then_some((first as usize, last as usize))
    }

    /// The number of pixels of a `width` × `height` image in the triangle's bounding box.
    pub fn pixel_bound(&self, width: usize, height: usize) -> usize {
        let len = |span: Option<(usize, usize)>| span.map_or(0, |(a, b)| b + 1 - a);
        len(self.columns(width)) * len(self.rows(height))
    }

    /// Calls `cover(x, y, depth, normal)` for every pixel of `rows` (and `width` columns) the
    /// triangle covers, with the camera depth and the perspective-correct interpolated normal
    /// (flipped to the viewer's side where it points away from it).
    pub fn raster(
        &self,
        rows: std::ops::Range<usize>,
        width: usize,
        cover: &mut dyn FnMut(usize, usize, f64, Vec3),
    ) {
        let (Some((first, last)), Some((top, bottom))) = (self.columns(width), self.rows(rows.end))
        else {
            return;
        };
        let rows = rows.start.max(top)..rows.end.min(bottom + 1);
        let Some(edges) = Edges::of(self.screen) else {
            return;
        };
        let area = edges.area;
        for y in rows {
            for x in first..=last {
                let p = [x as f64 + 0.5, y as f64 + 0.5];
                let Some(w) = edges.at(p) else {
                    continue;
                };
                let q = [0, 1, 2].map(|i| w[i] * self.inv_depth[i]);
                let sum = q[0] + q[1] + q[2];
                if sum <= 0.0 {
                    continue;
                }
                let b = q.map(|v| v / sum);
                let mut n = (0..3).fold([0.0; 3], |n, i| {
                    math::add(n, math::scale(self.normals[i], b[i]))
                });
                if math::dot(n, self.facing) < 0.0 {
                    n = math::scale(n, -1.0);
                }
                // Σ λᵢ/zᵢ with λᵢ = wᵢ/area is 1/z at the pixel.
                cover(x, y, area / sum, n);
            }
        }
    }
}

/// A vertex in camera space with its normal, for clipping.
#[derive(Clone, Copy)]
struct ClipVertex {
    cam: Vec3,
    normal: Vec3,
}

/// Mesh triangles below which a mesh is projected on the calling thread (waking the pool
/// costs more).
const SERIAL_TRIANGLES: usize = 1 << 14;

/// Every mesh triangle of the scene clipped to the near plane and projected, in object and
/// triangle order.
pub fn project_scene(scene: &Scene) -> Vec<Projected> {
    use rayon::prelude::*;
    let cam = &scene.camera;
    let triangles: usize = scene
        .objects
        .iter()
        .map(|o| match &o.shape {
            Shape::Mesh(mesh) => mesh.triangles.len(),
            Shape::Sphere { .. } => 0,
        })
        .sum();
    let mut out = Vec::with_capacity(triangles);
    for object in &scene.objects {
        let Shape::Mesh(mesh) = &object.shape else {
            continue;
        };
        let material = object.material as u32;
        let project = |tri: &[[u32; 2]; 3], out: &mut Vec<Projected>| {
            let world = tri.map(|[p, _]| mesh.positions[p as usize]);
            let normals = tri.map(|[_, n]| mesh.normals[n as usize]);
            project_triangle(cam, world, normals, material, out);
        };
        if mesh.triangles.len() < SERIAL_TRIANGLES {
            for tri in &mesh.triangles {
                project(tri, &mut out);
            }
        } else {
            let parts: Vec<Vec<Projected>> = mesh
                .triangles
                .par_chunks(SERIAL_TRIANGLES / 4)
                .map(|chunk| {
                    let mut part = Vec::with_capacity(chunk.len());
                    for tri in chunk {
                        project(tri, &mut part);
                    }
                    part
                })
                .collect();
            out.extend(parts.into_iter().flatten());
        }
    }
    out
}

/// One world triangle clipped at the near plane (zero, one or two triangles), projected and
/// appended to `out`.
pub fn project_triangle(
    cam: &Camera,
    world: [Vec3; 3],
    normals: [Vec3; 3],
    material: u32,
    out: &mut Vec<Projected>,
) {
    let geometric = math::cross(math::sub(world[1], world[0]), math::sub(world[2], world[0]));
    let facing = if math::dot(geometric, math::sub(cam.eye, world[0])) >= 0.0 {
        geometric
    } else {
        math::scale(geometric, -1.0)
    };
    let verts: [ClipVertex; 3] = std::array::from_fn(|i| ClipVertex {
        cam: cam.to_camera(world[i]),
        normal: normals[i],
    });
    // Sutherland–Hodgman against depth >= near: at most four corners.
    let inside = |v: &ClipVertex| v.cam[2] >= cam.near;
    let mut poly = [verts[0]; 4];
    let mut corners = 0;
    for i in 0..3 {
        let (a, b) = (verts[i], verts[(i + 1) % 3]);
        if inside(&a) {
            poly[corners] = a;
            corners += 1;
        }
        if inside(&a) != inside(&b) {
            let t = (cam.near - a.cam[2]) / (b.cam[2] - a.cam[2]);
            let lerp = |p: Vec3, q: Vec3| math::add(p, math::scale(math::sub(q, p), t));
            let mut cam_point = lerp(a.cam, b.cam);
            cam_point[2] = cam.near;
            poly[corners] = ClipVertex {
                cam: cam_point,
                normal: lerp(a.normal, b.normal),
            };
            corners += 1;
        }
    }
    for k in 1..corners.saturating_sub(1) {
        let corners = [poly[0], poly[k], poly[k + 1]];
        out.push(Projected {
            screen: corners.map(|v| cam.to_screen(v.cam)),
            inv_depth: corners.map(|v| 1.0 / v.cam[2]),
            normals: corners.map(|v| v.normal),
            facing,
            material,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_edges_cover_each_pixel_once() {
        // Two triangles splitting a square along its diagonal, through pixel centres.
        let (a, b, c, d) = ([0.5, 0.5], [8.5, 0.5], [8.5, 8.5], [0.5, 8.5]);
        for y in 0..10 {
            for x in 0..10 {
                let p = [x as f64 + 0.5, y as f64 + 0.5];
                let n = [covers([a, b, c], p), covers([a, c, d], p)]
                    .iter()
                    .filter(|c| c.is_some())
                    .count();
                // The square's top and left edges are in, its bottom and right edges out.
                let inside = (0..8).contains(&x) && (0..8).contains(&y);
                assert_eq!(n, inside as usize, "pixel ({x}, {y})");
            }
        }
    }
}
