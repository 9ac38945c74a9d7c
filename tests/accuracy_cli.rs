//! `glint accuracy` from the outside: one JSON object with the figures, the same bytes on every
//! run and thread count, plots written whole, and clear errors.

mod common;

use std::process::{Command, Output};

fn glint(args: &[&str], threads: Option<&str>) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_glint"));
    command.args(args);
    if let Some(t) = threads {
        command.env("RAYON_NUM_THREADS", t);
    }
    command.output().expect("glint runs")
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = glint(args, None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

fn temp_dir(name: &str) -> common::Scratch {
    common::temp_dir(&format!("accuracy-{name}"))
}

#[test]
fn json_has_the_figures() {
    let v = json(&["accuracy", "fig5_exp2", "--json"]);
    for key in [
        "max_rel_err_highlight",
        "max_rel_err_visible",
        "max_abs_err",
        "mean_abs_err",
    ] {
        assert!(v[key].as_f64().is_some(), "{key} in {v}");
    }
    assert_eq!(v["monotonic_violations"], 0);
    assert_eq!(v["exhaustive"], true);
    assert_eq!(v["evaluations"], 32769);
    assert!((v["max_rel_err_visible"].as_f64().unwrap() - 0.047_254_226_855).abs() < 1e-11);
    assert_eq!(v["violations"].as_array().unwrap().len(), 0);
    assert!(
        v["at_codes"]["max_rel_err_highlight"].as_f64().unwrap()
            <= v["max_rel_err_highlight"].as_f64().unwrap()
    );
}

#[test]
fn restricted_n_and_worst_inputs() {
    let v = json(&["accuracy", "fig2_onepct", "--n", "998,1000", "--json"]);
    assert_eq!(v["evaluations"], 2 * 65537);
    assert!((v["max_rel_err_highlight"].as_f64().unwrap() - 0.008_393_172_563).abs() < 1e-11);
    assert_eq!(v["monotonic_violations"], 0);
    assert_eq!(v["over_reals"]["worst_highlight"]["inputs"]["n"], 1000.0);
    assert_eq!(v["rom_bits"], 3855);
    assert_eq!(v["worst_slices"][0]["outer"], 1000.0);
    assert_eq!(v["worst_slices"][1]["outer"], 998.0);
}

#[test]
fn same_bytes_whatever_the_thread_count() {
    let args = ["accuracy", "fig2_cosn", "--n", "1,36,37,500", "--json"];
    let one = glint(&args, Some("1"));
    let two = glint(&args, Some("2"));
    let again = glint(&args, Some("2"));
    assert!(one.status.success());
    assert_eq!(one.stdout, two.stdout);
    assert_eq!(two.stdout, again.stdout);
    let table = glint(&["accuracy", "fig2_cosn", "--n", "1,36"], None);
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(text.contains("max rel err, cos^n >= 0.75"), "{text}");
    assert!(
        text.contains("3.8185 % at cos=0.9922027587890625 n=36"),
        "{text}"
    );
}

#[test]
fn plots_are_written_whole() {
    let dir = temp_dir("plots");
    let out = glint(
        &[
            "accuracy",
            "fig2_cosn",
            "--n",
            "1,10,50,200,1000",
            "--plot",
            dir.to_str().unwrap(),
        ],
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let stems = [
        "cosn_error_heatmap",
        "cosn_error_vs_angle",
        "cosn_error_vs_n",
        "cosn_highlight_profile",
        "exp2_error_fig3",
        "exp2_error_fig4",
    ];
    let want: Vec<String> = stems
        .iter()
        .flat_map(|s| [format!("{s}.png"), format!("{s}.svg")])
        .collect();
    assert_eq!(names, want, "no temporary files are left");
    for stem in stems {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let info = decoder.read_info().unwrap();
        assert_eq!((info.info().width, info.info().height), (1400, 900));
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{stem}"
        );
    }
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("cosn_error_heatmap.png"));
    std::fs::remove_dir_all(&dir).unwrap();

    // A 2^x pipeline gets its own error over every x code.
    let dir = temp_dir("plots-exp2");
    let out = glint(
        &["accuracy", "exp2_rangered", "--plot", dir.to_str().unwrap()],
        None,
    );
    assert!(out.status.success());
    assert!(dir.join("pipeline_exp2_error.png").is_file());
    assert!(!dir.join("cosn_error_heatmap.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_requests_fail_clearly() {
    // A plot folder is created when missing; one that cannot be (under a file) is an error.
    let unwritable = glint(
        &["accuracy", "fig5_exp2", "--plot", "Cargo.toml/plots"],
        None,
    );
    assert!(!unwritable.status.success());
    assert!(unwritable.stdout.is_empty());
    let err = String::from_utf8(unwritable.stderr).unwrap();
    assert!(
        err.contains("Cargo.toml/plots: cannot create the folder"),
        "{err}"
    );

    let bad_n = glint(&["accuracy", "fig2_cosn", "--n", "2.5"], None);
    assert!(!bad_n.status.success());
    let err = String::from_utf8(bad_n.stderr).unwrap();
    assert!(err.contains("2.5 is not a code of input `n`"), "{err}");

    let no_such = glint(&["accuracy", "no_such_pipeline"], None);
    assert!(!no_such.status.success());
}
