//! Waveforms from the kernel: byte for byte those of the reference simulator (stage skipping is
//! invisible), value changes byte for byte those the `vcd` crate's writer gives, and filtered
//! waveforms that wellen, the `vcd` crate's reader and GTKWave's vcd2fst all read back to the
//! simulated values.

mod common;
mod kernel_support;

use common::random_stimulus;
use glint::kernel::{Options, Program};
use glint::netlist::{self, Netlist};
use glint::output::scope::{WaveOptions, PERIOD_NS};
use glint::output::vcd::VcdTrace;
use glint::sim;
use glint::stimulus::Stimulus;
use kernel_support::{load_synthetic, Recorder};

fn reference_vcd(net: &Netlist, stimulus: &Stimulus, options: &WaveOptions) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut trace = VcdTrace::with_options(&mut out, net, "r.vcd", options).unwrap();
        sim::run(net, stimulus, &mut trace, None).unwrap();
    }
    out
}

fn kernel_vcd(net: &Netlist, stimulus: &Stimulus, options: &WaveOptions) -> (Vec<u8>, Recorder) {
    let mut out = Vec::new();
    let mut recorder = Recorder::default();
    {
        let mut trace = VcdTrace::with_options(&mut out, net, "r.vcd", options).unwrap();
        Program::new(net)
            .run(stimulus, Some(&mut trace), None, Options::default())
            .unwrap();
    }
    Program::new(net)
        .run(stimulus, Some(&mut recorder), None, Options::default())
        .unwrap();
    (out, recorder)
}

#[test]
fn the_kernel_writes_the_reference_waveform_byte_for_byte() {
    let filters = [None, Some("exp2.*,cos"), Some("*.y,in_valid")];
    for b in glint::builtin::BUILTINS {
        let net = netlist::load(b.name).unwrap();
        let stimulus = random_stimulus(&net, 2000, 11);
        for filter in filters {
            let options = WaveOptions {
                signals: filter.map(String::from),
            };
            if filter.is_some() && VcdTrace::with_options(Vec::new(), &net, "x", &options).is_err()
            {
                continue; // the pattern names nothing in this pipeline
            }
            let (kernel, _) = kernel_vcd(&net, &stimulus, &options);
            assert_eq!(
                kernel,
                reference_vcd(&net, &stimulus, &options),
                "{} {filter:?}",
                b.name
            );
        }
    }
    for seed in 0..20 {
        let net = load_synthetic(seed);
        let stimulus = random_stimulus(&net, 300, seed);
        let options = WaveOptions::default();
        if sim::run(&net, &stimulus, &mut sim::NoTrace, None).is_err() {
            continue;
        }
        let (kernel, _) = kernel_vcd(&net, &stimulus, &options);
        assert_eq!(
            kernel,
            reference_vcd(&net, &stimulus, &options),
            "synthetic {seed}"
        );
    }
}

/// The value changes as the `vcd` crate's writer puts them, value by value, each vector given
/// its significant bits only: the format the fast emitter must keep.
fn crate_written_changes(net: &Netlist, cycles: &[(u64, Vec<u64>)], total: u64) -> Vec<u8> {
    use vcd::{IdCode, Value};
    let mut w = vcd::Writer::new(Vec::new());
    let id = |s: usize| IdCode::from(s as u64 + 1);
    let change = |w: &mut vcd::Writer<Vec<u8>>, s: usize, code: u64| {
        let width = net.signals[s].format.width;
        if width == 1 {
            w.change_scalar(id(s), code & 1 == 1).unwrap();
        } else {
            // The significant bits only: leading zeros left out, one digit kept.
            let digits = (64 - (code | 1).leading_zeros()).min(width);
            let bits = (0..digits).rev().map(|i| Value::from((code >> i) & 1 == 1));
            w.change_vector(id(s), bits).unwrap();
        }
    };
    let mut previous: Vec<u64> = Vec::new();
    for (cycle, values) in cycles {
        w.timestamp(cycle * PERIOD_NS).unwrap();
        if previous.is_empty() {
            w.begin(vcd::SimulationCommand::Dumpvars).unwrap();
            w.change_scalar(IdCode::FIRST, Value::V1).unwrap();
            for (s, &v) in values.iter().enumerate() {
                change(&mut w, s, v);
            }
            w.end().unwrap();
        } else {
            w.change_scalar(IdCode::FIRST, Value::V1).unwrap();
            for (s, &v) in values.iter().enumerate() {
                if v != previous[s] {
                    change(&mut w, s, v);
                }
            }
        }
        previous = values.clone();
        w.timestamp(cycle * PERIOD_NS + PERIOD_NS / 2).unwrap();
        w.change_scalar(IdCode::FIRST, Value::V0).unwrap();
    }
    w.timestamp(total * PERIOD_NS).unwrap();
    w.writer().clone()
}

#[test]
fn value_changes_are_those_the_vcd_crate_writes() {
    let mut nets: Vec<Netlist> = glint::builtin::BUILTINS
        .iter()
        .map(|b| netlist::load(b.name).unwrap())
        .collect();
    nets.extend((0..15).map(load_synthetic)); // widths from 1 to 64
    for net in &nets {
        let stimulus = random_stimulus(net, 400, 3);
        let Ok(outcome) = sim::run(net, &stimulus, &mut sim::NoTrace, None) else {
            continue;
        };
        let (kernel, recorder) = kernel_vcd(net, &stimulus, &WaveOptions::default());
        let marker = b"$enddefinitions $end\n";
        let body_at = kernel
            .windows(marker.len())
            .position(|w| w == marker)
            .unwrap()
            + marker.len();
        let want = crate_written_changes(net, &recorder.cycles, outcome.cycles);
        assert_eq!(
            String::from_utf8_lossy(&kernel[body_at..]),
            String::from_utf8_lossy(&want),
            "{}",
            net.name
        );
    }
}

/// Every variable of a waveform read by wellen: full name → value at each cycle.
fn read_wellen(path: &std::path::Path, cycles: usize) -> Vec<(String, Vec<u64>)> {
    let mut wave = wellen::simple::read(path).unwrap();
    let h = wave.hierarchy();
    let vars: Vec<(String, wellen::SignalRef)> = h
        .all_vars()
        .map(|v| (h[v].full_name(h), h[v].signal_ref()))
        .collect();
    let refs: Vec<_> = vars.iter().map(|v| v.1).collect();
    wave.load_signals(&refs);
    let times = wave.time_table().to_vec();
    vars.into_iter()
        .map(|(name, sref)| {
            let signal = wave.get_signal(sref).unwrap();
            let values = (0..cycles as u64)
                .map(|c| {
                    let idx = times.partition_point(|&x| x <= c * PERIOD_NS) - 1;
                    let offset = signal.get_offset(idx as u32).unwrap();
                    let bits = signal.get_value_at(&offset, 0).to_bit_string().unwrap();
                    u64::from_str_radix(&bits, 2).unwrap()
                })
                .collect();
            (name, values)
        })
        .collect()
}

/// The signal a variable of fig2's waveform names.
fn signal_named(net: &Netlist, full: &str) -> Option<u32> {
    let name = full.strip_prefix(&format!("{}.", net.name)).unwrap();
    if let Some(p) = net
        .inputs
        .iter()
        .chain(&net.outputs)
        .find(|p| p.name == name)
    {
        return Some(p.signal);
    }
    match name {
        "clk" => return None,
        "in_valid" => return Some(net.in_valid),
        "out_valid" => return Some(net.out_valid),
        _ => {}
    }
    if let Some(a) = net.aliases.iter().find(|a| a.name == name) {
        return Some(a.signal);
    }
    let (node, port) = name.rsplit_once('.').unwrap();
    let node = net.nodes.iter().find(|n| n.name == node).unwrap();
    if port == node.kind.output_port() {
        return Some(node.output);
    }
    let i = node.input_ports.iter().position(|p| p == port).unwrap();
    Some(node.inputs[i])
}

#[test]
fn filtered_waveforms_read_back_in_wellen_the_vcd_crate_and_vcd2fst() {
    let dir = common::temp_dir("kernel-vcd-filter");
    let net = netlist::load("fig2_cosn").unwrap();
    let stimulus = random_stimulus(&net, 300, 4);
    let options = WaveOptions {
        signals: Some("exp2.mul, cos ,r1_*".into()),
    };
    let (bytes, recorder) = kernel_vcd(&net, &stimulus, &options);
    let path = dir.join("f.vcd");
    std::fs::write(&path, &bytes).unwrap();
    let read = read_wellen(&path, recorder.cycles.len());
    let names: Vec<&str> = read.iter().map(|(n, _)| n.as_str()).collect();
    let kept = |n: &str| {
        n == "fig2_cosn.clk"
            || n == "fig2_cosn.cos"
            || n.starts_with("fig2_cosn.exp2.mul.")
            || n.starts_with("fig2_cosn.r1_")
    };
    assert!(names.iter().all(|n| kept(n)), "{names:?}");
    assert!(names.contains(&"fig2_cosn.exp2.mul.y") && names.contains(&"fig2_cosn.r1_n.q"));
    assert!(!names.iter().any(|n| n.starts_with("fig2_cosn.exp2.add")));
    for (name, values) in &read {
        if let Some(s) = signal_named(&net, name) {
            for (c, (_, row)) in recorder.cycles.iter().enumerate() {
                assert_eq!(values[c], row[s as usize], "{name} at cycle {c}");
            }
        }
    }
    // The vcd crate's reader parses every command.
    let mut parser = vcd::Parser::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    parser.parse_header().unwrap();
    let mut commands = 0;
    for command in parser {
        command.unwrap();
        commands += 1;
    }
    assert!(commands > 3 * recorder.cycles.len());
    if common::have_tool("vcd2fst") {
        let fst = dir.join("f.fst");
        let status = std::process::Command::new("vcd2fst")
            .arg(&path)
            .arg(&fst)
            .output()
            .unwrap();
        assert!(
            status.status.success(),
            "{}",
            String::from_utf8_lossy(&status.stderr)
        );
        let from_fst = read_wellen(&fst, recorder.cycles.len());
        assert_eq!(from_fst.len(), read.len());
        for ((a, va), (b, vb)) in read.iter().zip(&from_fst) {
            assert_eq!((a, va), (b, vb));
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_filter_that_keeps_nothing_is_an_error() {
    let net = netlist::load("fig2_cosn").unwrap();
    let options = WaveOptions {
        signals: Some("nosuch*".into()),
    };
    let err = VcdTrace::with_options(Vec::new(), &net, "w.vcd", &options)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("w.vcd") && err.contains("matches no signal"),
        "{err}"
    );
}
