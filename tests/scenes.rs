//! The scene front end against closed forms, the shipped meshes against their generators, OBJ
//! edge cases and every bad scene's exact error.

use glint::scene::math::{self, Vec3};
use glint::scene::{self, generate, raster, Frame, Scene, Shape};
use std::path::Path;

fn scene_text(objects: &str, extra_materials: &str) -> String {
    format!(
        r#"Scene(
    width: 64, height: 48,
    camera: (eye: (0.0, 0.0, 4.0), target: (0.0, 0.0, 0.0), up: (0.0, 1.0, 0.0), fov_y: 40.0),
    ambient: (0.1, 0.1, 0.1),
    light: (to_light: (-0.4, 0.6, 1.0), color: (1.0, 1.0, 1.0)),
    background: (0.0, 0.0, 0.0),
    materials: [(name: "red", ka: (0.3, 0.0, 0.0), kd: (0.7, 0.1, 0.1), ks: (0.6, 0.6, 0.6), n: 80){extra_materials}],
    objects: [{objects}],
)"#
    )
}

/// Parses scene text whose meshes live in tests/scenes.
fn parse(text: &str) -> glint::Result<Scene> {
    let dir = Path::new("tests/scenes").to_path_buf();
    scene::parse(text, "s.ron", &scene::Files::Dir(&dir))
}

#[test]
fn shipped_meshes_are_their_generators_output() {
    let torus = generate::torus_obj(1.0, 0.4, 48, 24);
    let teapot = generate::teapot_obj(8);
    if std::env::var_os("GLINT_REGENERATE").is_some() {
        std::fs::write("scenes/torus.obj", &torus).unwrap();
        std::fs::write("scenes/teapot.obj", &teapot).unwrap();
    }
    assert_eq!(std::fs::read_to_string("scenes/torus.obj").unwrap(), torus, "GLINT_REGENERATE=1 rewrites it");
    assert_eq!(std::fs::read_to_string("scenes/teapot.obj").unwrap(), teapot, "GLINT_REGENERATE=1 rewrites it");
    let (patches, points) = generate::teapot_patches();
    assert_eq!((patches.len(), points.len()), (32, 306));
    // Newell's rim: control point 1 is (1.4, 0, 2.4), the last is (1.425, -0.798, 0).
    assert_eq!(points[0], [1.4, 0.0, 2.4]);
    assert_eq!(points[305], [1.425, -0.798, 0.0]);
}
