//! `glint sim` on both backends and `glint bench`, run as a user runs them: the kernel (the
//! default) and the reference give the same results table, the same cycle numbers through
//! bubbles and the same waveform bytes; `--vcd-signals` filters; `glint bench --json` reports
//! every rate.

mod common;

use common::{glint, ok, temp_dir};

/// A stimulus with single bubbles, long stretches of bubbles (some repeating the last row,
/// some with other values), and a stretch at the end.
fn bubbly_csv() -> String {
    let mut text = String::from("cos,n,valid\n");
    for i in 0..400u32 {
        let cos = f64::from(i * 37 % 1000) / 1000.0;
        let n = i * 13 % 1001;
        let valid = match i {
            40..=139 | 200..=202 | 390..=399 => 0,
            _ if i % 9 == 4 => 0,
            _ => 1,
        };
        let (cos, n) = if (60..=99).contains(&i) {
            (0.5, 7)
        } else {
            (cos, n)
        };
        text.push_str(&format!("{cos},{n},{valid}\n"));
    }
    text
}

#[test]
fn both_backends_give_the_same_results_cycles_and_waveforms_through_bubbles() {
    let dir = temp_dir("kernel-cli-bubbles");
    std::fs::write(dir.join("s.csv"), bubbly_csv()).unwrap();
    let run = |backend: &str, vcd: Option<&str>| {
        let out_csv = format!("{backend}.csv");
        let mut args = vec![
            "sim",
            "--stimulus",
            "s.csv",
            "--json",
            "--out",
            &out_csv,
            "--backend",
            backend,
        ];
        match vcd {
            Some(v) => args.extend(["--vcd", v]),
            None => args.push("--no-vcd"),
        }
        let mut json: serde_json::Value = serde_json::from_str(&ok(&glint(&dir, &args))).unwrap();
        assert_eq!(json["backend"], backend);
        let obj = json.as_object_mut().unwrap();
        obj.remove("backend");
        obj.remove("csv");
        obj.remove("vcd");
        (json, std::fs::read(dir.join(&out_csv)).unwrap())
    };
    let (ref_json, ref_csv) = run("reference", Some("r.vcd"));
    let (kernel_json, kernel_csv) = run("kernel", Some("k.vcd"));
    let (untraced_json, untraced_csv) = run("kernel", None);
    assert_eq!(ref_json, kernel_json);
    assert_eq!(
        ref_json, untraced_json,
        "stretches skipped without a waveform"
    );
    assert_eq!(ref_csv, kernel_csv);
    assert_eq!(ref_csv, untraced_csv);
    assert_eq!(
        std::fs::read(dir.join("r.vcd")).unwrap(),
        std::fs::read(dir.join("k.vcd")).unwrap()
    );
    // one cycle per row; the trailing bubbles leave nothing to drain
    assert_eq!(ref_json["cycles"], 400);
    assert!(ref_json["results"].as_u64().unwrap() < 400);
    // the default backend is the kernel
    let default: serde_json::Value = serde_json::from_str(&ok(&glint(
        &dir,
        &["sim", "--random", "50", "--no-vcd", "--json"],
    )))
    .unwrap();
    assert_eq!(default["backend"], "kernel");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vcd_signals_filters_the_waveform_and_rejects_a_pattern_matching_nothing() {
    let dir = temp_dir("kernel-cli-filter");
    ok(&glint(
        &dir,
        &["sim", "--random", "100", "--vcd", "all.vcd"],
    ));
    ok(&glint(
        &dir,
        &[
            "sim",
            "--random",
            "100",
            "--vcd",
            "some.vcd",
            "--vcd-signals",
            "exp2.*",
        ],
    ));
    let all = std::fs::read_to_string(dir.join("all.vcd")).unwrap();
    let some = std::fs::read_to_string(dir.join("some.vcd")).unwrap();
    assert!(some.len() < all.len() / 2);
    assert!(
        some.contains("$scope module exp2 $end") && !some.contains("$scope module rom_fine $end")
    );
    assert!(dir.join("all.gtkw").is_file() && !dir.join("some.gtkw").exists());
    let out = glint(
        &dir,
        &[
            "sim",
            "--random",
            "10",
            "--vcd",
            "none.vcd",
            "--vcd-signals",
            "zzz",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("matches no signal"), "{err}");
    assert!(!dir.join("none.vcd").exists(), "no half-written waveform");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_reports_every_rate_as_json() {
    let dir = temp_dir("kernel-cli-bench");
    let out = glint(
        &dir,
        &[
            "bench",
            "fig5_exp2",
            "--rows",
            "20000",
            "--reps",
            "3",
            "--json",
        ],
    );
    let text = ok(&out);
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "cycles_per_s",
        "batch_results_per_s",
        "batch_results_per_s_one_thread",
        "lane_results_per_s",
        "lane_results_per_s_one_thread",
        "vcd_cycles_per_s",
        "vcd_bytes_per_cycle",
        "functional_results_per_s",
        "plain_results_per_s",
        "reference_cycles_per_s",
    ] {
        assert!(
            json[key].as_f64().is_some_and(|v| v > 0.0),
            "{key}: {}",
            json[key]
        );
    }
    assert!(json["verilator_cycles_per_s"].is_null());
    // Exactly the keys docs/json.md lists, at the top, in `ratios` and in `measurements`.
    let keys =
        |v: &serde_json::Value| -> Vec<String> { v.as_object().unwrap().keys().cloned().collect() };
    let sorted = |list: &[&str]| {
        let mut list: Vec<String> = list.iter().map(|k| k.to_string()).collect();
        list.sort();
        list
    };
    assert_eq!(
        keys(&json),
        sorted(&[
            "pipeline",
            "rows",
            "reps",
            "threads",
            "lanes",
            "backend",
            "jit_compile_ms",
            "cycles_per_s",
            "end_to_end_rows_per_s",
            "end_to_end_csv_rows_per_s",
            "batch_results_per_s",
            "batch_results_per_s_one_thread",
            "lane_results_per_s",
            "lane_results_per_s_one_thread",
            "vcd_cycles_per_s",
            "vcd_bytes_per_cycle",
            "vcd_registers_cycles_per_s",
            "vcd_registers_bytes_per_cycle",
            "fst_cycles_per_s",
            "fst_bytes_per_cycle",
            "vcd_file_cycles_per_s",
            "fst_file_cycles_per_s",
            "functional_results_per_s",
            "functional_results_per_s_one_thread",
            "plain_results_per_s",
            "plain_results_per_s_one_thread",
            "reference_cycles_per_s",
            "verilator_cycles_per_s",
            "verilator_vcd_cycles_per_s",
            "verilator_vcd_bytes_per_cycle",
            "verilator",
            "baselines",
            "ratios",
            "measurements",
        ])
    );
    assert_eq!(
        keys(&json["ratios"]),
        sorted(&[
            "single_lane_vs_reference",
            "end_to_end_vs_single_lane",
            "lanes_vs_single_lane",
            "vcd_vs_no_vcd",
            "fst_vs_vcd",
            "fst_bytes_vs_vcd",
            "fst_file_vs_vcd_file",
            "lanes_vs_ceiling",
            "lanes_vs_ceiling_one_thread",
            "batch_vs_ceiling",
            "batch_vs_ceiling_one_thread",
            "ceiling",
            "single_lane_vs_verilator",
            "lanes_vs_verilator",
            "lanes_one_thread_vs_verilator",
            "vcd_vs_verilator_vcd",
            "vcd_bytes_vs_verilator",
            "vcd_registers_vs_verilator_vcd",
            "vcd_registers_bytes_vs_verilator",
        ])
    );
    assert_eq!(
        keys(&json["measurements"]),
        sorted(&[
            "cycles_per_s",
            "end_to_end_rows_per_s",
            "end_to_end_csv_rows_per_s",
            "batch_results_per_s",
            "batch_results_per_s_one_thread",
            "lane_results_per_s",
            "lane_results_per_s_one_thread",
            "vcd_cycles_per_s",
            "vcd_registers_cycles_per_s",
            "fst_cycles_per_s",
            "vcd_file_cycles_per_s",
            "fst_file_cycles_per_s",
            "functional_results_per_s",
            "plain_results_per_s",
        ])
    );
    assert_eq!(
        keys(&json["baselines"][0]),
        sorted(&["name", "cycles_per_s"])
    );
    assert_eq!(
        keys(&json["baselines"][0]["cycles_per_s"]),
        sorted(&["median", "reps"])
    );
    assert_eq!(
        json["measurements"]["cycles_per_s"]["reps"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    // A speed's ratio is the median of its rounds' ratios: repetition k of each side was timed
    // in round k.
    let reps = |v: &serde_json::Value| -> Vec<f64> {
        v["reps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let mut rounds: Vec<f64> = reps(&json["measurements"]["cycles_per_s"])
        .iter()
        .zip(reps(&json["baselines"][0]["cycles_per_s"]))
        .map(|(kernel, reference)| kernel / reference)
        .collect();
    rounds.sort_by(f64::total_cmp);
    let ratio = json["ratios"]["single_lane_vs_reference"].as_f64().unwrap();
    assert!(
        (ratio - rounds[1]).abs() <= 1e-9 * rounds[1],
        "{ratio} {rounds:?}"
    );
    // a pipeline with no hand-written function still has the functional ceiling
    let small = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/good/small.ron");
    let table = ok(&glint(
        &dir,
        &["bench", small, "--rows", "2000", "--reps", "1"],
    ));
    assert!(
        table.contains("functional evaluator") && !table.contains("plain Rust function"),
        "{table}"
    );
    let bad = glint(&dir, &["bench", "--rows", "3"]);
    assert_eq!(bad.status.code(), Some(1));
    std::fs::remove_dir_all(&dir).unwrap();
}
