//! FST waveforms: read back with wellen, and converted to VCD by GTKWave's fst2vcd, they hold
//! the same scopes, names, widths and every value at every time as the VCD of the same run
//! (read with wellen too). Bad paths fail before any work and leave no file.

mod common;

use common::{glint, have_tool, ok, temp_dir, Stimuli, Tee};
use glint::kernel::{Options, Program};
use glint::netlist::{self, Netlist};
use glint::output::atomic::AtomicFile;
use glint::output::fst::FstTrace;
use glint::output::vcd::VcdTrace;
use glint::stimulus::Stimulus;
use std::collections::BTreeMap;
use std::path::Path;

/// Every variable of a waveform: full dotted name → (width, its changes as (time, binary
/// digits), a change repeating the value before it left out).
type Changes = BTreeMap<String, (u32, Vec<(u64, String)>)>;

fn read(path: &Path) -> Changes {
    let mut wave = wellen::simple::read(path)
        .unwrap_or_else(|e| panic!("wellen cannot read {}: {e:?}", path.display()));
    let h = wave.hierarchy();
    let vars: Vec<(String, wellen::SignalRef, u32)> = h
        .all_vars()
        .map(|v| {
            let var = &h[v];
            (
                var.full_name(h),
                var.signal_ref(),
                var.length(h).unwrap_or(1),
            )
        })
        .collect();
    let refs: Vec<_> = vars.iter().map(|v| v.1).collect();
    wave.load_signals(&refs);
    let times = wave.time_table().to_vec();
    let mut out = BTreeMap::new();
    for (name, sref, width) in vars {
        let signal = wave.get_signal(sref).unwrap();
        let mut changes: Vec<(u64, String)> = Vec::new();
        for (t, value) in signal.iter_changes() {
            let mut bits = value.to_bit_string().unwrap();
            // Widened to the variable's width (a VCD may leave out leading zeros).
            if (bits.len() as u32) < width {
                bits = "0".repeat(width as usize - bits.len()) + &bits;
            }
            if changes.last().map(|c| &c.1) != Some(&bits) {
                changes.push((times[t as usize], bits));
            }
        }
        assert!(
            out.insert(name.clone(), (width, changes)).is_none(),
            "{name} twice"
        );
    }
    // The last time, after the last cycle, under a name no variable has.
    let end = *times.last().unwrap();
    out.insert("(end)".into(), (0, vec![(end, String::new())]));
    out
}

/// `changes` without the unknown values an FST holds from 0 up to a window's first cycle (a
/// VCD has no value before its first dump, which a reader takes as unknown as well).
fn known(mut changes: Changes) -> Changes {
    for (_, c) in changes.values_mut() {
        if c.first()
            .is_some_and(|(t, bits)| *t == 0 && bits.bytes().all(|b| b == b'x'))
        {
            c.remove(0);
        }
    }
    changes
}

fn same(what: &str, got: &Changes, want: &Changes) {
    let names = |c: &Changes| c.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(got), names(want), "{what}: the variables");
    for (name, (width, changes)) in want {
        let (w, c) = &got[name];
        assert_eq!(w, width, "{what}: width of {name}");
        assert_eq!(c.len(), changes.len(), "{what}: changes of {name}");
        for (a, b) in c.iter().zip(changes) {
            assert_eq!(a, b, "{what}: {name}");
        }
    }
}

/// A random stimulus with bubbles (every seventh row and a run of four not valid).
fn stimulus_for(net: &Netlist, rows: usize) -> Stimulus {
    Stimuli::new(rows, 11)
        .in_range()
        .valid(|i| i % 7 != 3 && !(40..44).contains(&i))
        .build(net)
}

/// The same run written as VCD and as FST (through the atomic file glint writes with); the
/// cycles simulated.
fn write_both(net: &Netlist, stim: &Stimulus, vcd: &Path, fst: &Path) -> u64 {
    let mut vcd_file = AtomicFile::create(vcd).unwrap();
    let mut fst_file = AtomicFile::create(fst).unwrap();
    let cycles = {
        let mut v = VcdTrace::new(&mut vcd_file, net, "t.vcd").unwrap();
        let mut f = FstTrace::new(&mut fst_file, net, "t.fst").unwrap();
        Program::new(net)
            .run(
                stim,
                Some(&mut Tee(&mut v, &mut f)),
                None,
                Options::default(),
            )
            .unwrap()
            .cycles
    };
    vcd_file.commit().unwrap();
    fst_file.commit().unwrap();
    cycles
}

/// The value-change sections an FST file holds: the header's count, a big-endian u64 after
/// the scope, variable and signal counts (from byte 41).
fn sections(fst: &Path) -> u64 {
    let bytes = std::fs::read(fst).unwrap();
    u64::from_be_bytes(bytes[65..73].try_into().unwrap())
}

#[test]
fn fst_holds_every_value_of_the_vcd() {
    let dir = temp_dir("fst-values");
    // fig2_cosn long enough for a second section (a section is 1 MiB of value changes).
    for (name, rows) in [
        ("fig2_cosn", 40_000),
        ("fig5_exp2", 400),
        ("shade_blinn", 400),
    ] {
        let net = netlist::load(name).unwrap();
        let stim = stimulus_for(&net, rows);
        let (vcd, fst) = (
            dir.join(format!("{name}.vcd")),
            dir.join(format!("{name}.fst")),
        );
        let cycles = write_both(&net, &stim, &vcd, &fst);
        let want = read(&vcd);
        assert!(want.len() > 10, "{name}: {} variables", want.len());
        let clk = &want[&format!("{name}.clk")].1;
        assert_eq!(clk.len() as u64, 2 * cycles, "{name}: clock edges");
        assert_eq!(want["(end)"].1[0].0, 10 * cycles, "{name}: the end");
        same(&format!("{name}: wellen on the FST"), &read(&fst), &want);
        if name == "fig2_cosn" {
            assert!(sections(&fst) >= 2, "{name}: {} sections", sections(&fst));
        }
        let fst_len = std::fs::metadata(&fst).unwrap().len();
        let vcd_len = std::fs::metadata(&vcd).unwrap().len();
        assert!(
            4 * fst_len <= vcd_len,
            "{name}: FST {fst_len} bytes, VCD {vcd_len}"
        );
        if have_tool("fst2vcd") {
            let out = std::process::Command::new("fst2vcd")
                .arg(&fst)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "fst2vcd: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let back = dir.join(format!("{name}.fst2vcd.vcd"));
            std::fs::write(&back, &out.stdout).unwrap();
            same(&format!("{name}: fst2vcd's VCD"), &read(&back), &want);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A stimulus CSV of `rows` rows for fig2_cosn with bubbles (valid low every fifth row).
fn stimulus_csv(rows: usize) -> String {
    let mut text = String::from("cos,n,valid\n");
    for i in 0..rows {
        let cos = 0.9 + 0.1 * (i as f64 / rows as f64);
        text.push_str(&format!(
            "{cos},{},{}\n",
            1 + (i * 37) % 1000,
            (i % 5 != 2) as u8
        ));
    }
    text
}

#[test]
fn glint_sim_and_render_choose_fst_by_the_extension() {
    let dir = temp_dir("fst-cli");
    std::fs::write(dir.join("s.csv"), stimulus_csv(300)).unwrap();
    for wave in ["w.vcd", "w.fst"] {
        let out = glint(
            &dir,
            &["sim", "--stimulus", "s.csv", "--vcd", wave, "--json"],
        );
        let report: serde_json::Value = serde_json::from_str(&ok(&out)).unwrap();
        assert_eq!(report["vcd"], wave);
    }
    same(
        "glint sim",
        &read(&dir.join("w.fst")),
        &read(&dir.join("w.vcd")),
    );
    // A window of cycles: the FST's first values come at its first cycle, not at 0. Short,
    // and across several batches (4,369 cycles of fig2_cosn each) and two sections.
    for (wave, from, to) in [
        ("p.vcd", "40", "90"),
        ("p.fst", "40", "90"),
        ("q.vcd", "3000", "30000"),
        ("q.fst", "3000", "30000"),
    ] {
        let args = [
            "sim",
            "--random",
            "32000",
            "--vcd",
            wave,
            "--from-cycle",
            from,
            "--to-cycle",
            to,
        ];
        ok(&glint(&dir, &args));
    }
    assert!(sections(&dir.join("q.fst")) >= 2, "the window's sections");
    for stem in ["p", "q"] {
        same(
            &format!("glint sim --from-cycle ({stem})"),
            &known(read(&dir.join(format!("{stem}.fst")))),
            &read(&dir.join(format!("{stem}.vcd"))),
        );
    }
    let view = std::fs::read_to_string(dir.join("w.gtkw")).unwrap();
    assert!(
        view.contains("w.fst"),
        "the save file opens the FST: {view}"
    );
    for wave in ["r.vcd", "r.fst"] {
        let args = [
            "render",
            "spheres",
            "-o",
            "r.png",
            "--vcd",
            wave,
            "--window",
            "572,70,580,74",
        ];
        ok(&glint(&dir, &args));
    }
    same(
        "glint render",
        &read(&dir.join("r.fst")),
        &read(&dir.join("r.vcd")),
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_waveform_paths_fail_before_the_work_and_leave_no_file() {
    let dir = temp_dir("fst-bad");
    let listing = |dir: &Path| {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    let cases: [(&[&str], &str); 4] = [
        (
            &["sim", "--random", "10", "--vcd", "w.ghw"],
            "w.ghw: a waveform file ends in .vcd (text) or .fst (compressed), not `.ghw`",
        ),
        (
            &["sim", "--random", "10", "--vcd", "wave"],
            "not no extension",
        ),
        (
            &["sim", "--random", "10", "--vcd", "no/such/w.fst"],
            "the folder no/such does not exist",
        ),
        (
            &[
                "render", "spheres", "-o", "r.png", "--vcd", "r.txt", "--window", "0,0,1,1",
            ],
            "r.txt: a waveform file ends in",
        ),
    ];
    for (args, message) in cases {
        let out = glint(&dir, args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            listing(&dir).is_empty(),
            "{args:?} left {:?}",
            listing(&dir)
        );
    }
    // A stimulus that fails part-way: the FST is never half-written, nor its temporary left.
    let mut text = stimulus_csv(5000);
    text.push_str("2.5,3,1\n");
    std::fs::write(dir.join("s.csv"), text).unwrap();
    let out = glint(&dir, &["sim", "--stimulus", "s.csv", "--vcd", "w.fst"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("s.csv:5002"), "{err}");
    assert_eq!(listing(&dir), ["s.csv"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// GTKWave, headless under Xvfb, opens the FST with glint's save file and shows at one instant
/// the same traces and values as it does for the VCD of the same run.
#[test]
fn gtkwave_shows_the_fst_as_it_shows_the_vcd() {
    if !have_tool("gtkwave") || !have_tool("xvfb-run") {
        return;
    }
    let dir = temp_dir("fst-gtkwave");
    let script = "set n [gtkwave::getTotalNumTraces]\ngtkwave::setMarker 92\n\
         for {set i 0} {$i < $n} {incr i} { puts \"T [gtkwave::getTraceNameFromIndex $i] = [gtkwave::getTraceValueAtMarkerFromIndex $i]\" }\n\
         gtkwave::/File/Quit\n";
    std::fs::write(dir.join("read.tcl"), script).unwrap();
    let mut shown = Vec::new();
    for (wave, view) in [("w.vcd", "w.gtkw"), ("f.fst", "f.gtkw")] {
        ok(&glint(&dir, &["sim", "--random", "30", "--vcd", wave]));
        let out = std::process::Command::new("timeout")
            .args([
                "120", "xvfb-run", "-a", "gtkwave", "-S", "read.tcl", wave, view,
            ])
            .current_dir(&dir)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let lines: Vec<String> = text
            .lines()
            .filter(|l| l.starts_with("T "))
            .map(String::from)
            .collect();
        assert!(lines.len() > 5, "{wave}: {text}");
        shown.push(lines);
    }
    assert_eq!(shown[0], shown[1]);
    std::fs::remove_dir_all(&dir).unwrap();
}
