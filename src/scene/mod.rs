//! Scenes: the `f64` front end that turns a scene file into the per-pixel vectors a shading
//! pipeline consumes. It knows nothing of netlists: [`crate::render`] binds its pixel stream to a
//! pipeline's ports.
//!
//! A scene is a RON file (`Scene(width: …, camera: …, objects: [Sphere(…), Mesh(…)])`, see
//! `docs/rendering.md`); [`load`] parses and checks it, reading its meshes, and [`front_end`]
//! casts one ray per pixel centre (spheres, exactly, only at the pixels whose rays can reach
//! them) and rasterises the meshes (top-left rule, depth test, perspective-correct normals),
//! bands of rows on rayon's pool when the work is worth waking it, the same result on any
//! number of threads. The conventions are those of `SHADING_NOTES.md`.

pub mod builtin;
mod camera;
mod desc;
pub mod generate;
pub mod math;
mod obj;
pub mod raster;

pub use camera::Camera;
pub use desc::{load, parse, Files, MAX_PIXELS};

use math::Vec3;
use std::ops::Range;

/// A material: the coefficients of `I = Ia·ka + Il·(kd·cos ψ + ks·cos^n λ)`, per channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Its name in the scene.
    pub name: String,
    /// Ambient coefficient.
    pub ka: Vec3,
    /// Diffuse coefficient.
    pub kd: Vec3,
    /// Specular coefficient.
    pub ks: Vec3,
    /// Shininess, 0..=1000.
    pub n: u32,
}

/// A triangle mesh in world coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals (from the file's `vn`, or area-weighted face normals).
    pub normals: Vec<Vec3>,
    /// Triangles: for each corner, the index of its position and of its normal.
    pub triangles: Vec<[[u32; 2]; 3]>,
}

/// What a scene holds.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere, hit exactly.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius, > 0.
        radius: f64,
    },
    /// A rasterised triangle mesh.
    Mesh(Mesh),
}

/// One object: a shape and its material.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// The shape.
    pub shape: Shape,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A checked scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file's stem (`spheres` for `scenes/spheres.ron`).
    pub name: String,
    /// The file, as errors name it.
    pub file: String,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// The camera.
    pub camera: Camera,
    /// Ambient intensity Ia per channel.
    pub ambient: Vec3,
    /// Unit direction toward the (directional) light.
    pub to_light: Vec3,
    /// Light intensity Il per channel.
    pub light: Vec3,
    /// Colour of pixels that hit nothing, 0..=1 per channel.
    pub background: Vec3,
    /// Materials.
    pub materials: Vec<Material>,
    /// Objects.
    pub objects: Vec<Object>,
}

/// One covered pixel: what the shading hardware is handed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Column, from the left.
    pub x: u32,
    /// Row, from the top.
    pub y: u32,
    /// The surface normal: exact and unit on a sphere, the interpolated vertex normal (not unit)
    /// on a mesh; facing the viewer's side of the surface.
    pub normal: Vec3,
    /// Unit vector toward the light.
    pub to_light: Vec3,
    /// Unit vector from the surface point toward the eye.
    pub to_eye: Vec3,
    /// Index into [`Scene::materials`].
    pub material: u32,
}

/// The front end's result: the covered pixels in raster order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Covered pixels, row by row, left to right.
    pub samples: Vec<Sample>,
}

/// The nearest surface found so far at one pixel.
#[derive(Clone, Copy, Debug)]
struct Hit {
    depth: f64,
    normal: Vec3,
    material: u32,
}

impl Hit {
    /// The sample of pixel (x, y) whose nearest surface this is.
    fn sample(&self, scene: &Scene, x: usize, y: usize) -> Sample {
        Sample {
            x: x as u32,
            y: y as u32,
            normal: self.normal,
            to_light: scene.to_light,
            to_eye: math::scale(scene.camera.ray(x, y), -1.0),
            material: self.material,
        }
    }
}

/// Rows rasterised together (the unit of parallel work).
const BAND_ROWS: usize = 8;

/// Ray–object tests and pixels of triangle bounding boxes below which the front end runs on the
/// calling thread: a few milliseconds of work, less than waking the pool costs on a busy machine.
const SERIAL_WORK: usize = 1 << 21;

/// The columns and rows whose pixel centres' rays can hit a sphere: the screen bounds of the
/// camera-aligned cube around it, one pixel wider on every side (the projection of a convex body
/// in front of the camera lies in the convex hull of its corners' projections, so no pixel
/// outside can hit it). `None` when the cube reaches the near plane: then any pixel can.
fn sphere_pixels(cam: &Camera, center: Vec3, radius: f64) -> Option<[Range<usize>; 2]> {
    let c = cam.to_camera(center);
    if c[2] - radius <= cam.near {
        return None;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for corner in 0..8 {
        let d = |bit: usize| {
            if corner >> bit & 1 == 1 {
                radius
            } else {
                -radius
            }
        };
        let p = cam.to_screen([c[0] + d(0), c[1] + d(1), c[2] + d(2)]);
        for i in 0..2 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    // Pixel k's centre is at k + 1/2: keep every k with k + 1/2 in [lo − 1, hi + 1].
    let span = |i: usize, n: usize| {
        let first = (lo[i] - 1.5).floor().clamp(0.0, n as f64) as usize;
        let end = (hi[i] + 1.5).ceil().clamp(0.0, n as f64) as usize;
        first..end.max(first)
    };
    Some([span(0, cam.width), span(1, cam.height)])
}

/// Runs the front end: every pixel centre's nearest surface, its normal and view vector.
pub fn front_end(scene: &Scene) -> Frame {
    use rayon::prelude::*;
    let cam = &scene.camera;
    let (w, h) = (scene.width, scene.height);
    let triangles = raster::project_scene(scene);
    let bands = h.div_ceil(BAND_ROWS);
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (i, t) in triangles.iter().enumerate() {
        if let Some((y0, y1)) = t.rows(h) {
            for list in &mut lists[y0 / BAND_ROWS..=(y1 / BAND_ROWS)] {
                list.push(i as u32);
            }
        }
    }
    // Each sphere with the pixels that can see it (all of them when it reaches the near plane).
    let spheres: Vec<(Vec3, f64, u32, [Range<usize>; 2])> = scene
        .objects
        .iter()
        .filter_map(|object| match object.shape {
            Shape::Sphere { center, radius } => Some((
                center,
                radius,
                object.material as u32,
                sphere_pixels(cam, center, radius).unwrap_or([0..w, 0..h]),
            )),
            Shape::Mesh(_) => None,
        })
        .collect();
    let work: usize = spheres
        .iter()
        .map(|(_, _, _, [xs, ys])| xs.len() * ys.len())
        .chain(triangles.iter().map(|t| t.pixel_bound(w, h)))
        .sum();
    let band = |band: usize| -> Vec<Sample> {
        let rows = band * BAND_ROWS..((band + 1) * BAND_ROWS).min(h);
        // The columns anything of this band can cover: nothing to store or scan elsewhere.
        let seen = |ys: &Range<usize>| ys.start < rows.end && rows.start < ys.end;
        let (mut x0, mut x1) = (w, 0);
        for (_, _, _, [xs, ys]) in &spheres {
            if seen(ys) && !xs.is_empty() {
                (x0, x1) = (x0.min(xs.start), x1.max(xs.end));
            }
        }
        for &t in &lists[band] {
            if let Some((a, b)) = triangles[t as usize].columns(w) {
                (x0, x1) = (x0.min(a), x1.max(b + 1));
            }
        }
        if x0 >= x1 {
            return Vec::new();
        }
        let cw = x1 - x0;
        let mut hits: Vec<Option<Hit>> = vec![None; rows.len() * cw];
        let first = rows.start;
        let at = |x: usize, y: usize| (y - first) * cw + (x - x0);
        for (center, radius, material, [xs, ys]) in &spheres {
            let (center, radius, material) = (*center, *radius, *material);
            for y in rows.start.max(ys.start)..rows.end.min(ys.end) {
                for x in xs.clone() {
                    let slot = &mut hits[at(x, y)];
                    if let Some((depth, normal)) =
                        camera::hit_sphere(cam, cam.ray(x, y), center, radius)
                    {
                        if slot.is_none_or(|s| depth < s.depth) {
                            *slot = Some(Hit {
                                depth,
                                normal,
                                material,
                            });
                        }
                    }
                }
            }
        }
        for &t in &lists[band] {
            triangles[t as usize].raster(rows.clone(), w, &mut |x, y, depth, normal| {
                let slot = &mut hits[at(x, y)];
                if slot.is_none_or(|s| depth < s.depth) {
                    *slot = Some(Hit {
                        depth,
                        normal,
                        material: triangles[t as usize].material,
                    });
                }
            });
        }
        let mut samples = Vec::new();
        for y in rows {
            for x in x0..x1 {
                if let Some(hit) = hits[at(x, y)] {
                    samples.push(hit.sample(scene, x, y));
                }
            }
        }
        samples
    };
    let band_samples: Vec<Vec<Sample>> = if work < SERIAL_WORK {
        (0..bands).map(band).collect()
    } else {
        (0..bands).into_par_iter().map(band).collect()
    };
    Frame {
        width: w,
        height: h,
        samples: band_samples.into_iter().flatten().collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pixel against every sphere, nearest first-listed on ties: what the front end gives
    /// a scene of spheres when it tests only the pixels that can see each one.
    fn brute_force(scene: &Scene) -> Vec<Sample> {
        let cam = &scene.camera;
        let mut out = Vec::new();
        for y in 0..scene.height {
            for x in 0..scene.width {
                let mut best: Option<Hit> = None;
                for object in &scene.objects {
                    let Shape::Sphere { center, radius } = object.shape else {
                        continue;
                    };
                    if let Some((depth, normal)) =
                        camera::hit_sphere(cam, cam.ray(x, y), center, radius)
                    {
                        if best.is_none_or(|b| depth < b.depth) {
                            best = Some(Hit {
                                depth,
                                normal,
                                material: object.material as u32,
                            });
                        }
                    }
                }
                if let Some(hit) = best {
                    out.push(hit.sample(scene, x, y));
                }
            }
        }
        out
    }

    #[test]
    fn spheres_are_tested_only_where_they_can_be_seen_with_the_same_result() {
        // A 64-bit xorshift: spheres anywhere around, in front of and behind the eye, across
        // the near plane, around the eye, off screen, tiny and huge.
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut uniform = |lo: f64, hi: f64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            lo + (hi - lo) * (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut tested = 0;
        for case in 0..60 {
            let spheres: Vec<String> = (0..1 + case % 5)
                .map(|_| {
                    let r = if case % 7 == 0 {
                        uniform(2.0, 6.0)
                    } else {
                        uniform(0.02, 1.5)
                    };
                    format!(
                        "Sphere(center: ({}, {}, {}), radius: {r}, material: \"m\")",
                        uniform(-6.0, 6.0),
                        uniform(-4.0, 4.0),
                        uniform(-4.0, 8.0)
                    )
                })
                .collect();
            let text = format!(
                "Scene(width: {}, height: {}, camera: (eye: (0.0, 0.0, 6.0), target: ({}, 0.0, 0.0), up: (0.0, 1.0, 0.0), fov_y: {}),
                 ambient: (0.1, 0.1, 0.1), light: (to_light: (0.0, 0.0, 1.0), color: (1.0, 1.0, 1.0)),
                 background: (0.0, 0.0, 0.0),
                 materials: [(name: \"m\", ka: (0.1, 0.1, 0.1), kd: (0.5, 0.5, 0.5), ks: (0.5, 0.5, 0.5), n: 10)],
                 objects: [{}])",
                17 + case * 3,
                11 + case * 2,
                uniform(-1.0, 1.0),
                uniform(20.0, 90.0),
                spheres.join(", ")
            );
            let dir = std::path::PathBuf::from(".");
            let scene = parse(&text, "s.ron", &Files::Dir(&dir)).unwrap_or_else(|e| panic!("{e}"));
            let frame = front_end(&scene);
            assert_eq!(frame.samples, brute_force(&scene), "case {case}: {text}");
            tested += frame.samples.len();
        }
        assert!(tested > 10_000, "the cases cover pixels ({tested})");
    }

    #[test]
    fn a_sphere_far_in_front_is_bounded_and_one_across_the_near_plane_is_not() {
        let cam = Camera::new([0.0, 0.0, 10.0], [0.0; 3], [0.0, 1.0, 0.0], 40.0, 320, 240).unwrap();
        let [xs, ys] = sphere_pixels(&cam, [0.0; 3], 1.0).unwrap();
        assert!(xs.contains(&160) && ys.contains(&120));
        assert!(xs.len() < 80 && ys.len() < 80, "{xs:?} {ys:?}");
        assert_eq!(sphere_pixels(&cam, [0.0, 0.0, 9.5], 1.0), None);
        let [xs, ys] = sphere_pixels(&cam, [100.0, 0.0, 0.0], 1.0).unwrap();
        assert!(xs.is_empty() && ys.len() < 80, "{xs:?} {ys:?}");
    }
}
