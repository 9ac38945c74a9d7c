//! The check that a specialised pipeline gives the general one's output codes: both simulated
//! on the same rows, every combination of input codes inside the specialised ports' ranges
//! when there are few enough, else random ones and the corners, with bubbles between.

use crate::error::{Error, Result};
use crate::kernel::{Options, Program};
use crate::netlist::ranges::port_ranges;
use crate::netlist::Netlist;
use crate::sim::{self, NoTrace};
use crate::stimulus::{Row, SplitMix64, Stimulus};
use serde::Serialize;

/// Which simulator runs the two pipelines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// The compiled kernel.
    Kernel,
    /// The reference simulator.
    Reference,
}

/// What the check compared.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Equivalence {
    /// Valid rows compared.
    pub rows: usize,
    /// Whether they were every combination of input codes in range.
    pub exhaustive: bool,
    /// Results whose codes or cycle differ.
    pub mismatches: usize,
    /// The first of them, described.
    pub first_mismatch: Option<String>,
}

/// Simulates `general` and `special` on the same rows: every combination of the codes inside
/// `special`'s port ranges when there are at most `limit`, else `limit` random ones (seeded)
/// and every corner; one row in eight is a bubble, and the run starts with bubbles.
pub fn check(
    general: &Netlist,
    special: &Netlist,
    limit: usize,
    seed: u64,
    backend: Backend,
) -> Result<Equivalence> {
    if general.inputs.len() != special.inputs.len()
        || general
            .inputs
            .iter()
            .zip(&special.inputs)
            .any(|(g, s)| g.name != s.name || g.format != s.format)
    {
        return Err(Error::new("the two pipelines have different input ports"));
    }
    let ranges = port_ranges(special);
    let total = ranges.iter().try_fold(1u128, |acc, &(lo, hi)| {
        acc.checked_mul((hi - lo + 1) as u128)
    });
    let exhaustive = total.is_some_and(|t| t <= limit as u128);
    let code = |p: usize, int: i128| special.inputs[p].format.code_of(int);
    let mut valid_rows: Vec<Vec<u64>> = Vec::new();
    if exhaustive {
        let mut at: Vec<i128> = ranges.iter().map(|r| r.0).collect();
        'all: loop {
            valid_rows.push(at.iter().enumerate().map(|(p, &i)| code(p, i)).collect());
            for p in 0..at.len() {
                if at[p] < ranges[p].1 {
                    at[p] += 1;
                    continue 'all;
                }
                at[p] = ranges[p].0;
            }
            break;
        }
    } else {
        for corner in 0..1usize << ranges.len().min(16) {
            valid_rows.push(
                ranges
                    .iter()
                    .enumerate()
                    .map(|(p, r)| code(p, if corner >> p & 1 == 1 { r.1 } else { r.0 }))
                    .collect(),
            );
        }
        let mut rng = SplitMix64::new(seed);
        while valid_rows.len() < limit {
            valid_rows.push(
                ranges
                    .iter()
                    .enumerate()
                    .map(|(p, &(lo, hi))| {
                        let span = (hi - lo + 1) as u128;
                        code(p, lo + (rng.next_u64() as u128 % span) as i128)
                    })
                    .collect(),
            );
        }
    }
    let mut stimulus = Stimulus::default();
    let row = |codes: Vec<u64>, valid: bool| Row {
        reals: codes
            .iter()
            .zip(&special.inputs)
            .map(|(&c, p)| p.format.real_of(c))
            .collect(),
        codes,
        valid,
    };
    let first = valid_rows[0].clone();
    for _ in 0..3 {
        stimulus.rows.push(row(first.clone(), false));
    }
    for (i, codes) in valid_rows.into_iter().enumerate() {
        if i % 8 == 7 {
            stimulus.rows.push(row(codes.clone(), false));
        }
        stimulus.rows.push(row(codes, true));
    }
    let run = |net: &Netlist| match backend {
        Backend::Kernel => Program::new(net).run(&stimulus, None, None, Options::default()),
        Backend::Reference => sim::run(net, &stimulus, &mut NoTrace, None),
    };
    let (a, b) = (run(general)?, run(special)?);
    let mut mismatches = 0;
    let mut first_mismatch = None;
    for (ra, rb) in a.results.iter().zip(&b.results) {
        if ra.outputs != rb.outputs || ra.out_cycle != rb.out_cycle {
            mismatches += 1;
            if first_mismatch.is_none() {
                let inputs: Vec<String> = stimulus.rows[ra.row]
                    .codes
                    .iter()
                    .zip(&special.inputs)
                    .map(|(&c, p)| format!("{} = {}", p.name, p.format.decimal_of(c)))
                    .collect();
                first_mismatch = Some(format!(
                    "{}: general {:?} at cycle {}, specialised {:?} at cycle {}",
                    inputs.join(", "),
                    ra.outputs,
                    ra.out_cycle,
                    rb.outputs,
                    rb.out_cycle
                ));
            }
        }
    }
    mismatches += a.results.len().abs_diff(b.results.len());
    Ok(Equivalence {
        rows: a.results.len(),
        exhaustive,
        mismatches,
        first_mismatch,
    })
}

/// What the check on a scene's pixels compared.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PixelEquivalence {
    /// Covered pixels compared.
    pub pixels: usize,
    /// Pixels whose output codes differ.
    pub mismatches: usize,
    /// The first of them (its row in raster order of the covered pixels), described.
    pub first_mismatch: Option<String>,
}

/// Simulates `general` and `special` on the compiled kernel over the same pixel rows (a scene's
/// covered pixels, as `glint render` streams them) and compares every pixel's output codes.
pub fn check_pixels(
    general: &Netlist,
    special: &Netlist,
    rows: &crate::render::Rows,
) -> Result<PixelEquivalence> {
    let run = |net: &Netlist| crate::render::simulate(&Program::new(net), rows, &mut |_| {});
    let (a, b) = (run(general)?, run(special)?);
    let width = a.width.max(1);
    let mut mismatches = 0;
    let mut first_mismatch = None;
    for (i, (ra, rb)) in a
        .outputs
        .chunks(width)
        .zip(b.outputs.chunks(b.width.max(1)))
        .enumerate()
    {
        if ra != rb {
            mismatches += 1;
            first_mismatch.get_or_insert_with(|| {
                format!("pixel row {i}: general {ra:?}, specialised {rb:?}")
            });
        }
    }
    mismatches += a.outputs.len().abs_diff(b.outputs.len()) / width;
    Ok(PixelEquivalence {
        pixels: rows.len(),
        mismatches,
        first_mismatch,
    })
}
