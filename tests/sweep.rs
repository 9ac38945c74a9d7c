//! `glint sweep`: each hardware point's figures are `glint accuracy`'s and `glint report`'s on the
//! same generated pipeline, the Pareto fronts are the non-dominated points, the output is the
//! same bytes on every run (without timing), plots are written, bad arguments are clear errors.

mod common;

use common::{glint, ok, temp_dir};
use glint::sweep::pareto;
use proptest::prelude::*;
use serde_json::Value;
use std::path::Path;

/// A few n, among them fig2_cosn's worst highlight (36) and the ends.
const N: &str = "0,1,36,200,1000";

fn json(out: &std::process::Output) -> Value {
    serde_json::from_str(&ok(out)).expect("one JSON object on stdout")
}

fn field(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

#[test]
fn hardware_figures_are_accuracy_and_report_on_the_generated_pipeline() {
    let dir = temp_dir("sweep-cross");
    let sweep = json(&glint(
        &dir,
        &[
            "sweep",
            "--space",
            "quick",
            "--n",
            N,
            "--no-timing",
            "--no-methods",
            "--json",
            "--write-pipelines",
            ".",
        ],
    ));
    let points = sweep["points"].as_array().unwrap();
    assert_eq!(points.len(), 3);
    for p in points {
        let file = format!("{}.ron", p["name"].as_str().unwrap());
        assert!(dir.join(&file).is_file(), "{file} not written");
        // On the reference simulator: the sweep's measurement runs on the kernel.
        let acc = json(&glint(
            &dir,
            &[
                "accuracy",
                &file,
                "--n",
                N,
                "--backend",
                "reference",
                "--json",
            ],
        ));
        for key in [
            "max_rel_err_highlight",
            "max_rel_err_visible",
            "max_abs_err",
        ] {
            assert_eq!(field(p, key), field(&acc, key), "{file}: {key}");
        }
        assert_eq!(
            field(p, "mean_abs_err"),
            field(&acc["over_reals"], "mean_abs_err"),
            "{file}: mean over the reals"
        );
        assert_eq!(
            p["monotonic_violations"], acc["monotonic_violations"],
            "{file}"
        );
        assert_eq!(p["rom_bits"], acc["rom_bits"], "{file}");
        let report = json(&glint(&dir, &["report", &file, "--no-yosys", "--json"]));
        assert_eq!(
            field(p, "gates_nand2"),
            field(&report, "gates_nand2"),
            "{file}"
        );
        assert_eq!(p["rom_bits"], report["rom_bits"], "{file}");
        assert_eq!(p["flip_flops"], report["flip_flops"], "{file}");
    }
    // The first quick design has fig2_cosn's parameters: the shipped pipeline's figures.
    let shipped = json(&glint(
        &dir,
        &[
            "accuracy",
            "fig2_cosn",
            "--n",
            N,
            "--backend",
            "reference",
            "--json",
        ],
    ));
    for key in [
        "max_rel_err_highlight",
        "max_rel_err_visible",
        "max_abs_err",
    ] {
        assert_eq!(
            field(&points[0], key),
            field(&shipped, key),
            "fig2_cosn: {key}"
        );
    }
    assert!(field(&points[0], "max_rel_err_highlight") > 0.01);
}

#[test]
fn json_shape_and_fronts_of_a_timed_sweep() {
    let dir = temp_dir("sweep-json");
    let out = glint(
        &dir,
        &[
            "sweep", "--space", "quick", "--n", N, "--rows", "4096", "--reps", "1", "--json",
        ],
    );
    assert!(out.status.success());
    let v = json(&out);
    assert_eq!(v["designs"], 3);
    assert_eq!(v["methods"], 10);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 13);
    for (i, p) in points.iter().enumerate() {
        assert_eq!(p["index"], i + 1);
        let hardware = p["kind"] == "hardware";
        assert_eq!(hardware, i < 3, "hardware first, then the methods");
        for key in [
            "max_rel_err_highlight",
            "max_rel_err_visible",
            "max_abs_err",
        ] {
            assert!(field(p, key) >= 0.0, "{key}");
        }
        assert!(field(p, "ns_per_result") > 0.0);
        assert_eq!(p["gates_nand2"].is_number(), hardware);
        assert_eq!(p["rom_bits"].is_number(), hardware);
        assert_eq!(p["design"].is_object(), hardware);
        assert_eq!(p["method"].is_string(), !hardware);
    }
    // powf in f32 is within a few single-precision ulps; Schlick is not.
    let by_name = |name: &str| points.iter().find(|p| p["name"] == name).unwrap();
    assert!(field(by_name("powf"), "max_rel_err_highlight") < 1e-6);
    assert!(field(by_name("schlick"), "max_rel_err_highlight") > 0.01);
    // The fronts listed are the points flagged, and they are the non-dominated points.
    for (front, flag, cost) in [
        ("error_vs_gates", "front_error_vs_gates", "gates_nand2"),
        ("error_vs_time", "front_error_vs_time", "ns_per_result"),
    ] {
        let listed: Vec<u64> = v["fronts"][front]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i.as_u64().unwrap())
            .collect();
        let mut flagged: Vec<u64> = points
            .iter()
            .filter(|p| p[flag] == true)
            .map(|p| p["index"].as_u64().unwrap())
            .collect();
        let mut sorted = listed.clone();
        sorted.sort_unstable();
        flagged.sort_unstable();
        assert_eq!(sorted, flagged, "{front}");
        assert!(!listed.is_empty(), "{front} is empty");
        let measures: Vec<(f64, f64)> = points
            .iter()
            .map(|p| {
                let c = p[cost].as_f64().unwrap_or(f64::NAN);
                (field(p, "max_rel_err_highlight"), c)
            })
            .collect();
        let front_flags: Vec<bool> = points.iter().map(|p| p[flag] == true).collect();
        assert_eq!(pareto(&measures), front_flags, "{front}");
        check_front(&measures, &front_flags);
    }
}

/// No point on the front is dominated; every point off it (with both measures) is.
fn check_front(points: &[(f64, f64)], front: &[bool]) {
    let dominates = |(c, d): (f64, f64), (a, b): (f64, f64)| c <= a && d <= b && (c < a || d < b);
    for (i, &p) in points.iter().enumerate() {
        let dominated = points.iter().any(|&q| dominates(q, p));
        let measured = !p.0.is_nan() && !p.1.is_nan();
        assert_eq!(front[i], measured && !dominated, "point {i} {p:?}");
    }
}

proptest! {
    #[test]
    fn pareto_front_is_the_non_dominated_points(
        // Few distinct values, so that ties and equal points are common.
        points in prop::collection::vec(
            (0u8..6, 0u8..6, prop::bool::weighted(0.05)),
            0..40,
        )
    ) {
        let points: Vec<(f64, f64)> = points
            .iter()
            .map(|&(e, c, nan)| (if nan { f64::NAN } else { e as f64 / 100.0 }, c as f64 * 10.0))
            .collect();
        let front = pareto(&points);
        prop_assert_eq!(front.len(), points.len());
        check_front(&points, &front);
        // The best error and the lowest cost are on the front, whenever something is measured.
        if let Some(best) = points
            .iter()
            .enumerate()
            .filter(|(_, p)| !p.0.is_nan())
            .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0).then(a.1 .1.total_cmp(&b.1 .1)))
        {
            prop_assert!(front[best.0]);
        }
    }
}

#[test]
fn untimed_output_is_the_same_bytes_on_every_run_and_thread_count() {
    let dir = temp_dir("sweep-determinism");
    let args = [
        "sweep",
        "--space",
        "quick",
        "--n",
        "1,36,1000",
        "--no-timing",
    ];
    let run = |threads: &str, json: bool| {
        let mut args = args.to_vec();
        if json {
            args.push("--json");
        }
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
            .args(&args)
            .current_dir(&dir)
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        ok(&out)
    };
    for json in [false, true] {
        let first = run("2", json);
        assert_eq!(first, run("2", json), "two runs differ (json: {json})");
        assert_eq!(first, run("1", json), "one thread differs (json: {json})");
    }
    let text = run("2", false);
    assert!(text.contains("Pareto front, error against gates"));
    assert!(
        !text.contains("ns/result"),
        "no run-time column when untimed"
    );
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap();
    assert!(
        bytes.len() > 10_000,
        "{} is {} bytes",
        path.display(),
        bytes.len()
    );
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
}

fn assert_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(
        text.trim_start().starts_with("<svg"),
        "{}",
        &text[..60.min(text.len())]
    );
    assert!(text.trim_end().ends_with("</svg>"));
    assert!(text.contains("Pareto front") && text.contains("gates"));
}

#[test]
fn plots_are_written_as_png_and_svg() {
    let dir = temp_dir("sweep-plot");
    for (file, check) in [
        ("front.png", assert_png as fn(&Path)),
        ("front.svg", assert_svg as fn(&Path)),
    ] {
        let out = glint(
            &dir,
            &[
                "sweep", "--space", "quick", "--n", "1,36", "--rows", "1024", "--reps", "1",
                "--plot", file,
            ],
        );
        let text = ok(&out);
        assert!(text.contains(&format!("wrote {file}")), "{text}");
        check(&dir.join(file));
    }
    // Untimed, the run-time panel is empty but the file is still a plot.
    let out = glint(
        &dir,
        &[
            "sweep",
            "--space",
            "quick",
            "--n",
            "1",
            "--no-timing",
            "--plot",
            "untimed.svg",
        ],
    );
    ok(&out);
    assert_svg(&dir.join("untimed.svg"));
    // Nothing but the plots: no temporary file left beside them.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["front.png", "front.svg", "untimed.svg"]);
}

/// Runs a command that must fail: non-zero exit, nothing on stdout, the message on stderr.
fn fails(dir: &Path, args: &[&str], message: &str) {
    let out = glint(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(
        out.stdout.is_empty(),
        "{args:?} printed {:?}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(stderr.contains(message), "{args:?}: {stderr}");
}

#[test]
fn bad_arguments_are_clear_errors_before_any_work() {
    let dir = temp_dir("sweep-bad");
    std::fs::write(dir.join("empty.ron"), "[]").unwrap();
    std::fs::write(dir.join("broken.ron"), "[(cos_frac: 15, log: Nope)]").unwrap();
    std::fs::write(
        dir.join("wide.ron"),
        "[(cos_frac: 30, log: Ratio(addr_bits: 8, width: 15), exp2: Shipped(\"fig5_exp2\"), round: HalfUp)]",
    )
    .unwrap();
    std::fs::write(
        dir.join("block.ron"),
        "[(cos_frac: 15, log: Ratio(addr_bits: 8, width: 15), exp2: Shipped(\"fig2_cosn\"), round: HalfUp)]",
    )
    .unwrap();
    let started = std::time::Instant::now();
    fails(
        &dir,
        &["sweep", "--plot", "missing/front.png"],
        "does not exist",
    );
    fails(&dir, &["sweep", "--plot", "front.txt"], ".png or .svg");
    fails(
        &dir,
        &["sweep", "--write-pipelines", "empty.ron/sub"],
        "empty.ron/sub: cannot create the folder",
    );
    fails(&dir, &["sweep", "--n", "1,2000"], "n must be 0 to 1000");
    fails(
        &dir,
        &["sweep", "--n", "1", "--exhaustive"],
        "cannot be used with",
    );
    fails(&dir, &["sweep", "--reps", "0"], "--reps");
    fails(&dir, &["sweep", "--rows", "3"], "--rows");
    fails(
        &dir,
        &["sweep", "--rows", "20000000"],
        "at most 16777216 rows",
    );
    fails(&dir, &["sweep", "--space", "nowhere.ron"], "nowhere.ron");
    fails(&dir, &["sweep", "--space", "empty.ron"], "no design");
    fails(&dir, &["sweep", "--space", "broken.ron"], "broken.ron:1:");
    fails(
        &dir,
        &["sweep", "--space", "wide.ron"],
        "fraction bits must be 8 to 20",
    );
    fails(&dir, &["sweep", "--space", "block.ron"], "not a 2^x block");
    fails(&dir, &["sweep", "--frobnicate"], "--frobnicate");
    // Each failed before measuring anything.
    assert!(started.elapsed().as_secs() < 20, "{:?}", started.elapsed());
    let help = ok(&glint(&dir, &["sweep", "--help"]));
    for flag in [
        "--space",
        "--n",
        "--exhaustive",
        "--no-timing",
        "--plot",
        "--json",
    ] {
        assert!(help.contains(flag), "--help lacks {flag}");
    }
    assert!(
        std::fs::read_dir(&dir).unwrap().count() == 4,
        "a failed run wrote a file"
    );
}
