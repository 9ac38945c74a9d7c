//! Scenes: the `f64` front end that turns a scene file into the per-pixel vectors a shading
//! pipeline consumes. It knows nothing of netlists: [`crate::render`] binds its pixel stream to a
//! pipeline's ports.
//!
//! A scene is a RON file (`Scene(width: …, camera: …, objects: [Sphere(…), Mesh(…)])`, see
//! `docs/rendering.md`); [`load`] parses and checks it, reading its meshes, and [`front_end`]
//! casts one ray per pixel centre (spheres, exactly) and rasterises the meshes (top-left rule,
//! depth test, perspective-correct normals), every row on rayon's pool, the same result on any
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

/// Rows rasterised together (the unit of parallel work).
const BAND_ROWS: usize = 8;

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
    let band_samples: Vec<Vec<Sample>> = (0..bands)
        .into_par_iter()
        .map(|band| {
            let rows = band * BAND_ROWS..((band + 1) * BAND_ROWS).min(h);
            let mut hits: Vec<Option<Hit>> = vec![None; rows.len() * w];
            let first = rows.start;
            for y in rows.clone() {
                for x in 0..w {
                    let ray = cam.ray(x, y);
                    let slot = &mut hits[(y - first) * w + x];
                    for object in &scene.objects {
                        if let Shape::Sphere { center, radius } = object.shape {
                            if let Some((depth, normal)) =
                                camera::hit_sphere(cam, ray, center, radius)
                            {
                                if slot.is_none_or(|s| depth < s.depth) {
                                    *slot = Some(Hit {
                                        depth,
                                        normal,
                                        material: object.material as u32,
                                    });
                                }
                            }
                        }
                    }
                }
            }
            for &t in &lists[band] {
                triangles[t as usize].raster(rows.clone(), w, &mut |x, y, depth, normal| {
                    let slot = &mut hits[(y - first) * w + x];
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
                for x in 0..w {
                    if let Some(hit) = hits[(y - first) * w + x] {
                        samples.push(Sample {
                            x: x as u32,
                            y: y as u32,
                            normal: hit.normal,
                            to_light: scene.to_light,
                            to_eye: math::scale(cam.ray(x, y), -1.0),
                            material: hit.material,
                        });
                    }
                }
            }
            samples
        })
        .collect();
    Frame {
        width: w,
        height: h,
        samples: band_samples.into_iter().flatten().collect(),
    }
}
