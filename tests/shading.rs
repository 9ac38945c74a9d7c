//! The shading pipelines (shade_blinn, shade_phong) against an independent f64 model of the
//! formula, exact codes on chosen inputs, `--instance` swaps and their errors, and the visually
//! exact cos^n block over every code.

mod common;

use glint::accuracy::{self, Backend, KernelBackend, Options, SimBackend};
use glint::netlist::{self, InstanceSwap, Netlist};
use std::path::Path;

/// The port order of the shading pipelines' inputs.
const PORTS: [&str; 25] = [
    "nx", "ny", "nz", "lx", "ly", "lz", "vx", "vy", "vz", "ka_r", "ka_g", "ka_b", "kd_r", "kd_g",
    "kd_b", "ks_r", "ks_g", "ks_b", "n", "il_r", "il_g", "il_b", "ia_r", "ia_g", "ia_b",
];

/// The formula, written here again from SHADING_NOTES.md without glint's code: the 8-bit code
/// of each channel.
fn model(phong: bool, x: &[f64; 25]) -> [i64; 3] {
    let len = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let n = [x[0] / len, x[1] / len, x[2] / len];
    let (l, v) = ([x[3], x[4], x[5]], [x[6], x[7], x[8]]);
    let d = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
    let diffuse = d(n, l).max(0.0);
    let spec_cos = if phong {
        2.0 * d(n, l) * d(n, v) - d(l, v)
    } else {
        let h = [l[0] + v[0], l[1] + v[1], l[2] + v[2]];
        d(n, h) / d(h, h).sqrt()
    }
    .max(0.0);
    let spec = if x[18] == 0.0 {
        1.0
    } else {
        spec_cos.powf(x[18])
    };
    std::array::from_fn(|c| {
        let i = x[22 + c] * x[9 + c] + x[19 + c] * (x[12 + c] * diffuse + x[15 + c] * spec);
        ((255.0 * i + 0.5).floor() as i64).clamp(0, 255)
    })
}

/// Rows of input codes for the reals (in [`PORTS`] order), and the reals the codes stand for.
fn codes_of(net: &Netlist, rows: &[[f64; 25]]) -> (Vec<u64>, Vec<[f64; 25]>) {
    let mut codes = Vec::new();
    let mut reals = Vec::new();
    for row in rows {
        let mut line = vec![0; net.inputs.len()];
        let mut real = [0.0; 25];
        for (k, name) in PORTS.iter().enumerate() {
            let p = net.inputs.iter().position(|p| p.name == *name).unwrap();
            let f = net.inputs[p].format;
            line[p] = f.code_of_real(row[k], false).unwrap();
            real[k] = f.real_of(line[p]);
        }
        codes.extend(line);
        reals.push(real);
    }
    (codes, reals)
}

/// The pipeline's r, g, b codes for each row.
fn run(net: &Netlist, codes: &[u64]) -> Vec<[i64; 3]> {
    let out = KernelBackend.eval(net, codes).unwrap();
    let port = |name: &str| net.outputs.iter().position(|p| p.name == name).unwrap();
    let (r, g, b) = (port("r"), port("g"), port("b"));
    out.chunks(net.outputs.len())
        .map(|o| [o[r] as i64, o[g] as i64, o[b] as i64])
        .collect()
}

/// A deterministic generator (splitmix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn unit(&mut self) -> [f64; 3] {
        loop {
            let v = [
                2.0 * self.next() - 1.0,
                2.0 * self.next() - 1.0,
                2.0 * self.next() - 1.0,
            ];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if (0.2..=1.0).contains(&l) {
                return v.map(|c| c / l);
            }
        }
    }
}

/// Random scenes' pixels: unit L and V at most 120° apart, normals of length 0.7..1 (a third of
/// them within a few degrees of H, where the highlight is), random materials and lights, n
/// from the shipped scenes' range.
fn random_rows(count: usize, seed: u64) -> Vec<[f64; 25]> {
    let mut rng = Rng(seed);
    let mut rows = Vec::new();
    while rows.len() < count {
        let (l, v) = (rng.unit(), rng.unit());
        if l.iter().zip(v).map(|(a, b)| a * b).sum::<f64>() < -0.5 {
            continue;
        }
        let mut n = rng.unit();
        if rows.len() % 3 == 0 {
            let h = [l[0] + v[0], l[1] + v[1], l[2] + v[2]];
            let jitter = rng.unit();
            let t = 0.05 * rng.next();
            n = std::array::from_fn(|j| h[j] + t * jitter[j]);
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            n = n.map(|c| c / len);
        }
        let scale = 0.7 + 0.3 * rng.next();
        let mut row = [0.0; 25];
        for j in 0..3 {
            row[j] = n[j] * scale;
            row[3 + j] = l[j];
            row[6 + j] = v[j];
        }
        for slot in row.iter_mut().skip(9).take(9) {
            *slot = rng.next();
        }
        row[18] = [0.0, 1.0, 5.0, 20.0, 80.0, 200.0, 1000.0][rows.len() % 7];
        for j in 0..3 {
            row[19 + j] = rng.next();
            row[22 + j] = 0.3 * rng.next();
        }
        rows.push(row);
    }
    rows
}

/// The largest error in levels, per n in `n_of` order.
fn worst_by_n(phong: bool, net: &Netlist, rows: &[[f64; 25]]) -> Vec<(f64, i64)> {
    let (codes, reals) = codes_of(net, rows);
    let got = run(net, &codes);
    let mut by_n: Vec<(f64, i64)> = Vec::new();
    for (real, out) in reals.iter().zip(got) {
        let want = model(phong, real);
        let err = (0..3).map(|c| (out[c] - want[c]).abs()).max().unwrap();
        match by_n.iter_mut().find(|(n, _)| *n == real[18]) {
            Some(e) => e.1 = e.1.max(err),
            None => by_n.push((real[18], err)),
        }
    }
    by_n.sort_by(|a, b| a.0.total_cmp(&b.0));
    by_n
}

fn swap(text: &str) -> Vec<InstanceSwap> {
    vec![text.parse().unwrap()]
}

#[test]
fn pipelines_against_an_independent_model() {
    let rows = random_rows(21_000, 7);
    // Bounds in 8-bit levels: the shipped fig2_cosn within its declared max_levels (14 and 13
    // on the shading grid), the visually exact block within one level up to n = 20 and within
    // the u1.15 cosine's own rounding (docs/shading.md) at n = 1000.
    for (name, phong) in [("shade_blinn", false), ("shade_phong", true)] {
        let net = netlist::load(name).unwrap();
        let declared = net.reference.as_ref().unwrap().max_levels.unwrap() as i64;
        for (n, err) in worst_by_n(phong, &net, &rows) {
            assert!(err <= declared, "{name}, n = {n}: {err} levels");
        }
        let visual = netlist::load_swapped(name, &swap("cosn=cosn_visual")).unwrap();
        for (n, err) in worst_by_n(phong, &visual, &rows) {
            let bound = match n as u32 {
                0..=20 => 1,
                21..=200 => 2,
                _ => 8,
            };
            assert!(
                err <= bound,
                "{name} with cosn_visual, n = {n}: {err} levels"
            );
        }
    }
}

#[test]
fn glints_reference_is_the_independent_model() {
    // glint's Shade reference (what `glint accuracy` and `glint sim` measure against) gives the
    // same codes as the model above on every row of the shading grid's first L, V pair.
    for (model_name, phong) in [
        (glint::reference::shade::Model::Blinn, false),
        (glint::reference::shade::Model::Phong, true),
    ] {
        for row in glint::accuracy::shade::grid_reals(None)
            .iter()
            .take(513 * 3 * 11 * 3)
        {
            let exact: Vec<i64> = (0..3)
                .map(|c| glint::reference::shade::exact_code(model_name, row, c) as i64)
                .collect();
            assert_eq!(exact, model(phong, row).to_vec(), "{row:?}");
        }
    }
}

#[test]
fn exact_codes_on_chosen_inputs() {
    let z = [0.0, 0.0, 1.0];
    let row = |n: [f64; 3],
               l: [f64; 3],
               v: [f64; 3],
               k: [f64; 9],
               shininess: f64,
               il: [f64; 3],
               ia: [f64; 3]| {
        let mut r = [0.0; 25];
        r[..3].copy_from_slice(&n);
        r[3..6].copy_from_slice(&l);
        r[6..9].copy_from_slice(&v);
        r[9..18].copy_from_slice(&k);
        r[18] = shininess;
        r[19..22].copy_from_slice(&il);
        r[22..25].copy_from_slice(&ia);
        r
    };
    let s = 0.6;
    let rows = [
        // N = L = V: cos ψ = cos γ = 1, cos^n = 1 for every n. r: 0.25·0.5 + 1·(0.5 + 0.25) =
        // 0.875 → ⌊223.125 + ½⌋ = 223; g: 1 + 1 + 1 saturates at 255; b: all zero.
        row(
            z,
            z,
            z,
            [0.25, 1.0, 0.0, 0.5, 1.0, 0.0, 0.25, 1.0, 0.0],
            1000.0,
            [1.0, 1.0, 1.0],
            [0.5, 1.0, 0.0],
        ),
        // Facing away (N = −L = −V): only ambient, 0.5·0.5 = 0.25 → 64 (63.75 rounds up), and
        // n = 0 still adds ks·Il: g = 0.5·1 → 128 (127.5 rounds up).
        row(
            [0.0, 0.0, -0.8],
            z,
            z,
            [0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.5, 0.0],
            0.0,
            [1.0, 1.0, 1.0],
            [0.5, 0.5, 0.5],
        ),
        // A normal of length 0.6 along x, L along x, V along z: cos ψ = 1; Blinn: H at 45°,
        // cos γ = 0.7071, cos² γ = 0.5; r: kd 0.5 + ks 0.5·0.5 = 0.75 → 191 (191.25).
        row(
            [s, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            z,
            [0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0, 0.0],
            2.0,
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
        ),
    ];
    let blinn = netlist::load("shade_blinn").unwrap();
    let (codes, _) = codes_of(&blinn, &rows);
    assert_eq!(
        run(&blinn, &codes),
        vec![[223, 255, 0], [64, 128, 0], [191, 0, 0]]
    );
    // Phong on the third row: R·V = 2·1·0 − 0 = 0, so only the diffuse term: 0.5 → 128.
    let phong = netlist::load("shade_phong").unwrap();
    let (codes, _) = codes_of(&phong, &rows);
    assert_eq!(
        run(&phong, &codes),
        vec![[223, 255, 0], [64, 128, 0], [128, 0, 0]]
    );
    // Every cos^n block glint ships gives the same codes here (cos^n is exactly 1, or n = 0).
    for block in ["fig2_onepct", "fig2_cheb2", "fig2_rangered", "cosn_visual"] {
        let net = netlist::load_swapped("shade_blinn", &swap(&format!("cosn={block}"))).unwrap();
        let (codes, _) = codes_of(&net, &rows[..2]);
        assert_eq!(
            run(&net, &codes),
            vec![[223, 255, 0], [64, 128, 0]],
            "{block}"
        );
    }
}

#[test]
fn kernel_and_reference_simulator_agree_on_the_shading_pipelines() {
    let rows = random_rows(600, 3);
    for name in ["shade_blinn", "shade_phong"] {
        let net = netlist::load(name).unwrap();
        let (codes, _) = codes_of(&net, &rows);
        assert_eq!(
            KernelBackend.eval(&net, &codes).unwrap(),
            SimBackend.eval(&net, &codes).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn instance_swaps_keep_the_latency_and_change_the_block() {
    let base = netlist::load("shade_blinn").unwrap();
    let latency = glint::netlist::valid_latency(&base).unwrap();
    assert_eq!(latency, 13);
    for block in ["fig2_onepct", "fig2_cheb2", "fig2_rangered", "cosn_visual"] {
        let net = netlist::load_swapped("shade_blinn", &swap(&format!("cosn={block}"))).unwrap();
        assert_eq!(
            glint::netlist::valid_latency(&net),
            Some(latency),
            "{block}"
        );
        assert!(net.nodes.iter().any(|n| n.name.starts_with("cosn.")));
    }
    // fig2_onepct's u1.16 cosine is fed the pipeline's u1.15 through a lossless conversion.
    let onepct = netlist::load_swapped("shade_blinn", &swap("cosn=fig2_onepct")).unwrap();
    assert!(onepct.nodes.iter().any(|n| n.name == "cosn_cos_widened"));
    // The swap really changes the outputs: on the grid the blocks differ.
    let rows = random_rows(3000, 11);
    let (codes, _) = codes_of(&base, &rows);
    assert_ne!(run(&base, &codes), run(&onepct, &codes));
    // Nested instances by dotted name.
    let nested = netlist::load_swapped("shade_blinn", &swap("cosn.exp2=exp2_cubic")).unwrap();
    assert!(nested
        .nodes
        .iter()
        .any(|n| n.name.starts_with("cosn.exp2.")));
}

fn swap_error(pipeline: &str, swaps: &[InstanceSwap]) -> String {
    match netlist::load_swapped(pipeline, swaps) {
        Ok(_) => panic!("{pipeline} with {swaps:?} loaded"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn swaps_that_do_not_fit_are_errors_naming_both_pipelines_and_the_port() {
    let e = swap_error("shade_blinn", &swap("cosn=fig5_exp2"));
    assert!(
        e.contains("`fig5_exp2` does not fit instance `cosn` (`fig2_cosn`)"),
        "{e}"
    );
    assert!(e.contains("input port `x`"), "{e}");
    let e = swap_error("shade_blinn", &swap("cosm=fig2_onepct"));
    assert!(
        e.contains("no instance `cosm`") && e.contains("cosn"),
        "{e}"
    );

    let dir = common::temp_dir("shading-swaps");
    let cosn = glint::builtin::find("fig2_cosn").unwrap().text;
    // A narrower cosine would lose bits.
    let narrow = dir.join("narrow.ron");
    std::fs::write(
        &narrow,
        cosn.replace(
            "format: \"u1.15\", min: 0.0, max: 1.0, doc: \"cosine",
            "format: \"u1.14\", min: 0.0, max: 1.0, doc: \"cosine",
        )
        .replace("name: \"fig2_cosn\"", "name: \"narrow\""),
    )
    .unwrap();
    let spec = format!("cosn={}", narrow.display());
    let e = swap_error("shade_blinn", &swap(&spec));
    assert!(
        e.contains("`narrow` does not fit instance `cosn` (`fig2_cosn`)"),
        "{e}"
    );
    assert!(
        e.contains("input port `cos` is u1.14 in `narrow` and u1.15 in `fig2_cosn`"),
        "{e}"
    );
    // A different output format.
    let wide_out = dir.join("wide_out.ron");
    std::fs::write(
        &wide_out,
        cosn.replace(
            "(name: \"spec\", format: \"u1.15\"",
            "(name: \"spec\", format: \"u2.15\"",
        )
        .replace("name: \"fig2_cosn\"", "name: \"wide_out\""),
    )
    .unwrap();
    let e = swap_error(
        "shade_blinn",
        &swap(&format!("cosn={}", wide_out.display())),
    );
    assert!(
        e.contains("output port `spec` is u2.15 in `wide_out` and u1.15 in `fig2_cosn`"),
        "{e}"
    );
    // A block slower than the slot.
    let slow = dir.join("slow.ron");
    let text = cosn
        .replace("name: \"fig2_cosn\"", "name: \"slow\"")
        .replace("from: \"exp2.y\"", "from: \"later_y\"")
        .replace("out_valid: \"exp2.out_valid\"", "out_valid: \"later_v\"")
        .replace("    components: [\n", "    components: [\n        Reg(name: \"late_y\", d: \"exp2.y\"),\n        Reg(name: \"late_v\", d: \"exp2.out_valid\"),\n        Reg(name: \"later_y\", d: \"late_y\"),\n        Reg(name: \"later_v\", d: \"late_v\"),\n");
    std::fs::write(&slow, text).unwrap();
    let e = swap_error("shade_blinn", &swap(&format!("cosn={}", slow.display())));
    assert!(
        e.contains("`slow` (swapped in for `fig2_cosn` by --instance cosn="),
        "{e}"
    );
    assert!(e.contains("takes 7 cycles"), "{e}");
    assert!(e.contains("slot, `latency: 6`"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_command_takes_instance() {
    let dir = common::temp_dir("shading-cli");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let _ = root;
    let run = |args: &[&str]| common::glint(&dir, args);
    for args in [
        vec!["check", "shade_blinn", "--instance", "cosn=fig2_onepct"],
        vec![
            "report",
            "shade_phong",
            "--instance",
            "cosn=cosn_visual",
            "--no-yosys",
        ],
        vec![
            "export",
            "verilog",
            "shade_blinn",
            "--instance",
            "cosn=fig2_onepct",
            "-o",
            "out.v",
        ],
        vec![
            "sim",
            "shade_blinn",
            "--instance",
            "cosn=fig2_onepct",
            "--random",
            "50",
            "--no-vcd",
        ],
    ] {
        common::ok(&run(&args));
    }
    let bad = run(&[
        "sim",
        "shade_blinn",
        "--instance",
        "cosn=fig5_exp2",
        "--no-vcd",
    ]);
    assert!(!bad.status.success());
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("fig5_exp2") && stderr.contains("fig2_cosn") && stderr.contains("`x`"),
        "{stderr}"
    );
    let malformed = run(&["check", "shade_blinn", "--instance", "cosn"]);
    assert!(!malformed.status.success());
    assert!(String::from_utf8_lossy(&malformed.stderr).contains("NAME=PIPELINE"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn accuracy_and_stress_on_a_shading_pipeline() {
    let net = netlist::load("shade_blinn").unwrap();
    let report = accuracy::shade::measure(&net, &KernelBackend, Some(40_000), None, None).unwrap();
    assert!(
        report.rows >= 30_000 && report.rows <= 40_000,
        "{}",
        report.rows
    );
    assert!(report.max_levels <= 14.0);
    assert!(report.holds());
    let dir = common::temp_dir("shading-stress");
    let out = common::ok(&common::glint(
        &dir,
        &["stress", "shade_phong", "--limit", "5000", "--json"],
    ));
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(json["range_violations"], 0, "{json}");
    assert_eq!(json["overflow_events"], 0, "{json}");
    assert_eq!(json["fixed_point_violations"], 0, "{json}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The cos^n values of every cosine code at each n in `ns`, measured as the accuracy module does.
fn visual_sweep(ns: Option<Vec<f64>>) -> glint::accuracy::Report {
    let net = netlist::load("cosn_visual").unwrap();
    let options = Options {
        outer: ns,
        ..Options::default()
    };
    accuracy::measure(&net, &KernelBackend, &options, None).unwrap()
}

#[test]
fn cosn_visual_is_within_2_to_the_minus_9_and_monotonic() {
    // Every cosine code for a spread of n (every n: the ignored test below).
    let ns: Vec<f64> = vec![
        0.0, 1.0, 2.0, 3.0, 5.0, 8.0, 13.0, 36.0, 100.0, 250.0, 500.0, 998.0, 999.0, 1000.0,
    ];
    let r = visual_sweep(Some(ns));
    assert_eq!(r.evaluations, 14 * 65537);
    assert!(
        r.at_codes.max_abs.error <= 2f64.powi(-9),
        "{:?}",
        r.at_codes.max_abs
    );
    assert_eq!(r.monotonic_violations, 0);
    let net = netlist::load("cosn_visual").unwrap();
    assert_eq!(net.rom_bits(), 513 * 16);
}

/// Every cosine code × every n from 0 to 1000 (65.6 M evaluations): `cargo test --release --
/// --ignored`.
#[test]
#[ignore]
fn cosn_visual_every_code_every_n() {
    let r = visual_sweep(None);
    assert!(r.exhaustive);
    assert!(
        r.at_codes.max_abs.error <= 2f64.powi(-9),
        "{:?}",
        r.at_codes.max_abs
    );
    assert_eq!(r.monotonic_violations, 0);
}
