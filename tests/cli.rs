//! The `glint` command line, run as a user runs it.

mod common;

use common::{glint, ok as stdout, temp_dir};
use std::process::Command;

#[test]
fn help_everywhere() {
    let dir = temp_dir("cli-help");
    for args in [
        vec!["--help"],
        vec!["sim", "--help"],
        vec!["check", "--help"],
        vec!["list", "--help"],
    ] {
        let text = stdout(&glint(&dir, &args));
        assert!(text.contains("Usage: glint"), "{args:?}: {text}");
    }
    assert!(stdout(&glint(&dir, &["sim", "--help"])).contains("--stimulus <FILE.csv>"));
}

#[test]
fn the_default_run_simulates_fig2_and_writes_its_waveform() {
    let dir = temp_dir("cli-default");
    let text = stdout(&glint(&dir, &["sim"]));
    assert!(
        text.contains("fig2_cosn (<built-in>/fig2_cosn.ron)"),
        "{text}"
    );
    assert!(
        text.contains(
            "272 rows, 256 valid (built-in: cos swept from cos^n = 1 to 0.03125 for n = 1, 10, \
             100, 1000)"
        ),
        "{text}"
    );
    assert!(
        text.contains("5 cycles (measured on every result)"),
        "{text}"
    );
    assert!(text.contains("max rel err, cos^n >= 0.75"), "{text}");
    let vcd = std::fs::read_to_string(dir.join("vcd_out/fig2_cosn.vcd")).unwrap();
    assert!(vcd.contains("$scope module fig2_cosn $end"));
    // The same command gives the same bytes.
    let again = stdout(&glint(&dir, &["sim"]));
    assert_eq!(text, again);
    assert_eq!(
        vcd,
        std::fs::read_to_string(dir.join("vcd_out/fig2_cosn.vcd")).unwrap()
    );
}

#[test]
fn json_is_one_object_and_the_table_has_every_result() {
    let dir = temp_dir("cli-json");
    let out = glint(
        &dir,
        &[
            "sim", "--random", "500", "--seed", "9", "--json", "--out", "r.csv", "--no-vcd",
        ],
    );
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert!(out.stderr.is_empty());
    assert_eq!(json["pipeline"], "fig2_cosn");
    assert_eq!(json["results"], 500);
    assert_eq!(json["cycles"], 505);
    assert_eq!(json["latency_cycles"], 5);
    assert_eq!(json["csv"], "r.csv");
    assert!(json["vcd"].is_null());
    let rel = json["error"]["max_rel_err_highlight"].as_f64().unwrap();
    assert!(rel > 0.0 && rel < 0.04, "{rel}");
    let csv = std::fs::read_to_string(dir.join("r.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("cos,cos_raw,n,n_raw,spec,spec_raw,spec_exact,cycle")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 500);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(
            row[7],
            (i + 5).to_string(),
            "results come out in input order, 5 cycles later"
        );
        let code: u64 = row[1].parse().unwrap();
        let real: f64 = row[0].parse().unwrap();
        assert_eq!(
            real,
            code as f64 / 32768.0,
            "the real column is the code's exact value"
        );
    }
    assert!(!dir.join("vcd_out").exists(), "--no-vcd writes no waveform");
}

#[test]
fn stimulus_files_with_bubbles() {
    let dir = temp_dir("cli-stimulus");
    std::fs::write(dir.join("s.csv"), "x,valid\n-0.25,1\n-3.5,0\n-1.0,1\n0,1\n").unwrap();
    let out = glint(
        &dir,
        &[
            "sim",
            "fig5_exp2",
            "--stimulus",
            "s.csv",
            "--out",
            "r.csv",
            "--vcd",
            "w.vcd",
            "--json",
        ],
    );
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(json["results"], 3);
    assert_eq!(json["valid_rows"], 3);
    let csv = std::fs::read_to_string(dir.join("r.csv")).unwrap();
    let xs: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(xs, ["-0.25", "-1", "0"]);
    let cycles: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap())
        .collect();
    assert_eq!(cycles, ["3", "5", "6"], "the bubble keeps its clock");
    assert!(dir.join("w.vcd").is_file());
}

#[test]
fn errors_go_to_stderr_and_leave_no_files() {
    let dir = temp_dir("cli-errors");
    std::fs::write(dir.join("s.csv"), "cos,n\n0.5,3\n0.5,x\n").unwrap();
    let out = glint(
        &dir,
        &[
            "sim",
            "--stimulus",
            "s.csv",
            "--out",
            "r.csv",
            "--vcd",
            "w.vcd",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "error: s.csv:3:5: row 2 column `n`: `x` is not a number\n"
    );
    let files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(files, ["s.csv"]);
    let out = glint(&dir, &["sim", "--vcd", "no/such/folder/w.vcd"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "error: no/such/folder/w.vcd: the folder no/such/folder does not exist\n"
    );
    let out = glint(&dir, &["sim", "nonexistent.ron"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("no such file, and no built-in pipeline of that name"));
    let out = glint(&dir, &["sim", "--random", "10", "--stimulus", "s.csv"]);
    assert_eq!(out.status.code(), Some(2), "usage errors are clap's");
}

#[test]
fn absurd_run_lengths_are_refused_before_anything_is_allocated() {
    let dir = temp_dir("cli-limits");
    for (args, message) in [
        (
            &[
                "sim",
                "--random",
                "100000000000",
                "--out",
                "r.csv",
                "--backend",
                "reference",
            ][..],
            "error: --random 100000000000: at most 16777216 rows (2^24) are simulated in one run; \
             split the run over several seeds\n",
        ),
        (
            &["bench", "--rows", "16777217"][..],
            "error: --rows 16777217: at most 16777216 rows (2^24) are simulated in one run; \
             split the run over several seeds\n",
        ),
    ] {
        let out = glint(&dir, args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert!(out.stdout.is_empty());
        assert_eq!(String::from_utf8_lossy(&out.stderr), message);
    }
    // A sparse file: its size is checked before a byte is read.
    std::fs::File::create(dir.join("huge.csv"))
        .unwrap()
        .set_len(3 << 30)
        .unwrap();
    let out = glint(
        &dir,
        &[
            "sim",
            "--stimulus",
            "huge.csv",
            "--no-vcd",
            "--backend",
            "reference",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "error: huge.csv: the stimulus is 3221225472 bytes; at most 1073741824 (1 GiB) are read: \
         split it into several files\n"
    );
    // Streamed, it is read line by line, and its first line is refused at 64 KiB.
    let out = glint(&dir, &["sim", "--stimulus", "huge.csv", "--no-vcd"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "error: huge.csv: line 1 is longer than 65536 bytes\n"
    );
    std::fs::remove_file(dir.join("huge.csv")).unwrap();
    let files: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(files.is_empty(), "no output was written");
}

#[test]
fn list_and_check() {
    let dir = temp_dir("cli-list");
    let json: serde_json::Value =
        serde_json::from_str(&stdout(&glint(&dir, &["list", "--json"]))).unwrap();
    let names: Vec<&str> = json["pipelines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"fig2_cosn") && names.contains(&"fig5_exp2"));
    let check: serde_json::Value =
        serde_json::from_str(&stdout(&glint(&dir, &["check", "fig2_cosn", "--json"]))).unwrap();
    assert_eq!(check["rom_bits"], 256 * 12 + 512 * 16);
    let text = stdout(&glint(&dir, &["check", "fig5_exp2"]));
    assert!(text.contains("mul        Mul       s1.17"), "{text}");
}

#[test]
fn an_interrupt_leaves_the_previous_outputs_and_no_temporaries() {
    let dir = temp_dir("cli-interrupt");
    std::fs::write(dir.join("w.vcd"), "previous waveform").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args([
            "sim", "--random", "3000000", "--vcd", "w.vcd", "--out", "r.csv",
        ])
        .current_dir(&dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The temporary waveform appears when the simulation starts; interrupt it then.
    let temp = dir.join(format!(".w.vcd.{}.tmp", child.id()));
    while !temp.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "glint ended before it was interrupted"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
    assert_eq!(
        std::fs::read_to_string(dir.join("w.vcd")).unwrap(),
        "previous waveform"
    );
    let files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        files,
        ["w.vcd"],
        "no temporary and no results table left behind"
    );
}

#[test]
fn output_folders_are_created_when_missing() {
    let dir = temp_dir("cli-folders");
    stdout(&glint(
        &dir,
        &["accuracy", "fig5_exp2", "--plot", "new/plots"],
    ));
    assert!(dir.join("new/plots/pipeline_exp2_error.png").is_file());
    stdout(&glint(
        &dir,
        &["export", "rom", "fig2_cosn", "-o", "roms/fig2"],
    ));
    assert!(dir.join("roms/fig2/rom_fine.hex").is_file());
    stdout(&glint(
        &dir,
        &[
            "sweep",
            "--space",
            "quick",
            "--n",
            "1",
            "--no-timing",
            "--no-methods",
            "--write-pipelines",
            "designs",
        ],
    ));
    assert!(dir.join("designs/sweep_01.ron").is_file());
    // A path that cannot be a folder is still an error, naming it, with nothing written.
    std::fs::write(dir.join("file"), "").unwrap();
    let out = glint(&dir, &["export", "rom", "fig2_cosn", "-o", "file/roms"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("file/roms: cannot create the folder"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_reader_that_stops_early_ends_the_output_quietly() {
    // `glint … | head`: the pipe is closed before glint writes; Rust ignores SIGPIPE, so the
    // write fails with EPIPE, which must not be a panic.
    for args in [
        &["report", "shade_blinn", "--no-yosys", "--json"][..],
        &["report", "shade_blinn", "--no-yosys"][..],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_glint"))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {:?} {stderr}", out.status);
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
}
