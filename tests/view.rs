//! The view `glint sim` opens on: the built-in stimulus, the GTKWave save file (zoom, marker,
//! stage groups), the translate filters of the multiplexer selects, and `--from-cycle` /
//! `--to-cycle` waveform windows.

mod common;

use common::{glint, ok, temp_dir};
use glint::component::Primitive;
use glint::netlist::{self, Netlist};
use glint::sim::Simulator;
use std::collections::HashMap;
use std::path::Path;

/// Every variable's value changes: dotted name → `(time, code)` in time order.
fn changes(path: &Path) -> HashMap<String, Vec<(u64, u64)>> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut parser = vcd::Parser::new(file);
    let header = parser.parse_header().unwrap();
    let mut names: Vec<(String, vcd::IdCode)> = Vec::new();
    fn walk(items: &[vcd::ScopeItem], prefix: &str, out: &mut Vec<(String, vcd::IdCode)>) {
        for item in items {
            match item {
                vcd::ScopeItem::Scope(s) => {
                    walk(&s.items, &format!("{prefix}{}.", s.identifier), out)
                }
                vcd::ScopeItem::Var(v) => out.push((format!("{prefix}{}", v.reference), v.code)),
                _ => {}
            }
        }
    }
    walk(&header.items, "", &mut names);
    let mut by_id: HashMap<vcd::IdCode, Vec<(u64, u64)>> = HashMap::new();
    let mut time = 0;
    for command in parser {
        match command.unwrap() {
            vcd::Command::Timestamp(t) => time = t,
            vcd::Command::ChangeScalar(id, v) => {
                by_id
                    .entry(id)
                    .or_default()
                    .push((time, (v == vcd::Value::V1) as u64));
            }
            vcd::Command::ChangeVector(id, v) => {
                let code = v
                    .iter()
                    .fold(0u64, |acc, b| acc << 1 | (b == vcd::Value::V1) as u64);
                by_id.entry(id).or_default().push((time, code));
            }
            _ => {}
        }
    }
    names
        .into_iter()
        .map(|(name, id)| (name, by_id.remove(&id).unwrap_or_default()))
        .collect()
}

/// The value a variable holds at time `t` (after the changes at `t`).
fn at(changes: &[(u64, u64)], t: u64) -> Option<u64> {
    changes.iter().take_while(|c| c.0 <= t).last().map(|c| c.1)
}

/// The built-in sweep: rows, bubbles, results, and almost nothing saturated.
#[test]
fn the_default_stimulus_sweeps_the_highlight_and_fall_off_with_bubbles() {
    let dir = temp_dir("view-default");
    let json: serde_json::Value =
        serde_json::from_str(&ok(&glint(&dir, &["sim", "--json", "--no-vcd"]))).unwrap();
    assert_eq!(
        json["stimulus"],
        "built-in: cos swept from cos^n = 1 to 0.03125 for n = 1, 10, 100, 1000"
    );
    assert_eq!(json["rows"], 272);
    assert_eq!(json["valid_rows"], 256, "16 bubbles");
    assert_eq!(json["results"], 256);
    let saturated: u64 = json["fits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["saturated"].as_u64().unwrap())
        .sum();
    // The random stimulus saturates x on 97 % of its rows; the sweep on none.
    assert_eq!(saturated, 0, "{}", json["fits"]);
    let highlight = json["error"]["highlight_results"].as_u64().unwrap();
    assert!(
        (60..=80).contains(&highlight),
        "a quarter of the sweep is highlight: {highlight}"
    );
    // The other families of pipeline have theirs; --random stays random.
    for (pipeline, label) in [
        ("fig5_exp2", "built-in: x swept from 0 to -8"),
        (
            "shade_blinn",
            "built-in: the specular cosine swept from cos^n = 1 to 0.03125 for n = 1, 10, 100, 1000",
        ),
    ] {
        let json: serde_json::Value = serde_json::from_str(&ok(&glint(
            &dir,
            &["sim", pipeline, "--json", "--no-vcd"],
        )))
        .unwrap();
        assert_eq!(json["stimulus"], label);
    }
    let json: serde_json::Value = serde_json::from_str(&ok(&glint(
        &dir,
        &["sim", "--random", "100", "--json", "--no-vcd"],
    )))
    .unwrap();
    assert_eq!(json["stimulus"], "random, seed 1");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The save file of the default run, line for line where it matters.
#[test]
fn the_fig2_view_opens_thirty_clocks_on_the_first_result_with_stage_groups() {
    let dir = temp_dir("view-gtkw");
    ok(&glint(&dir, &["sim", "--vcd", "w.vcd"]));
    let text = std::fs::read_to_string(dir.join("w.gtkw")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The first result leaves the five stages at cycle 5: the window starts 3 clocks before,
    // at 20 ns, and spans 30 clocks, 300 ns in 1234 pixels (GTKWave shows 2^-zoom ns in 200
    // pixels: zoom = -log2(300 / 1234 · 200)); the marker is at 50 ns.
    assert!(lines.contains(&"[timestart] 20"), "{text}");
    let markers = format!("*-5.603548 50{}", " -1".repeat(26));
    assert!(lines.contains(&markers.as_str()), "{text}");
    let groups: Vec<&str> = lines
        .windows(2)
        .filter(|w| w[0] == "@800200" || w[0] == "@1000200")
        .map(|w| w[1])
        .collect();
    let want: Vec<String> = (1..=5)
        .flat_map(|s| [format!("-stage {s}"), format!("-stage {s}")])
        .collect();
    assert_eq!(groups, want, "{text}");
    let filters: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.starts_with('^'))
        .collect();
    assert_eq!(
        filters,
        [
            "^1 w.fine.filter",
            "^2 w.exp2.seg.filter",
            "^3 w.exp2.r2_z.filter",
        ],
        "{text}"
    );
    // Each filtered trace follows its filter line, shown as unsigned decimal, translated.
    let seg = lines
        .iter()
        .position(|l| *l == "^2 w.exp2.seg.filter")
        .unwrap();
    assert_eq!(
        lines[seg + 1],
        "+{exp2/seg select} fig2_cosn.exp2.seg.y[2:0]"
    );
    assert_eq!(lines[seg - 1], "@2024");
    // A 1-bit select goes through its filter as a 1-bit vector.
    let fine = lines.iter().position(|l| *l == "^1 w.fine.filter").unwrap();
    assert_eq!(lines[fine + 1], "#{fine select} fig2_cosn.fine.y");
    assert_eq!(
        std::fs::read_to_string(dir.join("w.exp2.seg.filter")).unwrap(),
        "0 x in (-0.5, 0]\n1 x in (-1, -0.5]\n2 x in (-2, -1]\n3 x in (-3, -2]\n\
         4 x in (-4, -3]\n5 x in [-8, -4]\n"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("w.fine.filter")).unwrap(),
        "0 d >= 0.0078125\n1 d < 0.0078125\n"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("w.exp2.r2_z.filter")).unwrap(),
        "0 x != 0\n1 x = 0\n"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The segment filter's intervals against the netlist: every threshold is one of the
/// comparators' constants, and a value inside each interval makes the encoder give that value.
#[test]
fn the_segment_filter_names_what_the_comparators_select() {
    let dir = temp_dir("view-filter");
    ok(&glint(&dir, &["sim", "fig5_exp2", "--vcd", "f.vcd"]));
    let text = std::fs::read_to_string(dir.join("f.seg.filter")).unwrap();
    let net: Netlist = netlist::load("fig5_exp2").unwrap();
    let thresholds: Vec<f64> = net
        .nodes
        .iter()
        .filter(|n| matches!(n.kind, Primitive::Cmp(_)) && n.name.starts_with("gt"))
        .map(|n| {
            let k = net.driver_node(n.inputs[1]).unwrap();
            let Primitive::Const(c) = &k.kind else {
                panic!("{} compares with a constant", n.name)
            };
            c.format.real_of(c.code)
        })
        .collect();
    assert_eq!(thresholds, [-0.5, -1.0, -2.0, -3.0, -4.0]);
    let seg = net.nodes.iter().find(|n| n.name == "seg").unwrap().output;
    let x = net.inputs[0].format;
    let mut sim = Simulator::new(&net);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), thresholds.len() + 1);
    for (k, line) in lines.iter().enumerate() {
        let interval = line
            .strip_prefix(&format!("{k} x in "))
            .unwrap_or_else(|| panic!("{line}"));
        let (lo, hi) = interval[1..interval.len() - 1].split_once(", ").unwrap();
        let (lo, hi): (f64, f64) = (lo.parse().unwrap(), hi.parse().unwrap());
        for end in [lo, hi] {
            assert!(
                thresholds.contains(&end) || end == net.inputs[0].min || end == net.inputs[0].max,
                "{line}: {end} is no threshold nor an end of x's range"
            );
        }
        // The interval's ends as written, and its middle: `(` leaves the end out.
        let mut probes = vec![(lo + hi) / 2.0];
        if interval.starts_with('[') {
            probes.push(lo);
        } else {
            probes.push(lo + x.lsb());
        }
        if interval.ends_with(']') {
            probes.push(hi);
        }
        for v in probes {
            sim.set_input(0, x.code_of_real(v, false).unwrap());
            sim.set_valid(true);
            sim.settle();
            assert_eq!(sim.value(seg), k as u64, "x = {v}: {line}");
        }
        // Just outside a `(` end the encoder gives the next value.
        if interval.starts_with('(') {
            sim.set_input(0, x.code_of_real(lo, false).unwrap());
            sim.settle();
            assert_eq!(sim.value(seg), k as u64 + 1, "x = {lo}: {line}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--from-cycle A --to-cycle B`: the window's values are the full dump's, nothing outside it
/// is dumped, and the view opens inside it.
#[test]
fn a_cycle_window_dumps_exactly_that_part_of_the_full_waveform() {
    let dir = temp_dir("view-window");
    ok(&glint(
        &dir,
        &["sim", "--random", "300", "--vcd", "full.vcd"],
    ));
    ok(&glint(
        &dir,
        &[
            "sim",
            "--random",
            "300",
            "--vcd",
            "part.vcd",
            "--from-cycle",
            "40",
            "--to-cycle",
            "90",
        ],
    ));
    let full = changes(&dir.join("full.vcd"));
    let part = changes(&dir.join("part.vcd"));
    assert_eq!(
        full.keys().collect::<std::collections::BTreeSet<_>>(),
        part.keys().collect()
    );
    for (name, changes) in &part {
        assert!(
            changes.iter().all(|c| (400..=905).contains(&c.0)),
            "{name} changes outside the window: {changes:?}"
        );
        for t in (400..910).step_by(5) {
            assert_eq!(at(changes, t), at(&full[name], t), "{name} at {t} ns");
        }
    }
    let part_text = std::fs::read_to_string(dir.join("part.vcd")).unwrap();
    assert!(
        part_text.trim_end().ends_with("#910"),
        "ends after cycle 90"
    );
    let view = std::fs::read_to_string(dir.join("part.gtkw")).unwrap();
    // Results flow in every cycle from 5: the first in the window is at 40, where it opens.
    assert!(view.contains("[timestart] 400\n"), "{view}");
    assert!(view.contains("*-5.603548 400 -1"), "{view}");
    // An empty window and one past the run's end are errors, and leave no file.
    for (args, message) in [
        (
            ["--from-cycle", "9", "--to-cycle", "8"],
            "--from-cycle 9 is after --to-cycle 8",
        ),
        (
            ["--from-cycle", "400", "--to-cycle", "500"],
            "--from-cycle 400 is past the run's end: it has 305 cycles",
        ),
    ] {
        let mut all = vec!["sim", "--random", "300", "--vcd", "bad.vcd"];
        all.extend(args);
        let out = glint(&dir, &all);
        assert_eq!(out.status.code(), Some(1));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(message), "{stderr}");
        assert!(!dir.join("bad.vcd").exists() && !dir.join("bad.gtkw").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
