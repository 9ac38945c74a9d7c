//! Helpers shared by the integration tests.
#![allow(dead_code)]

use glint::error::Result;
use glint::format::Format;
use glint::netlist::Netlist;
use glint::sim::Trace;
use glint::stimulus::{self, SplitMix64, Stimulus};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The tool's path, or `None` (after saying so) when it is not on PATH. With
/// `GLINT_REQUIRE_TOOLS=1` (as CI sets) a missing tool fails the test instead, so a CI run can
/// never skip a cross-check silently.
pub fn tool(name: &str) -> Option<PathBuf> {
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|dir| dir.join(name))
            .find(|p| p.is_file())
    });
    if found.is_none() {
        if std::env::var("GLINT_REQUIRE_TOOLS").as_deref() == Ok("1") {
            panic!("`{name}` is not on PATH and GLINT_REQUIRE_TOOLS=1");
        }
        eprintln!("skipped: `{name}` is not on PATH");
    }
    found
}

/// Whether an external tool is on PATH (see [`tool`]).
pub fn have_tool(name: &str) -> bool {
    tool(name).is_some()
}

/// Runs the `glint` binary in `dir`.
pub fn glint(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// The stdout of a run that must have succeeded.
pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// A fresh, empty temporary folder for one test.
pub fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("glint-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Records every signal's code at every cycle.
#[derive(Default)]
pub struct Recorder {
    pub cycles: Vec<Vec<u64>>,
}

impl Trace for Recorder {
    fn cycle(&mut self, _: u64, values: &[u64]) -> Result<()> {
        self.cycles.push(values.to_vec());
        Ok(())
    }
    fn finish(&mut self, _: u64) -> Result<()> {
        Ok(())
    }
}

/// Feeds two traces at once.
pub struct Tee<'a>(pub &'a mut dyn Trace, pub &'a mut dyn Trace);

impl Trace for Tee<'_> {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
        self.0.cycle(cycle, values)?;
        self.1.cycle(cycle, values)
    }
    fn finish(&mut self, cycles: u64) -> Result<()> {
        self.0.finish(cycles)?;
        self.1.finish(cycles)
    }
}

/// Codes of port format `f` worth testing inside [min, max]: the ends and their neighbours,
/// zero, and the codes at and around every constant of the netlist, its negation and its
/// complement to 1, and every power of two and its complement to 1 and negation.
pub fn edge_codes(net: &Netlist, f: Format, min: f64, max: f64) -> Vec<u64> {
    let mut reals = vec![min, max, 0.0, (min + max) / 2.0];
    for node in &net.nodes {
        if let glint::component::Primitive::Const(c) = &node.kind {
            let v = c.format.real_of(c.code);
            reals.extend([v, -v, 1.0 - v]);
        }
    }
    for k in -f.frac - 1..=f.int_bits() + 1 {
        let p = glint::format::pow2(k);
        reals.extend([p, -p, 1.0 - p]);
    }
    let mut codes = Vec::new();
    for r in reals {
        if !(min..=max).contains(&r) {
            continue;
        }
        let Ok(code) = f.code_of_real(r, true) else {
            continue;
        };
        let int = f.int_of(code);
        for d in -2i128..=2 {
            let i = int + d;
            if i < f.min_int() || i > f.max_int() {
                continue;
            }
            let real = i as f64 * f.lsb();
            if (min..=max).contains(&real) {
                codes.push(f.code_of(i));
            }
        }
    }
    codes.sort_unstable();
    codes.dedup();
    codes
}

/// The random stimulus every randomised test uses: `rows` rows in runs of valid rows, single
/// bubbles and stretches of bubbles (some repeating the row before, which the kernel may skip);
/// a quarter of the codes are edge codes of their input ([`edge_codes`]), the rest uniform over
/// the code space (in range of the port's declared bounds or not).
pub fn random_stimulus(net: &Netlist, rows: usize, seed: u64) -> Stimulus {
    let mut rng = SplitMix64::new(seed);
    let edges: Vec<Vec<u64>> = net
        .inputs
        .iter()
        .map(|p| edge_codes(net, p.format, p.min, p.max))
        .collect();
    let mut codes: Vec<Vec<u64>> = Vec::with_capacity(rows);
    let mut valid = Vec::with_capacity(rows);
    while codes.len() < rows {
        let kind = rng.next_u64() % 8;
        let run = match kind {
            0 => 1 + rng.next_u64() % 40, // a stretch of bubbles
            1 => 1,                       // one bubble
            _ => 1 + rng.next_u64() % 12, // valid rows
        } as usize;
        let repeat = rng.next_u64().is_multiple_of(2);
        for _ in 0..run.min(rows - codes.len()) {
            let row = match (repeat && kind == 0, codes.last()) {
                (true, Some(last)) => last.clone(),
                _ => net
                    .inputs
                    .iter()
                    .zip(&edges)
                    .map(|(p, e)| {
                        if rng.next_u64().is_multiple_of(4) && !e.is_empty() {
                            e[rng.next_u64() as usize % e.len()]
                        } else {
                            rng.next_u64() & p.format.mask()
                        }
                    })
                    .collect(),
            };
            codes.push(row);
            valid.push(kind > 1);
        }
    }
    let mut s = stimulus::from_codes(net, codes);
    for (row, v) in s.rows.iter_mut().zip(valid) {
        row.valid = v;
    }
    s
}
