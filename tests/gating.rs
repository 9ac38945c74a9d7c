//! Hardware gating (issue 12): the gated shading pipelines and cos^n block give the ungated ones'
//! outputs on dense input grids, on every code of the cos^n block and on every shipped scene
//! (through the render code path); the kernel gives the reference simulator's signals in every
//! cycle on them; the gating reaches the kernel (a group per enable, fewer ops evaluated); the
//! render's held-pixel counts are the reference simulator's.
//!
//! The ungated pipelines are the gated files with every gating flag (`live_*`) tied to 1: every
//! gated enable is then its stage's valid bit and every selecting multiplexer passes the path.

mod common;

use common::Recorder;
use glint::accuracy::{Backend, KernelBackend, SimBackend};
use glint::kernel::{Options, Program, Stream};
use glint::netlist::{self, InstanceSwap, Netlist};
use glint::render::{self, Binding};
use glint::scene;

/// The pipelines that gate, and the cos^n blocks a shading pipeline may instance.
const SHADING: [&str; 2] = ["shade_blinn_gated", "shade_phong_gated"];
const COS_N: [&str; 6] = [
    "fig2_cosn",
    "fig2_onepct",
    "cosn_visual",
    "fig2_paper",
    "fig2_cheb2",
    "fig2_rangered",
];

fn gated(name: &str, swaps: &[InstanceSwap]) -> Netlist {
    netlist::load_swapped(name, swaps).unwrap()
}

fn ungated(name: &str, swaps: &[InstanceSwap]) -> Netlist {
    let net =
        netlist::load_swapped_edited(name, swaps, &mut glint::specialize::tie_gates_open).unwrap();
    assert!(
        net.signals
            .iter()
            .all(|s| !s.name.rsplit('.').next().unwrap().starts_with("live_")
                || matches!(s.driver, glint::netlist::Driver::Node(n)
                    if matches!(net.nodes[n].kind, glint::component::Primitive::Const(_)))),
        "{name}: every flag tied"
    );
    net
}

fn swaps(block: &str) -> Vec<InstanceSwap> {
    if block == "fig2_cosn_gated" {
        Vec::new()
    } else {
        vec![format!("cosn={block}").parse().unwrap()]
    }
}

/// Codes of the 25 shading inputs (in the grid's port order) for each row of reals.
fn codes_of(net: &Netlist, rows: &[[f64; 25]]) -> Vec<u64> {
    let order: Vec<usize> = glint::reference::shade::INPUTS
        .iter()
        .map(|name| net.inputs.iter().position(|p| p.name == *name).unwrap())
        .collect();
    let mut codes = Vec::with_capacity(rows.len() * 25);
    for row in rows {
        let mut line = vec![0; net.inputs.len()];
        for (k, &p) in order.iter().enumerate() {
            let f = net.inputs[p].format;
            let v = row[k].clamp(net.inputs[p].min, net.inputs[p].max);
            line[p] = f.code_of_real(v, false).unwrap();
        }
        codes.extend(line);
    }
    codes
}

/// The shading grid, and the same grid with the specular light off (ks·Il = 0 in every
/// channel) and with ks = 0, so that every gate opens and closes.
fn dense_rows() -> Vec<[f64; 25]> {
    let grid = glint::accuracy::shade::grid_reals(None);
    let mut rows = grid.clone();
    for (i, row) in grid.iter().enumerate().step_by(3) {
        let mut r = *row;
        if i % 2 == 0 {
            r[15..18].copy_from_slice(&[0.0; 3]);
        } else {
            r[19..22].copy_from_slice(&[0.0; 3]);
        }
        rows.push(r);
    }
    rows
}

#[test]
fn gated_shading_gives_the_ungated_outputs_on_dense_grids() {
    let rows = dense_rows();
    for name in SHADING {
        for block in ["fig2_cosn_gated", "fig2_onepct", "cosn_visual"] {
            let (g, u) = (gated(name, &swaps(block)), ungated(name, &swaps(block)));
            let codes = codes_of(&g, &rows);
            let want = KernelBackend.eval(&u, &codes).unwrap();
            assert_eq!(want.len(), rows.len() * 3);
            let got = KernelBackend.eval(&g, &codes).unwrap();
            let first = want.iter().zip(&got).position(|(a, b)| a != b);
            assert_eq!(first, None, "{name} with {block}: output {first:?} differs");
            // The reference simulator on a slice of the same rows.
            let part = &codes[..60_000 * 25];
            assert_eq!(
                SimBackend.eval(&g, part).unwrap(),
                want[..60_000 * 3],
                "{name} with {block}: reference simulator"
            );
        }
    }
}

#[test]
fn every_cos_n_block_gives_zero_at_cos_zero_for_n_from_one() {
    // What the shading pipelines' cos^n gate relies on: cos = 0 with n >= 1 gives 0 in every
    // shipped block (0^0 = 1 is not gated).
    for block in COS_N {
        let net = netlist::load(block).unwrap();
        let codes: Vec<u64> = (1..=1000).flat_map(|n| [0, n]).collect();
        let out = KernelBackend.eval(&net, &codes).unwrap();
        assert!(out.iter().all(|&y| y == 0), "{block}: {out:?}");
    }
}

#[test]
fn gated_cos_n_gives_the_ungated_outputs_on_every_cosine_code() {
    let (g, u) = (
        gated("fig2_cosn_gated", &[]),
        ungated("fig2_cosn_gated", &[]),
    );
    let mut codes = Vec::new();
    // every cosine code at the exponents where the 2^x gate opens and closes, and every n on
    // every 32nd cosine code
    for n in [
        0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 16, 20, 36, 50, 100, 200, 500, 999, 1000,
    ] {
        for cos in 0..=32768u64 {
            codes.extend([cos, n]);
        }
    }
    for n in 0..=1000 {
        for cos in (0..=32768u64).step_by(32) {
            codes.extend([cos, n]);
        }
    }
    let want = KernelBackend.eval(&u, &codes).unwrap();
    assert_eq!(KernelBackend.eval(&g, &codes).unwrap(), want);
    assert_eq!(
        SimBackend.eval(&g, &codes[..400_000]).unwrap(),
        want[..200_000]
    );
    // The gate closes on a large share of these rows.
    let gated_rows = held_counts(&g, &codes);
    assert!(gated_rows[0] > 100_000, "{gated_rows:?}");
}

/// The cycles each `hold_*` flag is 1, by the kernel (`render::program`) on one stream.
fn held_counts(net: &Netlist, codes: &[u64]) -> Vec<u64> {
    let width = net.inputs.len();
    let stream = Stream {
        codes: codes.to_vec(),
        valid: vec![true; codes.len() / width],
    };
    render::program(net)
        .run_stream(&stream, Options::default())
        .unwrap()
        .counts
}

fn scene_files() -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir("scenes")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .map(|p| p.display().to_string())
        .collect();
    files.sort();
    assert!(files.len() >= 4, "{files:?}");
    files
}

#[test]
fn every_shipped_scene_renders_the_same_gated_and_ungated() {
    for file in scene_files() {
        let scene = scene::load(&file).unwrap();
        let frame = scene::front_end(&scene);
        for name in SHADING {
            let (g, u) = (gated(name, &[]), ungated(name, &[]));
            let binding = Binding::new(&g).unwrap();
            let rows = render::quantise(&g, &binding, &scene, &frame).unwrap();
            assert_eq!(
                rows,
                render::quantise(&u, &binding, &scene, &frame).unwrap()
            );
            let want = render::simulate(&render::program(&u), &rows, &mut |_| {}).unwrap();
            let got = render::simulate(&render::program(&g), &rows, &mut |_| {}).unwrap();
            assert_eq!(got.outputs, want.outputs, "{file}, {name}");
            assert_eq!(got.cycles, want.cycles, "{file}, {name}");
            // Tied to 1, no flag holds anything.
            assert!(want.held.iter().all(|&h| h == 0), "{file}, {name}");
            let paths: Vec<String> = render::gated_paths(&g).into_iter().map(|p| p.0).collect();
            println!("{file} {name}: {paths:?} {:?} of {}", got.held, rows.len());
        }
    }
}

/// The covered pixels of a scene as a stimulus, with a bubble after every seventh pixel and a
/// stretch of 40 after every 500th.
fn scene_stimulus(net: &Netlist, file: &str, pixels: usize) -> glint::stimulus::Stimulus {
    let scene = scene::load(file).unwrap();
    let frame = scene::front_end(&scene);
    let binding = Binding::new(net).unwrap();
    let rows = render::quantise(net, &binding, &scene, &frame).unwrap();
    let mut stimulus = glint::stimulus::from_codes(
        net,
        rows.codes
            .chunks(rows.inputs)
            .take(pixels)
            .map(<[u64]>::to_vec),
    );
    let mut with_bubbles = Vec::new();
    for (i, row) in stimulus.rows.drain(..).enumerate() {
        let bubbles = if i % 500 == 499 {
            40
        } else {
            (i % 7 == 6) as usize
        };
        for _ in 0..bubbles {
            with_bubbles.push(glint::stimulus::Row {
                valid: false,
                ..row.clone()
            });
        }
        with_bubbles.push(row);
    }
    stimulus.rows = with_bubbles;
    stimulus
}

#[test]
fn the_kernel_gives_the_reference_signals_in_every_cycle_of_the_gated_pipelines() {
    for name in SHADING {
        let net = gated(name, &[]);
        for file in ["scenes/backlit.ron", "scenes/spheres.ron"] {
            let stimulus = scene_stimulus(&net, file, 3000);
            let mut want = Recorder::default();
            let reference =
                glint::sim::run(&net, &stimulus, &mut want, None).expect("reference runs");
            // Counts of the hold flags from the reference's own signals.
            let flags: Vec<u32> = render::gated_paths(&net).iter().map(|p| p.1).collect();
            let from_reference: Vec<u64> = flags
                .iter()
                .map(|&s| {
                    want.cycles
                        .iter()
                        .filter(|(_, v)| v[s as usize] != 0)
                        .count() as u64
                })
                .collect();
            assert!(from_reference.iter().any(|&c| c > 0), "{name} {file}");
            let program = render::program(&net);
            for backend in [
                glint::kernel::Backend::Native,
                glint::kernel::Backend::Lanes,
            ] {
                let options = Options {
                    backend,
                    ..Options::default()
                };
                let mut got = Recorder::default();
                let outcome = program
                    .run(&stimulus, Some(&mut got), None, options)
                    .unwrap();
                assert_eq!(outcome.results, reference.results, "{name} {file}");
                assert_eq!(got.cycles.len(), want.cycles.len(), "{name} {file}");
                for ((c, a), (_, b)) in want.cycles.iter().zip(&got.cycles) {
                    if a != b {
                        let s = a.iter().zip(b).position(|(x, y)| x != y).unwrap();
                        panic!(
                            "{name} {file} ({backend:?}): cycle {c}, `{}` differs",
                            net.signals[s].name
                        );
                    }
                }
                // The counts, untraced (native, and lanes as the render runs them).
                let run = program
                    .run_stream(&Stream::from_stimulus(&stimulus), options)
                    .unwrap();
                assert_eq!(run.counts, from_reference, "{name} {file} {backend:?}");
            }
            let lanes = program.run_batch(&[Stream::from_stimulus(&stimulus)], Options::default());
            assert_eq!(lanes[0].as_ref().unwrap().counts, from_reference);
        }
    }
}

#[test]
fn each_enable_is_its_own_source_group_and_gating_saves_ops() {
    for b in glint::builtin::BUILTINS {
        let program = Program::new(&netlist::load(b.name).unwrap());
        assert!(
            program.source_groups() < 64,
            "{}: {}",
            b.name,
            program.source_groups()
        );
    }
    // Ops evaluated on one stream of every covered pixel, gated against ungated: on the scenes
    // as shipped (printed: docs/shading.md), and with their specular light off (ks·Il = 0: the
    // ungated pipeline's normaliser of H and cos^n block toggle on every pixel for nothing), where
    // the gated pipeline must skip them.
    for name in SHADING {
        for file in ["scenes/backlit.ron", "scenes/spheres.ron"] {
            let (g, u) = (gated(name, &[]), ungated(name, &[]));
            let scene = scene::load(file).unwrap();
            let frame = scene::front_end(&scene);
            let rows = render::quantise(&g, &Binding::new(&g).unwrap(), &scene, &frame).unwrap();
            let ks: Vec<usize> = ["ks_r", "ks_g", "ks_b"]
                .iter()
                .map(|k| g.inputs.iter().position(|p| p.name == *k).unwrap())
                .collect();
            let mut dark = rows.codes.clone();
            for row in dark.chunks_mut(rows.inputs) {
                for &k in &ks {
                    row[k] = 0;
                }
            }
            let ops = |net: &Netlist, codes: &[u64]| {
                let stream = Stream {
                    codes: codes.to_vec(),
                    valid: vec![true; rows.len()],
                };
                Program::new(net)
                    .run_stream(&stream, Options::default())
                    .unwrap()
                    .ops_evaluated
            };
            let (before, after) = (ops(&u, &rows.codes), ops(&g, &rows.codes));
            let (dark_before, dark_after) = (ops(&u, &dark), ops(&g, &dark));
            println!(
                "{name} {file}: {} pixels, ops evaluated ungated {before}, gated {after} \
                 ({:.3}×); ks = 0: ungated {dark_before}, gated {dark_after} ({:.3}×)",
                rows.len(),
                after as f64 / before as f64,
                dark_after as f64 / dark_before as f64
            );
            assert!(
                (dark_after as f64) < 0.95 * dark_before as f64,
                "{name} {file}: {dark_after} against {dark_before}"
            );
        }
    }
}

#[test]
fn render_json_counts_the_held_pixels_per_path() {
    let scene = "tests/render/small.ron";
    let tmp = common::temp_dir("gating-render");
    let out = tmp.join("out.png");
    let run = |pipeline: &str| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
            .args(["render", scene, "--pipeline", pipeline, "--json", "-o"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let v = run("shade_blinn_gated");
    let counts = v["pixels_gated"].as_object().unwrap();
    let keys: Vec<&str> = counts.keys().map(String::as_str).collect();
    assert_eq!(keys, ["cosn", "cosn.exp2", "diffuse", "normaliser_h"]);
    // The same counts as the simulation in the library, each at most the covered pixels.
    let net = gated("shade_blinn_gated", &[]);
    let s = scene::load(scene).unwrap();
    let frame = scene::front_end(&s);
    let rows = render::quantise(&net, &Binding::new(&net).unwrap(), &s, &frame).unwrap();
    let sim = render::simulate(&render::program(&net), &rows, &mut |_| {}).unwrap();
    for ((path, _), held) in render::gated_paths(&net).iter().zip(&sim.held) {
        assert_eq!(counts[path].as_u64(), Some(*held), "{path}");
        assert!(*held <= v["covered_pixels"].as_u64().unwrap());
    }
    assert!(counts["diffuse"].as_u64().unwrap() > 0);
    let plain = run("tests/render/shade_fixture.ron");
    assert_eq!(plain["pixels_gated"], serde_json::json!({}));
    let _ = std::fs::remove_file(&out);
}
