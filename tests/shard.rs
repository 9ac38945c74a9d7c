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

/// Runs `args` (glint's arguments, none of them special to the shell) as `n` parts with GNU
/// Parallel in `dir`, each a separate process writing `part{K}.json`, and merges the parts in
/// reverse order; the merge's run. Parallel's own exit status is 0: a part's run exits 0
/// whatever its checks find.
fn through_parallel(parallel: &Path, dir: &Path, args: &[&str], n: usize) -> Output {
    for a in args {
        assert!(
            a.chars()
                .all(|c| c.is_ascii_alphanumeric() || ",._-/".contains(c)),
            "{a}"
        );
    }
    let command = format!(
        "{} {} --shard {{}}/{n} --part part{{}}.json",
        env!("CARGO_BIN_EXE_glint"),
        args.join(" ")
    );
    let mut run = std::process::Command::new(parallel);
    run.current_dir(dir)
        .args(["--will-cite", "--halt", "now,fail=1", &command, ":::"]);
    run.args((1..=n).map(|k| k.to_string()));
    let out = run.output().unwrap();
    assert!(
        out.status.success(),
        "parallel: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let parts: Vec<String> = (1..=n).rev().map(|k| format!("part{k}.json")).collect();
    let mut merge = vec!["merge"];
    merge.extend(parts.iter().map(String::as_str));
    let merged = glint(dir, &merge);
    for part in &parts {
        std::fs::remove_file(dir.join(part)).unwrap();
    }
    merged
}

/// The merge printed exactly the unsharded run's bytes and exits with its status.
fn same_run(what: &str, whole: &Output, merged: &Output) {
    assert_eq!(
        String::from_utf8_lossy(&merged.stdout),
        String::from_utf8_lossy(&whole.stdout),
        "{what}: stdout"
    );
    assert_eq!(
        String::from_utf8_lossy(&merged.stderr),
        String::from_utf8_lossy(&whole.stderr),
        "{what}: stderr"
    );
    assert_eq!(merged.status.code(), whole.status.code(), "{what}: status");
}

#[test]
fn gnu_parallel_runs_the_parts() {
    let Some(parallel) = common::tool("parallel") else {
        return;
    };
    let dir = temp_dir("shard-parallel");
    let ns = n_values(40);
    let args = ["accuracy", "fig2_paper", "--n", &ns, "--json"];
    let whole = glint(&dir, &args);
    ok(&whole);
    same_run(
        "accuracy",
        &whole,
        &through_parallel(&parallel, &dir, &args, 4),
    );
}

#[test]
fn gnu_parallel_runs_stress_and_sweep_parts() {
    let Some(parallel) = common::tool("parallel") else {
        return;
    };
    let dir = temp_dir("shard-parallel-stress-sweep");
    // fig2_paper fails its checks, so both the unsharded run and the merge exit non-zero; 41
    // values of n are 3 chunks, so the fourth part is empty.
    let ns = n_values(40);
    let stress = [
        "stress",
        "fig2_paper",
        "--n",
        &ns,
        "--limit",
        "20000",
        "--no-widths",
        "--json",
    ];
    let whole = glint(&dir, &stress);
    assert_eq!(whole.status.code(), Some(1), "fig2_paper fails its checks");
    same_run(
        "stress",
        &whole,
        &through_parallel(&parallel, &dir, &stress, 4),
    );
    // The width search runs in the merge.
    let stress = ["stress", "fig5_exp2", "--limit", "2000"];
    let whole = glint(&dir, &stress);
    ok(&whole);
    same_run(
        "stress with widths",
        &whole,
        &through_parallel(&parallel, &dir, &stress, 2),
    );
    // The sweep's files are written by the merge, byte for byte the unsharded run's.
    let sweep = [
        "sweep",
        "--space",
        "quick",
        "--n",
        "1",
        "--no-timing",
        "--json",
        "--plot",
        "sweep.svg",
        "--write-pipelines",
        "pipes",
    ];
    let whole = glint(&dir, &sweep);
    ok(&whole);
    let want = take_sweep_files(&dir);
    let merged = through_parallel(&parallel, &dir, &sweep, 3);
    same_run("sweep", &whole, &merged);
    assert_eq!(take_sweep_files(&dir), want, "the sweep's files");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs `args` unsharded in `dir` once, then, for each N of `counts`, as N shards written to
/// part files merged in reverse order; asserts that the merge prints the same bytes and exits
/// with the same status as the unsharded run (which may fail: stress exits non-zero when a
/// check fails), and returns the unsharded run's stdout.
fn same_for_every_count(dir: &Path, args: &[&str], counts: &[usize]) -> String {
    let whole = glint(dir, args);
    for &n in counts {
        let mut parts = Vec::new();
        for k in 1..=n {
            let shard = format!("{k}/{n}");
            let part = dir.join(format!("part{k}of{n}.json"));
            let mut a = args.to_vec();
            a.extend(["--shard", &shard, "--part", part.to_str().unwrap()]);
            // A part is written whatever the checks find: only the merge fails.
            assert_eq!(ok(&glint(dir, &a)), "", "{shard}: the part goes to --part");
            parts.push(part);
        }
        let mut merge: Vec<&str> = vec!["merge"];
        merge.extend(parts.iter().rev().map(|p| p.to_str().unwrap()));
        let merged = glint(dir, &merge);
        assert_eq!(
            String::from_utf8_lossy(&merged.stdout),
            String::from_utf8_lossy(&whole.stdout),
            "{args:?} in {n} parts"
        );
        assert_eq!(merged.status.code(), whole.status.code(), "{args:?}, {n}");
        assert_eq!(
            String::from_utf8_lossy(&merged.stderr),
            String::from_utf8_lossy(&whole.stderr),
            "{args:?}, {n}"
        );
    }
    String::from_utf8(whole.stdout).unwrap()
}

#[test]
fn stress_parts_merge_into_the_unsharded_report() {
    let dir = temp_dir("shard-stress");
    // 41 values of n are 3 chunks of slices (the unit a shard takes), so 4 parts leave one
    // empty. fig2_paper misses fixed points and is not monotonic, so violations are listed in
    // sweep order and both runs exit non-zero; its saturations name a first row.
    let ns = n_values(40);
    let base = [
        "stress",
        "fig2_paper",
        "--n",
        &ns,
        "--limit",
        "20000",
        "--no-widths",
    ];
    for format in [&["--json"][..], &[]] {
        let mut args = base.to_vec();
        args.extend(format);
        same_for_every_count(&dir, &args, &[1, 2, 3, 4]);
    }
    let mut args = base.to_vec();
    args.push("--json");
    let json: serde_json::Value =
        serde_json::from_str(&String::from_utf8(glint(&dir, &args).stdout).unwrap()).unwrap();
    assert!(json["fixed_point_violations"].as_u64().unwrap() > 0);
    assert!(json["monotonic_violations"].as_u64().unwrap() > 0);
    assert!(json["saturations"].as_u64().unwrap() > 0);
    assert!(json["signals"]
        .as_array()
        .unwrap()
        .iter()
        .any(|s| !s["first_event"].is_null()));
    assert_eq!(json["passed"], false);
    // The width search runs in the merge, on the merged report: one input, one chunk.
    let json = same_for_every_count(
        &dir,
        &["stress", "fig5_exp2", "--limit", "2000", "--json"],
        &[2],
    );
    let json: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(json["widths"]["designs"].as_u64().unwrap() > 1, "{json}");
    assert_eq!(json["passed"], true);
}

/// The files `glint sweep --plot sweep.svg --write-pipelines pipes` writes, read and removed.
fn take_sweep_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = vec![dir.join("sweep.svg")];
    let mut pipes: Vec<PathBuf> = std::fs::read_dir(dir.join("pipes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    pipes.sort();
    files.extend(pipes);
    let out = files
        .iter()
        .map(|f| (f.display().to_string(), std::fs::read(f).unwrap()))
        .collect();
    for f in files {
        std::fs::remove_file(f).unwrap();
    }
    out
}

#[test]
fn sweep_parts_merge_into_the_unsharded_report() {
    let dir = temp_dir("shard-sweep");
    // The quick space's 3 designs and the 10 methods are 13 points (the unit a shard takes).
    let base = ["sweep", "--space", "quick", "--n", "1", "--no-timing"];
    same_for_every_count(&dir, &base, &[1, 2, 3, 14]);
    let mut args = base.to_vec();
    args.extend([
        "--json",
        "--plot",
        "sweep.svg",
        "--write-pipelines",
        "pipes",
    ]);
    let whole = ok(&glint(&dir, &args));
    let want = take_sweep_files(&dir);
    assert_eq!(want.len(), 4);
    for n in [1, 2, 3, 14] {
        let (_, merged, _) = sharded(&dir, &args, n);
        assert_eq!(merged, whole, "{n} parts");
        assert_eq!(take_sweep_files(&dir), want, "{n} parts");
    }
    let json: serde_json::Value = serde_json::from_str(&whole).unwrap();
    assert_eq!(json["points"].as_array().unwrap().len(), 13);
}

/// A sweep's JSON without what timing measures.
fn untimed_sweep(json: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(json).unwrap();
    for p in v["points"].as_array_mut().unwrap() {
        let p = p.as_object_mut().unwrap();
        for key in [
            "ns_per_result",
            "ns_per_result_reps",
            "functional_ns_per_result",
            "front_error_vs_time",
        ] {
            assert!(p.remove(key).is_some(), "{key}");
        }
    }
    v["fronts"]
        .as_object_mut()
        .unwrap()
        .remove("error_vs_time")
        .unwrap();
    v
}

#[test]
fn a_timed_sweep_is_timed_by_the_merge() {
    let dir = temp_dir("shard-sweep-timed");
    let args = [
        "sweep",
        "--space",
        "quick",
        "--n",
        "1",
        "--no-methods",
        "--rows",
        "256",
        "--reps",
        "1",
        "--json",
    ];
    let (whole, merged, parts) = sharded(&dir, &args, 2);
    assert_eq!(untimed_sweep(&whole), untimed_sweep(&merged));
    let merged: serde_json::Value = serde_json::from_str(&merged).unwrap();
    for p in merged["points"].as_array().unwrap() {
        assert!(p["ns_per_result"].as_f64().unwrap() > 0.0, "{p}");
    }
    // The parts hold no run time.
    let part = std::fs::read_to_string(&parts[0]).unwrap();
    assert!(
        !part.contains("ns_per_result") && !part.contains("median"),
        "{part}"
    );
}

#[test]
fn merge_refuses_stress_and_sweep_parts_that_do_not_belong_together() {
    let dir = temp_dir("shard-refuse-stress-sweep");
    let part = |name: &str, args: &[&str]| {
        let p = dir.join(name);
        std::fs::write(&p, ok(&glint(&dir, args))).unwrap();
        p.display().to_string()
    };
    let ns = "0,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,36";
    let stress = |extra: &[&str], shard: &str| {
        let mut a = vec![
            "stress",
            "fig2_cosn",
            "--n",
            ns,
            "--limit",
            "2000",
            "--no-widths",
        ];
        a.extend(extra);
        a.extend(["--shard", shard]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let s = |name: &str, extra: &[&str], shard: &str| {
        let a = stress(extra, shard);
        part(name, &a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let s1 = s("s1.json", &[], "1/2");
    let s2 = s("s2.json", &[], "2/2");
    let j2 = s("j2.json", &["--json"], "2/2");
    let t3 = s("t3.json", &[], "3/3");
    let space = dir.join("space.ron");
    let quick = "(cos_frac: 15, log: Split(fine_octave: 7, coarse_bits: 9, fine_width: 12, coarse_width: 16), exp2: Shipped(\"fig5_exp2\"), round: HalfUp)";
    std::fs::write(&space, format!("[{quick}]")).unwrap();
    let sweep = |shard: &'static str| {
        vec![
            "sweep",
            "--space",
            "space.ron",
            "--n",
            "1",
            "--no-timing",
            "--no-methods",
            "--shard",
            shard,
        ]
    };
    let w1 = part("w1.json", &sweep("1/2"));
    let w2 = part("w2.json", &sweep("2/2"));
    let merge = |files: &[&str]| {
        let mut args = vec!["merge"];
        args.extend(files);
        fails(&glint(&dir, &args))
    };
    let e = merge(&[&s1, &w2]);
    assert!(
        e.contains("w2.json: is a part of `glint sweep`") && e.contains("of `glint stress`"),
        "{e}"
    );
    let e = merge(&[&s1, &s1]);
    assert!(e.contains("s1.json: is shard 1/2, as is"), "{e}");
    let e = merge(&[&s2]);
    assert!(e.contains("shard 1/2 of `glint stress` missing"), "{e}");
    let e = merge(&[&s1, &j2]);
    assert!(e.contains("j2.json: was run with the arguments"), "{e}");
    let e = merge(&[&s1, &t3]);
    assert!(e.contains("t3.json: is shard 3/3"), "{e}");
    let cut = dir.join("cut.json");
    let text = std::fs::read_to_string(&s2).unwrap();
    std::fs::write(&cut, &text[..text.len() - 20]).unwrap();
    let e = merge(&[&s1, cut.to_str().unwrap()]);
    assert!(e.contains("cut.json: not a part file"), "{e}");
    // The space grew by a design since the parts ran.
    std::fs::write(&space, format!("[{quick}, {quick}]")).unwrap();
    let e = merge(&[&w1, &w2]);
    assert!(
        e.contains("w1.json: the parts cover 1 units of work, `glint sweep` with these arguments now has 2"),
        "{e}"
    );
    // Put back, the parts merge into the unsharded report.
    std::fs::write(&space, format!("[{quick}]")).unwrap();
    let whole = ok(&glint(
        &dir,
        &[
            "sweep",
            "--space",
            "space.ron",
            "--n",
            "1",
            "--no-timing",
            "--no-methods",
        ],
    ));
    assert_eq!(ok(&glint(&dir, &["merge", &w2, &w1])), whole);
    // A shading pipeline's grid is checked in one run.
    let e = fails(&glint(&dir, &["stress", "shade_blinn", "--shard", "1/2"]));
    assert!(e.contains("shading pipeline"), "{e}");
    let out = glint(&dir, &["sweep", "--shard", "3/2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not K/N"));
}
