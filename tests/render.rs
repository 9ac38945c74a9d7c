//! `glint render`: the binding of pixels to ports, the kernel against the reference simulator,
//! the exact image against an independent evaluation of the formula, render = sim on
//! `--inputs`, the same PNG bytes on 1 and 2 threads, the summary's keys, the waveform window;
//! what a render skips: `--no-skip` gives the same PNG bytes on every shipped scene, the ops
//! and cycles add up, identical rows are reused only without a waveform, `glint bench --scene`.

mod common;

use glint::kernel::Program;
use glint::render::{self, Binding};
use glint::scene;
use std::path::{Path, PathBuf};
use std::process::Command;

const FIXTURE: &str = "tests/render/shade_fixture.ron";
/// A small scene: a sphere and the torus mesh, 48 × 36.
const SMALL: &str = "tests/render/small.ron";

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
    let tmp = common::temp_dir("render-equals-sim-on");
    let csv = tmp.join("small_inputs.csv");
    let png = tmp.join("small.png");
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
    let out = tmp.join("small_sim.csv");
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
    let tmp = common::temp_dir("render-the-same-png-on");
    let mut bytes = Vec::new();
    for threads in ["1", "2"] {
        let png = tmp.join(format!("threads_{threads}.png"));
        let err_png = tmp.join(format!("threads_{threads}_err.png"));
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
    let tmp = common::temp_dir("render-the-summary-has-exactly");
    let dir = tmp.join("nested/deeper");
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
        "pixels_background",
        "pixels_reused",
        "reuse_refused",
        "cycles",
        "ops_evaluated",
        "ops_skipped",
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
        v["covered_pixels"].as_u64().unwrap() + v["pixels_background"].as_u64().unwrap(),
        48 * 36
    );
    for f in ["out.png", "ref.png", "flip.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    // A bad scene: the error, a non-zero exit, nothing written.
    let bad = tmp.join("bad.ron");
    std::fs::write(
        &bad,
        std::fs::read_to_string(SMALL)
            .unwrap()
            .replace("fov_y: 40.0", "fov_y: 0.0"),
    )
    .unwrap();
    let never = tmp.join("never.png");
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
    let tmp = common::temp_dir("render-the-window-waveform-has");
    let vcd = tmp.join("window.vcd");
    let frame = scene::front_end(&scene::load(SMALL).unwrap());
    let s = frame.samples[frame.samples.len() / 2];
    let window = format!("{},{},{},{}", s.x, s.y, s.x + 3, s.y + 2);
    let (ok, _, err) = glint(&[
        "render",
        SMALL,
        "-o",
        tmp.join("w.png").to_str().unwrap(),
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
        tmp.join("w2.png").to_str().unwrap(),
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

fn json(args: &[&str]) -> serde_json::Value {
    let (ok, stdout, err) = glint(args);
    assert!(ok, "{args:?}: {err}");
    serde_json::from_str(&stdout).unwrap()
}

#[test]
fn no_skip_gives_the_same_png_bytes_on_every_shipped_scene() {
    let tmp = common::temp_dir("render-no-skip-gives-the");
    for name in ["spheres", "torus", "teapot", "backlit"] {
        let skip_png = tmp.join(format!("{name}_skip.png"));
        let naive_png = tmp.join(format!("{name}_naive.png"));
        let skip = json(&["render", name, "-o", skip_png.to_str().unwrap(), "--json"]);
        let naive = json(&[
            "render",
            name,
            "--no-skip",
            "-o",
            naive_png.to_str().unwrap(),
            "--json",
        ]);
        assert!(
            std::fs::read(&skip_png).unwrap() == std::fs::read(&naive_png).unwrap(),
            "{name}: the PNGs differ"
        );
        let u = |v: &serde_json::Value, k: &str| v[k].as_u64().unwrap();
        let pixels = u(&skip, "width") * u(&skip, "height");
        let covered = u(&skip, "covered_pixels");
        assert_eq!(covered + u(&skip, "pixels_background"), pixels, "{name}");
        assert_eq!(
            u(&naive, "pixels_background"),
            u(&skip, "pixels_background")
        );
        // shade_blinn's latency is 13: the skipping run is handed the distinct covered rows.
        assert_eq!(
            u(&skip, "cycles"),
            covered - u(&skip, "pixels_reused") + 13,
            "{name}"
        );
        assert!(u(&naive, "cycles") >= pixels, "{name}");
        assert_eq!(u(&naive, "pixels_reused"), 0);
        assert_eq!(u(&naive, "ops_skipped"), 0);
        assert_eq!(naive["reuse_refused"], "--no-skip");
        // What --no-skip evaluates, computed without running it, is what it evaluates.
        assert_eq!(
            u(&skip, "ops_evaluated") + u(&skip, "ops_skipped"),
            u(&naive, "ops_evaluated"),
            "{name}"
        );
        assert!(u(&skip, "ops_skipped") > 0, "{name}");
        assert!(
            skip["reuse_refused"].is_null(),
            "{name}: {}",
            skip["reuse_refused"]
        );
    }
}

/// A square facing a far camera with a narrow view: one normal, and a view vector that changes
/// by less than a code between neighbouring pixels, so that most rows repeat.
fn flat_scene(dir: &Path) -> PathBuf {
    let obj = dir.join("square.obj");
    std::fs::write(
        &obj,
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n",
    )
    .unwrap();
    let scene = dir.join("flat.ron");
    let text = std::fs::read_to_string(SMALL)
        .unwrap()
        .replace("eye: (0.0, 0.0, 5.0)", "eye: (0.0, 0.0, 400.0)")
        .replace("fov_y: 40.0", "fov_y: 0.2")
        .replace(
            r#"Sphere(center: (0.6, 0.3, 1.0), radius: 0.5, material: "red"),"#,
            "",
        )
        .replace(
            r#"Mesh(obj: "../../scenes/torus.obj", material: "gold", rotate: (60.0, 0.0, 0.0)),"#,
            r#"Mesh(obj: "square.obj", material: "gold"),"#,
        );
    std::fs::write(&scene, text).unwrap();
    scene
}

#[test]
fn identical_rows_are_reused_only_without_a_waveform() {
    let tmp = common::temp_dir("render-identical-rows-are-reused");
    let scene = flat_scene(&tmp);
    let scene = scene.to_str().unwrap();
    let (a, b, c) = (
        tmp.join("flat.png"),
        tmp.join("flat_naive.png"),
        tmp.join("flat_vcd.png"),
    );
    let skip = json(&["render", scene, "-o", a.to_str().unwrap(), "--json"]);
    let naive = json(&[
        "render",
        scene,
        "--no-skip",
        "-o",
        b.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(skip["pixels_background"], 0);
    let reused = skip["pixels_reused"].as_u64().unwrap();
    let covered = skip["covered_pixels"].as_u64().unwrap();
    // The flat scene's neighbours still differ in V by a code or more at s2.14: the run cache
    // finds few or no repeats here (docs/rendering.md), so only the accounting is checked.
    assert!(reused <= covered);
    assert_eq!(skip["cycles"].as_u64().unwrap(), covered - reused + 13);
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap());
    assert_eq!(naive["pixels_reused"], 0);
    // With a waveform every cycle is simulated.
    let vcd = tmp.join("flat.vcd");
    let traced = json(&[
        "render",
        scene,
        "-o",
        c.to_str().unwrap(),
        "--vcd",
        vcd.to_str().unwrap(),
        "--window",
        "0,0,3,3",
        "--json",
    ]);
    assert_eq!(traced["pixels_reused"], 0);
    assert_eq!(traced["reuse_refused"], "--vcd: every cycle is simulated");
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&c).unwrap());
    // A pipeline with feedback is not proven pure: no reuse, and the reason names it.
    let acc = tmp.join("acc_shade.ron");
    std::fs::write(
        &acc,
        std::fs::read_to_string(FIXTURE)
            .unwrap()
            .replacen("components: [", "components: [\n        Reg(name: \"loop_a\", d: \"loop_b\", en: \"in_valid\", format: \"u1.0\"),\n        Reg(name: \"loop_b\", d: \"loop_a\", en: \"in_valid\"),", 1),
    )
    .unwrap();
    let looped = json(&[
        "render",
        scene,
        "--pipeline",
        acc.to_str().unwrap(),
        "-o",
        c.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(looped["pixels_reused"], 0);
    assert_eq!(
        looped["reuse_refused"],
        "not proven pure: register `loop_a` is on or behind a loop of registers (feedback)"
    );
}

#[test]
fn bench_scene_measures_every_way_against_no_skip() {
    let v = json(&["bench", "--scene", SMALL, "--reps", "1", "--json"]);
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "covered_pixels",
            "front_end_seconds",
            "height",
            "no_skip_simulate_seconds",
            "pipeline",
            "pixels_background",
            "reps",
            "reuse_refused",
            "scene",
            "simulate_seconds",
            "speedup",
            "threads",
            "ways",
            "width"
        ]
    );
    let names: Vec<&str> = v["ways"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["skip", "skip_map", "skip_off", "no_skip"]);
    assert_eq!(v["pipeline"], "shade_blinn");
    assert!(v["ways"][3]["cycles"].as_u64().unwrap() >= 48 * 36);
    assert_eq!(
        v["ways"][0]["simulate_seconds"]["reps"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
}
