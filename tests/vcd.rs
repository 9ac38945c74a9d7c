//! The waveform read back by two independent VCD parsers (wellen and the `vcd` crate's reader)
//! and, through GTKWave's vcd2fst, as FST: every variable at every cycle must hold the code the
//! simulator computed. Two runs give the same bytes.

mod common;

use common::{have_tool, temp_dir, Recorder, Tee};
use glint::netlist::{self, Netlist, SignalId};
use glint::output::atomic::AtomicFile;
use glint::output::scope::PERIOD_NS;
use glint::output::vcd::VcdTrace;
use glint::sim::{run, NoTrace, Outcome};
use glint::stimulus::{self, Stimulus};
use std::collections::HashMap;
use std::path::Path;

/// Every variable the waveform must have: full dotted name → signal (None for clk).
fn expected_vars(net: &Netlist) -> Vec<(String, Option<SignalId>)> {
    let top = &net.name;
    let mut vars = vec![
        (format!("{top}.clk"), None),
        (format!("{top}.in_valid"), Some(net.in_valid)),
    ];
    for p in net.inputs.iter().chain(&net.outputs) {
        vars.push((format!("{top}.{}", p.name), Some(p.signal)));
    }
    vars.push((format!("{top}.out_valid"), Some(net.out_valid)));
    for a in &net.aliases {
        vars.push((format!("{top}.{}", a.name), Some(a.signal)));
    }
    for node in &net.nodes {
        for (port, &s) in node.input_ports.iter().zip(&node.inputs) {
            vars.push((format!("{top}.{}.{port}", node.name), Some(s)));
        }
        vars.push((
            format!("{top}.{}.{}", node.name, node.kind.output_port()),
            Some(node.output),
        ));
    }
    vars
}

/// A stimulus with bubbles, so valid bits and enables toggle.
fn stimulus_for(net: &Netlist, rows: usize) -> Stimulus {
    let mut s = stimulus::random(net, rows, 7);
    for (i, row) in s.rows.iter_mut().enumerate() {
        row.valid = i % 7 != 3;
    }
    s
}

fn simulate(net: &Netlist, stim: &Stimulus, path: &Path) -> (Outcome, Vec<Vec<u64>>) {
    let mut file = AtomicFile::create(path).unwrap();
    let mut recorder = Recorder::default();
    let outcome = {
        let mut vcd = VcdTrace::new(&mut file, net, "test.vcd").unwrap();
        run(net, stim, &mut Tee(&mut vcd, &mut recorder), None).unwrap()
    };
    file.commit().unwrap();
    (outcome, recorder.cycles)
}

/// Reads every variable with wellen: full name → (width, code at each cycle; clk's level
/// half a period later as well).
fn read_wellen(path: &Path, cycles: usize) -> HashMap<String, (u32, Vec<u64>)> {
    let mut wave = wellen::simple::read(path).unwrap();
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
    let mut out = HashMap::new();
    for (name, sref, width) in vars {
        let signal = wave.get_signal(sref).unwrap();
        let mut values = Vec::new();
        for c in 0..cycles as u64 {
            for t in [c * PERIOD_NS, c * PERIOD_NS + PERIOD_NS / 2] {
                if t != c * PERIOD_NS && !name.ends_with(".clk") {
                    continue;
                }
                let idx = times.partition_point(|&x| x <= t) - 1;
                let offset = signal.get_offset(idx as u32).unwrap();
                let bits = signal.get_value_at(&offset, 0).to_bit_string().unwrap();
                values.push(u64::from_str_radix(&bits, 2).unwrap());
            }
        }
        out.insert(name, (width, values));
    }
    out
}

fn check_against_simulation(
    net: &Netlist,
    read: &HashMap<String, (u32, Vec<u64>)>,
    cycles: &[Vec<u64>],
    parser: &str,
) {
    let expected = expected_vars(net);
    assert_eq!(read.len(), expected.len(), "{parser}: number of variables");
    for (name, signal) in expected {
        let (width, values) = read
            .get(&name)
            .unwrap_or_else(|| panic!("{parser}: no variable {name}"));
        match signal {
            None => {
                let want: Vec<u64> = (0..cycles.len()).flat_map(|_| [1, 0]).collect();
                assert_eq!(values, &want, "{parser}: clk");
            }
            Some(s) => {
                assert_eq!(
                    *width, net.signals[s as usize].format.width,
                    "{parser}: width of {name}"
                );
                for (c, row) in cycles.iter().enumerate() {
                    assert_eq!(values[c], row[s as usize], "{parser}: {name} at cycle {c}");
                }
            }
        }
    }
}

/// Replays the value changes with the `vcd` crate's parser, a second, independent reader.
fn read_vcd_crate(path: &Path, cycles: usize) -> HashMap<String, (u32, Vec<u64>)> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut parser = vcd::Parser::new(file);
    let header = parser.parse_header().unwrap();
    let mut names: Vec<(String, vcd::IdCode, u32)> = Vec::new();
    fn walk(items: &[vcd::ScopeItem], prefix: &str, out: &mut Vec<(String, vcd::IdCode, u32)>) {
        for item in items {
            match item {
                vcd::ScopeItem::Scope(s) => {
                    walk(&s.items, &format!("{prefix}{}.", s.identifier), out)
                }
                vcd::ScopeItem::Var(v) => {
                    out.push((format!("{prefix}{}", v.reference), v.code, v.size))
                }
                _ => {}
            }
        }
    }
    walk(&header.items, "", &mut names);
    let mut current: HashMap<vcd::IdCode, u64> = HashMap::new();
    let mut samples: Vec<HashMap<vcd::IdCode, u64>> = Vec::new();
    let mut time = 0u64;
    let sample_until = |t: u64, current: &HashMap<vcd::IdCode, u64>, samples: &mut Vec<_>| {
        // Every sampling instant before time t sees the values as they stand.
        while (samples.len() as u64) < 2 * cycles as u64
            && (samples.len() as u64) * PERIOD_NS / 2 < t
        {
            samples.push(current.clone());
        }
    };
    for command in parser {
        match command.unwrap() {
            vcd::Command::Timestamp(t) => {
                sample_until(t, &current, &mut samples);
                time = t;
            }
            vcd::Command::ChangeScalar(id, v) => {
                current.insert(id, (v == vcd::Value::V1) as u64);
            }
            vcd::Command::ChangeVector(id, v) => {
                let code = v
                    .iter()
                    .fold(0u64, |acc, b| acc << 1 | (b == vcd::Value::V1) as u64);
                current.insert(id, code);
            }
            _ => {}
        }
    }
    sample_until(time + 1, &current, &mut samples);
    names
        .into_iter()
        .map(|(name, id, width)| {
            let values = (0..2 * cycles)
                .filter(|i| i % 2 == 0 || name.ends_with(".clk"))
                .map(|i| samples[i][&id])
                .collect();
            (name, (width, values))
        })
        .collect()
}

#[test]
fn waveforms_hold_every_simulated_value() {
    let dir = temp_dir("vcd-values");
    for spec in ["fig5_exp2", "fig2_cosn", "tests/fixtures/good/parent.ron"] {
        let net = netlist::load(spec).unwrap();
        let stim = stimulus_for(&net, 300);
        let path = dir.join(format!("{}.vcd", net.name));
        let (_, cycles) = simulate(&net, &stim, &path);
        check_against_simulation(&net, &read_wellen(&path, cycles.len()), &cycles, "wellen");
        check_against_simulation(
            &net,
            &read_vcd_crate(&path, cycles.len()),
            &cycles,
            "vcd crate",
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gtkwave_converts_the_waveform_to_fst_with_the_same_values() {
    if !have_tool("vcd2fst") {
        return;
    }
    let dir = temp_dir("vcd-fst");
    let net = netlist::load("fig2_cosn").unwrap();
    let stim = stimulus_for(&net, 200);
    let vcd = dir.join("fig2.vcd");
    let fst = dir.join("fig2.fst");
    let (_, cycles) = simulate(&net, &stim, &vcd);
    let status = std::process::Command::new("vcd2fst")
        .arg(&vcd)
        .arg(&fst)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "vcd2fst failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    check_against_simulation(
        &net,
        &read_wellen(&fst, cycles.len()),
        &cycles,
        "vcd2fst + wellen",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_same_run_gives_the_same_bytes_and_tracing_changes_nothing() {
    let dir = temp_dir("vcd-determinism");
    let net = netlist::load("fig2_cosn").unwrap();
    let stim = stimulus_for(&net, 500);
    let (first, _) = simulate(&net, &stim, &dir.join("a.vcd"));
    let (second, _) = simulate(&net, &stim, &dir.join("b.vcd"));
    let a = std::fs::read(dir.join("a.vcd")).unwrap();
    assert_eq!(a, std::fs::read(dir.join("b.vcd")).unwrap());
    assert!(
        !String::from_utf8_lossy(&a).contains("$date"),
        "no date in the header"
    );
    let untraced = run(&net, &stim, &mut NoTrace, None).unwrap();
    assert_eq!(first.results, untraced.results);
    assert_eq!(second.results, untraced.results);
    assert_eq!(first.cycles, untraced.cycles);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// GTKWave itself, headless under Xvfb, opens the waveform with glint's save file; a Tcl script
/// reads every trace's displayed value at one instant, which must be the real value of the code
/// the simulator computed there.
#[test]
fn gtkwave_opens_the_saved_view_and_shows_real_values() {
    if !have_tool("gtkwave") || !have_tool("xvfb-run") {
        return;
    }
    let dir = temp_dir("gtkw");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(["sim", "--random", "30", "--vcd", "w.vcd"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cycle = 9u64;
    let script = format!(
        "set n [gtkwave::getTotalNumTraces]\nputs \"TRACES $n\"\ngtkwave::setMarker {}\n\
         for {{set i 0}} {{$i < $n}} {{incr i}} {{ puts \"T [gtkwave::getTraceNameFromIndex $i] = [gtkwave::getTraceValueAtMarkerFromIndex $i]\" }}\n\
         gtkwave::/File/Quit\n",
        cycle * PERIOD_NS + 2
    );
    std::fs::write(dir.join("read.tcl"), script).unwrap();
    let out = std::process::Command::new("timeout")
        .args([
            "120", "xvfb-run", "-a", "gtkwave", "-S", "read.tcl", "w.vcd", "w.gtkw",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    // The same rows in process, for the codes GTKWave should show.
    let net = netlist::load("fig2_cosn").unwrap();
    let mut recorder = Recorder::default();
    run(&net, &stimulus::random(&net, 30, 1), &mut recorder, None).unwrap();
    let values = &recorder.cycles[cycle as usize];
    let signal_of = |label: &str| -> Option<SignalId> {
        let name = label.split([' ', '[']).next().unwrap().replace('/', ".");
        let name = name.as_str();
        net.inputs
            .iter()
            .chain(&net.outputs)
            .find(|p| p.name == name)
            .map(|p| p.signal)
            .or_else(|| match name {
                "in_valid" => Some(net.in_valid),
                "out_valid" => Some(net.out_valid),
                _ => net.nodes.iter().find(|n| n.name == name).map(|n| n.output),
            })
    };
    let filters = glint::output::filter::select_filters(&net);
    let mut shown = 0;
    for line in text.lines().filter_map(|l| l.strip_prefix("T ")) {
        let (label, value) = line.split_once(" = ").unwrap();
        if value.is_empty() || label == "clk" {
            continue; // group labels, and the clock
        }
        let s = signal_of(label)
            .unwrap_or_else(|| panic!("GTKWave shows `{label}`, which glint did not save"));
        shown += 1;
        // A multiplexer select reads as what its value means, through its translate filter.
        if let Some(f) = filters.iter().find(|f| f.signal == s) {
            let name = &f.names[values[s as usize] as usize].1;
            assert_eq!(value, name, "{label}");
            continue;
        }
        let format = net.signals[s as usize].format;
        let want = format.real_of(values[s as usize]);
        assert_eq!(value.parse::<f64>().unwrap(), want, "{label}");
    }
    // Every register is shown, and each select that is not a register's output (the ROM's
    // segment, the 2^x block's, the 2^x gate's) through its filter.
    let combinational_selects = filters
        .iter()
        .filter(|f| {
            !net.registers
                .iter()
                .any(|&r| net.nodes[r].output == f.signal)
        })
        .count();
    assert!(combinational_selects >= 2);
    assert_eq!(
        shown,
        3 + net.registers.len() + 2 + combinational_selects,
        "ports, valid bits, selects and every register: {text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
