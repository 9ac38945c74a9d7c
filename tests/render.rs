//! `glint render`: the binding of pixels to ports, the kernel against the reference simulator,
//! the exact image against an independent evaluation of the formula, render = sim on
//! `--inputs`, the same PNG bytes on 1 and 2 threads, the summary's keys, the waveform window.

use glint::kernel::Program;
use glint::render::{self, Binding};
use glint::scene;
use std::path::{Path, PathBuf};
use std::process::Command;

const FIXTURE: &str = "tests/render/shade_fixture.ron";
/// A small scene: a sphere and the torus mesh, 48 × 36.
const SMALL: &str = "tests/render/small.ron";

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("glint_render_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn glint(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(args)
        .output()
        .expect("glint runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_kernel_renders_what_the_reference_simulator_does() {
    let scene = scene::load(SMALL).unwrap();
    let frame = scene::front_end(&scene);
    for pipeline in [FIXTURE, "shade_blinn"] {
        let net = glint::netlist::load(pipeline).unwrap();
        let binding = Binding::new(&net).unwrap();
        let rows = render::quantise(&net, &binding, &scene, &frame).unwrap();
        assert_eq!(rows.len(), frame.samples.len());
        let sim = render::simulate(&Program::new(&net), &rows, &mut |_| {}).unwrap();
        let stimulus =
            glint::stimulus::from_codes(&net, rows.codes.chunks(rows.inputs).map(<[u64]>::to_vec));
        let outcome = glint::sim::run(&net, &stimulus, &mut glint::sim::NoTrace, None).unwrap();
        let want: Vec<u64> = outcome
            .results
            .iter()
            .flat_map(|r| r.outputs.clone())
            .collect();
        assert_eq!(sim.outputs, want, "{pipeline}");
        assert_eq!(sim.cycles, outcome.cycles, "{pipeline}");
    }
}

#[test]
fn ports_are_bound_by_name() {
    let scene = scene::load(SMALL).unwrap();
    let frame = scene::front_end(&scene);
    let net = glint::netlist::load(FIXTURE).unwrap();
    let binding = Binding::new(&net).unwrap();
    let rows = render::quantise(&net, &binding, &scene, &frame).unwrap();
    let col = |name: &str| net.inputs.iter().position(|p| p.name == name).unwrap();
    for (r, s) in frame.samples.iter().enumerate() {
        let row = &rows.reals[r * rows.inputs..(r + 1) * rows.inputs];
        let m = &scene.materials[s.material as usize];
        assert_eq!([row[col("nx")], row[col("ny")], row[col("nz")]], s.normal);
        assert_eq!([row[col("vx")], row[col("vy")], row[col("vz")]], s.to_eye);
        assert_eq!([row[col("lx")], row[col("ly")], row[col("lz")]], s.to_light);
        assert_eq!([row[col("ks_r")], row[col("ks_g")], row[col("ks_b")]], m.ks);
        assert_eq!(row[col("n")], m.n as f64);
        assert_eq!(
            [row[col("ia_r")], row[col("ia_g")], row[col("ia_b")]],
            scene.ambient
        );
        // Codes: rounded to nearest in each port's format.
        let p = &net.inputs[col("nx")];
        let code = rows.codes[r * rows.inputs + col("nx")];
        assert!((p.format.real_of(code) - s.normal[0]).abs() <= 2f64.powi(-p.format.frac - 1));
    }
    // A port no scene drives, and a material out of a port's range.
    let text = std::fs::read_to_string(FIXTURE)
        .unwrap()
        .replace("\"ks_b\"", "\"gloss\"");
    let odd = glint::netlist::load_source(
        &text,
        &glint::netlist::PipelineSource::find(FIXTURE).unwrap(),
    )
    .unwrap();
    let e = Binding::new(&odd).unwrap_err().to_string();
    assert!(e.contains("input `gloss` is not one a scene drives"), "{e}");
    let mut bright = scene.clone();
    bright.materials[0].kd[1] = 1.5;
    let e = render::quantise(&net, &binding, &bright, &frame)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        format!(
            "tests/render/small.ron: material `{}` gives input `kd_g` of `shade_fixture` the value 1.5, outside its range [0, 1]",
            bright.materials[0].name
        )
    );
}

#[test]
fn the_exact_image_is_the_formula_evaluated_independently() {
    // glint::reference::shade (the shading pipelines' own reference, written apart from the
    // renderer) on the front end's unrounded values.
    for name in ["spheres", "torus"] {
        let scene = scene::load(name).unwrap();
        let frame = scene::front_end(&scene);
        for model in [render::Model::Blinn, render::Model::Phong] {
            let exact = render::reference(&scene, &frame, model);
            for (s, got) in frame.samples.iter().zip(&exact) {
                let m = &scene.materials[s.material as usize];
                let mut args = Vec::new();
                args.extend(s.normal);
                args.extend(s.to_light);
                args.extend(s.to_eye);
                for k in [m.ka, m.kd, m.ks] {
                    args.extend(k);
                }
                args.push(m.n as f64);
                args.extend(scene.light);
                args.extend(scene.ambient);
                let want: [u8; 3] = std::array::from_fn(|c| {
                    glint::reference::shade::exact_code(model, &args, c) as u8
                });
                assert_eq!(*got, want, "{name} {model:?} pixel ({}, {})", s.x, s.y);
            }
        }
    }
}

#[test]
fn render_equals_sim_on_the_inputs_it_writes() {
    let csv = temp("small_inputs.csv");
    let png = temp("small.png");
    let (ok, _, err) = glint(&[
        "render",
        SMALL,
        "-o",
        png.to_str().unwrap(),
        "--inputs",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let out = temp("small_sim.csv");
    let (ok, _, err) = glint(&[
        "sim",
        "shade_blinn",
        "--stimulus",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-vcd",
    ]);
    assert!(ok, "{err}");
    let column = |path: &Path, name: &str| -> Vec<String> {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let c = header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name}"));
        lines
            .map(|l| l.split(',').nth(c).unwrap().to_string())
            .collect()
    };
    for port in ["r_raw", "g_raw", "b_raw", "nx_raw", "n_raw"] {
        let rendered = column(&csv, port);
        assert!(rendered.len() > 100);
        assert_eq!(rendered, column(&out, port), "{port}");
    }
}

#[test]
fn the_same_png_on_one_and_two_threads() {
    let mut bytes = Vec::new();
    for threads in ["1", "2"] {
        let png = temp(&format!("threads_{threads}.png"));
        let err_png = temp(&format!("threads_{threads}_err.png"));
        let (ok, _, err) = glint(&[
            "render",
            "spheres",
            "--threads",
            threads,
            "-o",
            png.to_str().unwrap(),
            "--error",
            err_png.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
        bytes.push((
            std::fs::read(&png).unwrap(),
            std::fs::read(&err_png).unwrap(),
        ));
    }
    assert!(
        bytes[0] == bytes[1],
        "the images differ between 1 and 2 threads"
    );
    assert_eq!(&bytes[0].0[1..4], b"PNG");
}

#[test]
fn the_summary_has_exactly_its_keys_and_outputs_land_in_new_folders() {
    let dir = temp("nested/deeper");
    let png = dir.join("out.png");
    let (ok, stdout, err) = glint(&[
        "render",
        SMALL,
        "--pipeline",
        FIXTURE,
        "-o",
        png.to_str().unwrap(),
        "--reference",
        dir.join("ref.png").to_str().unwrap(),
        "--flip",
        dir.join("flip.png").to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    let mut want = vec![
        "width",
        "height",
        "covered_pixels",
        "background_pixels",
        "cycles",
        "psnr_db",
        "flip_mean",
        "max_channel_error",
        "mean_channel_error",
        "pixels_differing",
        "pixels_gated",
        "seconds",
        "front_end_seconds",
        "simulate_seconds",
        "pixels_per_s",
    ];
    want.sort();
    assert_eq!(keys, want);
    assert_eq!(v["width"], 48);
    assert_eq!(
        v["covered_pixels"].as_u64().unwrap() + v["background_pixels"].as_u64().unwrap(),
        48 * 36
    );
    for f in ["out.png", "ref.png", "flip.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    // A bad scene: the error, a non-zero exit, nothing written.
    let bad = temp("bad.ron");
    std::fs::write(
        &bad,
        std::fs::read_to_string(SMALL)
            .unwrap()
            .replace("fov_y: 40.0", "fov_y: 0.0"),
    )
    .unwrap();
    let never = temp("never.png");
    let (ok, _, err) = glint(&[
        "render",
        bad.to_str().unwrap(),
        "-o",
        never.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("camera.fov_y is 0: it must lie strictly between 0 and 180 degrees"),
        "{err}"
    );
    assert!(!never.exists());
}

#[test]
fn the_window_waveform_has_x_and_y() {
    let vcd = temp("window.vcd");
    let frame = scene::front_end(&scene::load(SMALL).unwrap());
    let s = frame.samples[frame.samples.len() / 2];
    let window = format!("{},{},{},{}", s.x, s.y, s.x + 3, s.y + 2);
    let (ok, _, err) = glint(&[
        "render",
        SMALL,
        "-o",
        temp("w.png").to_str().unwrap(),
        "--vcd",
        vcd.to_str().unwrap(),
        "--window",
        &window,
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&vcd).unwrap();
    assert!(
        text.contains(" x $end") && text.contains(" y $end"),
        "x and y are signals"
    );
    assert!(vcd.with_extension("gtkw").exists());
    let (ok, _, err) = glint(&[
        "render",
        SMALL,
        "-o",
        temp("w2.png").to_str().unwrap(),
        "--vcd",
        vcd.to_str().unwrap(),
        "--window",
        "0,0,1,1",
    ]);
    assert!(!ok);
    assert!(
        err.contains("--window 0,0,1,1 holds no covered pixel of the 48 × 36 image"),
        "{err}"
    );
}
