//! Sharded runs: `--shard K/N` parts merged by `glint merge` give exactly the unsharded output
//! (stdout bytes, text and JSON, and every file written); merge refuses parts that do not belong
//! together, naming the file; GNU Parallel runs the parts.

mod common;

use common::{glint, ok, temp_dir};
use std::path::{Path, PathBuf};
use std::process::Output;

/// Runs `args` unsharded in `dir`, then as `n` shards written to part files, merges them in
/// reverse order, and returns (unsharded stdout, merged stdout, the part files).
fn sharded(dir: &Path, args: &[&str], n: usize) -> (String, String, Vec<PathBuf>) {
    let whole = ok(&glint(dir, args));
    let mut parts = Vec::new();
    for k in 1..=n {
        let shard = format!("{k}/{n}");
        let mut a = args.to_vec();
        a.extend(["--shard", &shard]);
        let part = dir.join(format!("part{k}.json"));
        std::fs::write(&part, ok(&glint(dir, &a))).unwrap();
        parts.push(part);
    }
    let mut merge: Vec<&str> = vec!["merge"];
    merge.extend(parts.iter().rev().map(|p| p.to_str().unwrap()));
    (whole, ok(&glint(dir, &merge)), parts)
}

fn n_values(to: u32) -> String {
    (0..=to)
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

fn fails(out: &Output) -> String {
    assert!(!out.status.success(), "succeeded");
    String::from_utf8(out.stderr.clone()).unwrap()
}

#[test]
fn accuracy_parts_merge_into_the_unsharded_report() {
    let dir = temp_dir("shard-accuracy");
    // fig2_paper is not monotonic, so violations are found and listed in sweep order; 41
    // values of n are 3 chunks of slices, so with 4 shards one part is empty.
    let ns = n_values(40);
    for format in [&["--json"][..], &[]] {
        let mut args = vec!["accuracy", "fig2_paper", "--n", &ns];
        args.extend(format);
        let (whole, merged, _) = sharded(&dir, &args, 4);
        assert_eq!(whole, merged);
    }
    let json: serde_json::Value = serde_json::from_str(&ok(&glint(
        &dir,
        &["accuracy", "fig2_paper", "--n", &ns, "--json"],
    )))
    .unwrap();
    assert!(json["monotonic_violations"].as_u64().unwrap() > 0);
    // A pipeline of one input: one chunk, the second part empty.
    let (whole, merged, _) = sharded(&dir, &["accuracy", "fig5_exp2", "--json"], 2);
    assert_eq!(whole, merged);
}

/// The render summary without its timings (measured, so different on every run).
fn untimed(json: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(json).unwrap();
    for key in [
        "seconds",
        "front_end_seconds",
        "simulate_seconds",
        "pixels_per_s",
    ] {
        v.as_object_mut().unwrap().remove(key).expect(key);
    }
    v
}

#[test]
fn render_parts_merge_into_the_same_images() {
    let dir = temp_dir("shard-render");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/render/small.ron");
    let files = ["hw.png", "ref.png", "err.png", "flip.png", "pixels.csv"];
    let args = [
        "render",
        scene,
        "-o",
        "hw.png",
        "--reference",
        "ref.png",
        "--error",
        "err.png",
        "--flip",
        "flip.png",
        "--inputs",
        "pixels.csv",
        "--json",
    ];
    let whole = ok(&glint(&dir, &args));
    let want: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    for f in files {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    // The small scene's covered pixels are 2 streams, one lockstep group of the lane engine
    // (the unit a shard takes): 3 parts, two of them empty.
    let (_, merged, parts) = sharded(&dir, &args, 3);
    let part: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&parts[0]).unwrap()).unwrap();
    assert_eq!(part["command"], "render");
    assert_eq!(part["units"], 1);
    assert_eq!(untimed(&whole), untimed(&merged));
    for (f, bytes) in files.iter().zip(&want) {
        assert_eq!(&std::fs::read(dir.join(f)).unwrap(), bytes, "{f}");
    }
}

#[test]
fn merge_refuses_parts_that_do_not_belong_together() {
    let dir = temp_dir("shard-refuse");
    let part = |name: &str, args: &[&str]| {
        let p = dir.join(name);
        std::fs::write(&p, ok(&glint(&dir, args))).unwrap();
        p.display().to_string()
    };
    let a1 = part("a1.json", &["accuracy", "fig5_exp2", "--shard", "1/2"]);
    let a2 = part("a2.json", &["accuracy", "fig5_exp2", "--shard", "2/2"]);
    let j2 = part(
        "j2.json",
        &["accuracy", "fig5_exp2", "--json", "--shard", "2/2"],
    );
    let b3 = part("b3.json", &["accuracy", "fig5_exp2", "--shard", "1/3"]);
    let merge = |files: &[&str]| {
        let mut args = vec!["merge"];
        args.extend(files);
        fails(&glint(&dir, &args))
    };
    let e = merge(&[&a1, &a1]);
    assert!(e.contains("a1.json: is shard 1/2, as is"), "{e}");
    let e = merge(&[&a2]);
    assert!(e.contains("shard 1/2 of `glint accuracy` missing"), "{e}");
    let e = merge(&[&a1, &j2]);
    assert!(
        e.contains("j2.json: was run with the arguments `fig5_exp2 --json`"),
        "{e}"
    );
    let e = merge(&[&a1, &b3]);
    assert!(e.contains("b3.json: is shard 1/3"), "{e}");
    let truncated = dir.join("cut.json");
    let text = std::fs::read_to_string(&a2).unwrap();
    std::fs::write(&truncated, &text[..text.len() / 2]).unwrap();
    let e = merge(&[&a1, truncated.to_str().unwrap()]);
    assert!(e.contains("cut.json: not a part file"), "{e}");
    // Both merge and the parts are fine: the merge prints the unsharded text.
    let whole = ok(&glint(&dir, &["accuracy", "fig5_exp2"]));
    assert_eq!(ok(&glint(&dir, &["merge", &a2, &a1])), whole);
    for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
        let out = glint(&dir, &["accuracy", "fig5_exp2", "--shard", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains("is not K/N"), "{bad}: {e}");
    }
    // Shading pipelines are measured in one run.
    let e = fails(&glint(&dir, &["accuracy", "shade_blinn", "--shard", "1/2"]));
    assert!(e.contains("shading pipeline"), "{e}");
}

#[test]
fn gnu_parallel_runs_the_parts() {
    let Some(parallel) = common::tool("parallel") else {
        return;
    };
    let dir = temp_dir("shard-parallel");
    let ns = n_values(40);
    let bin = env!("CARGO_BIN_EXE_glint");
    let out = std::process::Command::new(parallel)
        .current_dir(&dir)
        .args([
            "--will-cite",
            "--halt",
            "now,fail=1",
            &format!(
                "{bin} accuracy fig2_paper --n {ns} --json --shard {{}}/4 --part part{{}}.json"
            ),
            ":::",
            "1",
            "2",
            "3",
            "4",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let whole = ok(&glint(
        &dir,
        &["accuracy", "fig2_paper", "--n", &ns, "--json"],
    ));
    let merged = ok(&glint(
        &dir,
        &[
            "merge",
            "part1.json",
            "part2.json",
            "part3.json",
            "part4.json",
        ],
    ));
    assert_eq!(whole, merged);
}
