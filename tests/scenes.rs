//! The scene front end against closed forms, the shipped meshes against their generators, OBJ
//! edge cases and every bad scene's exact error.

mod common;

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
    assert_eq!(
        std::fs::read_to_string("scenes/torus.obj").unwrap(),
        torus,
        "GLINT_REGENERATE=1 rewrites it"
    );
    assert_eq!(
        std::fs::read_to_string("scenes/teapot.obj").unwrap(),
        teapot,
        "GLINT_REGENERATE=1 rewrites it"
    );
    let (patches, points) = generate::teapot_patches();
    assert_eq!((patches.len(), points.len()), (32, 306));
    // Newell's rim: control point 1 is (1.4, 0, 2.4), the last is (1.425, -0.798, 0).
    assert_eq!(points[0], [1.4, 0.0, 2.4]);
    assert_eq!(points[305], [1.425, -0.798, 0.0]);
}

fn front(text: &str) -> (Scene, Frame) {
    let s = parse(text).unwrap_or_else(|e| panic!("{e}"));
    let f = scene::front_end(&s);
    (s, f)
}

/// The ray through pixel (x, y) of a 64 × 48 image, fov 40°, from (0, 0, 4) toward the origin,
/// written out from the conventions (not through the camera's code).
fn closed_form_ray(x: u32, y: u32) -> Vec3 {
    let t = (20.0f64).to_radians().tan();
    let u = (2.0 * (x as f64 + 0.5) / 64.0 - 1.0) * t * 64.0 / 48.0;
    let v = (1.0 - 2.0 * (y as f64 + 0.5) / 48.0) * t;
    math::normalize([u, v, -1.0]).unwrap()
}

#[test]
fn sphere_normals_are_the_closed_form_at_every_pixel() {
    let (_, f) = front(&scene_text(
        r#"Sphere(center: (0.0, 0.0, 0.0), radius: 1.0, material: "red")"#,
        "",
    ));
    let eye = [0.0, 0.0, 4.0];
    let mut covered = 0;
    let mut samples = f.samples.iter().peekable();
    for y in 0..48 {
        for x in 0..64 {
            let d = closed_form_ray(x, y);
            // |eye + t d|² = 1: t² + 2 t (eye·d) + |eye|² − 1 = 0.
            let b = math::dot(eye, d);
            let disc = b * b - (16.0 - 1.0);
            if disc < 0.0 {
                assert!(
                    samples.peek().is_none_or(|s| (s.x, s.y) != (x, y)),
                    "({x}, {y}) misses"
                );
                continue;
            }
            covered += 1;
            let s = samples.next().expect("a covered pixel");
            assert_eq!((s.x, s.y), (x, y), "raster order");
            let t = -b - disc.sqrt();
            let n = math::add(eye, math::scale(d, t));
            for i in 0..3 {
                assert!((s.normal[i] - n[i]).abs() < 1e-12, "normal at ({x}, {y})");
                assert!((s.to_eye[i] + d[i]).abs() < 1e-12, "V at ({x}, {y})");
            }
            let l = math::normalize([-0.4, 0.6, 1.0]).unwrap();
            assert_eq!(s.to_light, l);
        }
    }
    assert!(samples.next().is_none());
    assert_eq!(covered, f.samples.len());
    assert!(
        covered > 400,
        "the sphere fills part of the image ({covered})"
    );
}

/// Top-left coverage by integer arithmetic: doubled coordinates, exact edge functions.
fn covered_exactly(t: [[i64; 2]; 3], p: [i64; 2]) -> bool {
    let e =
        |a: [i64; 2], b: [i64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    let mut t = t;
    let area =
        (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[1][1] - t[0][1]) * (t[2][0] - t[0][0]);
    if area == 0 {
        return false;
    }
    if area < 0 {
        t.swap(1, 2);
    }
    [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
        .iter()
        .all(|&(a, b)| {
            let w = e(a, b);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            w > 0 || (w == 0 && ((dy == 0 && dx > 0) || dy < 0))
        })
}

#[test]
fn triangle_coverage_follows_the_top_left_rule() {
    // Vertices on pixel centres and between them, both windings, every edge direction.
    let mut rng = glint::stimulus::SplitMix64::new(7);
    let mut checked = 0;
    for _ in 0..400 {
        let t: [[i64; 2]; 3] =
            std::array::from_fn(|_| std::array::from_fn(|_| (rng.next_u64() % 25) as i64));
        for py in 0..12 {
            for px in 0..12 {
                let p2 = [2 * px + 1, 2 * py + 1];
                let want = covered_exactly(t, p2);
                let screen = t.map(|v| v.map(|c| c as f64 / 2.0));
                let got = raster::covers(screen, [px as f64 + 0.5, py as f64 + 0.5]).is_some();
                assert_eq!(
                    got, want,
                    "triangle {t:?} (half pixels), pixel ({px}, {py})"
                );
                checked += want as usize;
            }
        }
    }
    assert!(checked > 1000);
    // A pixel centre on a horizontal top edge is in, on a bottom edge out.
    let tri = [[0.5, 0.5], [4.5, 0.5], [0.5, 4.5]];
    assert!(raster::covers(tri, [1.5, 0.5]).is_some());
    let tri = [[0.5, 4.5], [4.5, 4.5], [4.5, 0.5]];
    assert!(raster::covers(tri, [3.5, 4.5]).is_none());
}

#[test]
fn normals_are_interpolated_perspective_correctly() {
    // A triangle slanted in depth, a different normal at each vertex.
    let dir = common::temp_dir("scene-persp");
    let obj = "v -1.5 -1.0 1.0\nv 1.5 -1.2 -2.0\nv 0.0 1.4 -0.5\n\
               vn 1 0 1\nvn 0 1 1\nvn -1 -1 1\nf 1//1 2//2 3//3\n";
    std::fs::write(dir.join("t.obj"), obj).unwrap();
    let text = scene_text(r#"Mesh(obj: "t.obj", material: "red")"#, "");
    let s = scene::parse(&text, "t.ron", &scene::Files::Dir(&dir)).unwrap();
    let f = scene::front_end(&s);
    let p = [[-1.5, -1.0, 1.0], [1.5, -1.2, -2.0], [0.0, 1.4, -0.5]];
    let n =
        [[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [-1.0, -1.0, 1.0]].map(|v| math::normalize(v).unwrap());
    let eye = [0.0, 0.0, 4.0];
    assert!(f.samples.len() > 300);
    for s in &f.samples {
        // The ray meets the triangle's plane at eye + t d; its barycentrics there in 3D.
        let d = closed_form_ray(s.x, s.y);
        let g = math::cross(math::sub(p[1], p[0]), math::sub(p[2], p[0]));
        let t = math::dot(g, math::sub(p[0], eye)) / math::dot(g, d);
        let q = math::add(eye, math::scale(d, t));
        let area =
            |a: Vec3, b: Vec3, c: Vec3| math::dot(math::cross(math::sub(b, a), math::sub(c, a)), g);
        let total = area(p[0], p[1], p[2]);
        let b = [
            area(q, p[1], p[2]) / total,
            area(p[0], q, p[2]) / total,
            area(p[0], p[1], q) / total,
        ];
        assert!(b.iter().all(|&w| w > -1e-9), "({}, {}) is inside", s.x, s.y);
        let mut want = [0.0; 3];
        for i in 0..3 {
            want = math::add(want, math::scale(n[i], b[i]));
        }
        // The face is seen from its front (g points to the eye), as the normals do: no flip.
        for i in 0..3 {
            assert!(
                (s.normal[i] - want[i]).abs() < 1e-9,
                "({}, {}): {:?} vs {want:?}",
                s.x,
                s.y,
                s.normal
            );
        }
    }
}

fn obj_mesh(obj: &str) -> glint::Result<scene::Mesh> {
    let dir = common::temp_dir(&format!("scene-obj-{}", obj.len()));
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    let text = scene_text(r#"Mesh(obj: "m.obj", material: "red")"#, "");
    let s = scene::parse(&text, "m.ron", &scene::Files::Dir(&dir))?;
    match s.objects.into_iter().next().unwrap().shape {
        Shape::Mesh(m) => Ok(m),
        _ => unreachable!(),
    }
}

#[test]
fn obj_polygons_normals_and_indices() {
    // A pentagon becomes three triangles; negative indices count back.
    let m = obj_mesh("v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf -5 -4 -3 -2 -1\n").unwrap();
    assert_eq!(m.triangles.len(), 3);
    assert!(m.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]));
    // No `vn`: area-weighted. Vertex 1 is shared by a big face in z = 0 and a small one in x = 0.
    let m = obj_mesh("v 0 0 0\nv 4 0 0\nv 0 4 0\nv 0 0 -1\nv 0 1 0\nf 1 2 3\nf 1 4 5\n").unwrap();
    let big = [0.0, 0.0, 16.0];
    let small = math::cross([0.0, 0.0, -1.0], [0.0, 1.0, 0.0]);
    let want = math::normalize(math::add(big, small)).unwrap();
    let corner = m.triangles[0][0];
    assert_eq!(corner[0], 0);
    let got = m.normals[corner[1] as usize];
    assert!(
        (0..3).all(|i| (got[i] - want[i]).abs() < 1e-15),
        "{got:?} vs {want:?}"
    );
    // With `vn`, the file's normals, made unit.
    let m = obj_mesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 2\nf 1//1 2//1 3//1\n").unwrap();
    assert_eq!(m.normals, vec![[0.0, 0.0, 1.0]]);
    // A transformed mesh: scale, then rotate x then y then z, then translate.
    let dir = common::temp_dir("scene-tr");
    std::fs::write(dir.join("m.obj"), "v 0 1 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n").unwrap();
    let text = scene_text(
        r#"Mesh(obj: "m.obj", material: "red", scale: 2.0, rotate: (90.0, 0.0, 0.0), translate: (1.0, 0.0, 0.0))"#,
        "",
    );
    let s = scene::parse(&text, "m.ron", &scene::Files::Dir(&dir)).unwrap();
    let Shape::Mesh(m) = &s.objects[0].shape else {
        unreachable!()
    };
    let p = m.positions[0];
    assert!(
        (p[0] - 1.0).abs() < 1e-12 && p[1].abs() < 1e-12 && (p[2] - 2.0).abs() < 1e-12,
        "{p:?}"
    );
}

fn obj_error(obj: &str) -> String {
    obj_mesh(obj)
        .unwrap_err()
        .to_string()
        .replace(&format!("{}", std::env::temp_dir().display()), "TMP")
}

#[test]
fn bad_obj_files_name_their_line() {
    let e = obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2  4\n");
    assert!(e.ends_with("m.obj:5:8: `4`: vertex index 4 is out of range: 3 vertices are defined before this line"), "{e}");
    let e = obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n");
    assert!(e.ends_with("m.obj:5:8: `2//2`: normal index 2 is out of range: 1 normal is defined before this line"), "{e}");
    let e = obj_error("v 0 0 0\nf 0 1 1\n");
    assert!(
        e.ends_with(
            "m.obj:2:3: `0`: vertex index 0 is out of range: 1 vertex is defined before this line"
        ),
        "{e}"
    );
    let e = obj_error("v 0 0 0\nv 1 0 0\nf 1 2\n");
    assert!(
        e.ends_with("m.obj:3:1: a face of 2 corners: a face needs at least 3"),
        "{e}"
    );
    let e = obj_error("v 0 0 0\nf 1 x 1\n");
    assert!(
        e.ends_with("m.obj:2:5: `x`: `x` is not a vertex index"),
        "{e}"
    );
}

/// Every bad scene gets its exact error, at its place.
#[test]
fn bad_scenes_get_exact_errors() {
    let sphere = r#"Sphere(center: (0.0, 0.0, 0.0), radius: 1.0, material: "red")"#;
    let ok = scene_text(sphere, "");
    parse(&ok).unwrap();
    let cases: Vec<(String, &str)> = vec![
        (ok.replace("fov_y: 40.0", "fov_y: 40.0, roll: 1.0"), "s.ron:3:95: unknown field `roll` in `camera`: expected one of `eye`, `target`, `up`, `fov_y`"),
        (ok.replace("width: 64", "width: 64, depth: 3"), "s.ron:2:16: unknown field `depth` in `scene`: expected one of `width`, `height`, `camera`, `ambient`, `light`, `background`, `materials`, `objects`"),
        (ok.replace("material: \"red\")", "material: \"blue\")"), "s.ron:8:70: object 1: no material `blue` (the scene defines `red`)"),
        (ok.replace("ambient: (0.1, 0.1, 0.1)", "ambient: (0.1, NaN, 0.1)"), "s.ron:4:14: ambient has a component NaN: every number must be finite"),
        (ok.replace("to_light: (-0.4, 0.6, 1.0)", "to_light: (0.0, 0.0, 0.0)"), "s.ron:5:23: light.to_light is a zero-length direction"),
        (ok.replace("up: (0.0, 1.0, 0.0)", "up: (0.0, 0.0, 0.0)"), "s.ron:3:65: camera.up is a zero-length direction"),
        (ok.replace("up: (0.0, 1.0, 0.0)", "up: (0.0, 0.0, 2.0)"), "s.ron:3:65: camera.up is parallel to the view direction: the image has no up"),
        (ok.replace("target: (0.0, 0.0, 0.0)", "target: (0.0, 0.0, 4.0)"), "s.ron:3:44: camera.target is the eye itself: a zero-length view direction"),
        (ok.replace("fov_y: 40.0", "fov_y: 180.0"), "s.ron:3:89: camera.fov_y is 180: it must lie strictly between 0 and 180 degrees"),
        (ok.replace("width: 64, height: 48", "width: 10000, height: 10000"), "s.ron:2:12: 10000 × 10000 = 100000000 pixels: at most 67108864 (2^26) are rendered"),
        (ok.replace("width: 64", "width: 0"), "s.ron:2:12: width is 0: an image needs at least one pixel"),
        (ok.replace("radius: 1.0", "radius: -1.0"), "s.ron:8:55: object 1: radius -1: it must be positive and finite"),
        (ok.replace("n: 80", "n: 1001"), "s.ron:7:97: material `red` n is 1001: the shininess is an integer 0..=1000"),
        (ok.replace("kd: (0.7, 0.1, 0.1)", "kd: (0.7, -0.1, 0.1)"), "s.ron:7:56: material `red` kd has a negative component -0.1"),
        (scene_text(sphere, r#", (name: "red", ka: (0.0, 0.0, 0.0), kd: (0.0, 0.0, 0.0), ks: (0.0, 0.0, 0.0), n: 1)"#), "s.ron:7:109: material `red` is defined twice"),
        (scene_text(r#"Mesh(obj: "missing.obj", material: "red")"#, ""), "s.ron:8:25: object 1: tests/scenes/missing.obj: cannot read the OBJ file: No such file or directory (os error 2)"),
        (ok.replace("objects: [", "objects: [Cube(size: 1.0), "), "s.ron:8:15: unknown object `Cube`: an object is one of `Sphere`, `Mesh`"),
        (ok.replace("width: 64,", "width: 64"), "s.ron:2:15: Expected comma"),
    ];
    let mut wrong = Vec::new();
    for (text, want) in cases {
        let got = parse(&text).unwrap_err().to_string();
        if got != want {
            wrong.push(format!("got  {got}\nwant {want}"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn the_nearest_surface_wins_whatever_the_order() {
    let dir = common::temp_dir("scene-depth");
    // A big far triangle (normals +z) and a small near one (normals +x+z), in both orders.
    let far = "v -3 -3 -1\nv 3 -3 -1\nv 0 3 -1\n";
    let near = "v -0.5 -0.5 1\nv 0.5 -0.5 1\nv 0 0.5 1\n";
    for (name, obj) in [
        (
            "a.obj",
            format!("{far}{near}vn 0 0 1\nvn 1 0 1\nf 1//1 2//1 3//1\nf 4//2 5//2 6//2\n"),
        ),
        (
            "b.obj",
            format!("{near}{far}vn 1 0 1\nvn 0 0 1\nf 4//2 5//2 6//2\nf 1//1 2//1 3//1\n"),
        ),
    ] {
        std::fs::write(dir.join(name), obj).unwrap();
        let text = scene_text(&format!(r#"Mesh(obj: "{name}", material: "red")"#), "");
        let s = scene::parse(&text, "d.ron", &scene::Files::Dir(&dir)).unwrap();
        let f = scene::front_end(&s);
        let centre = f.samples.iter().find(|s| (s.x, s.y) == (32, 24)).unwrap();
        let k = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (centre.normal[0] - k).abs() < 1e-12,
            "{name}: {:?}",
            centre.normal
        );
        let corner = f.samples.iter().find(|s| (s.x, s.y) == (32, 40)).unwrap();
        assert_eq!(corner.normal, [0.0, 0.0, 1.0], "{name}");
    }
}
