//! The stimulus `glint sim` runs when given none: sweeps that show the datapath at work, chosen
//! by the pipeline's exact function (its reference's argument ports, not their names).
//!
//! - cos^n: for n = 1, 10, 100 and 1000, [`SWEEP_ROWS`] cosines whose cos^n falls in equal steps
//!   from 1 (the highlight's centre) to [`LOWEST`] (the end of its fall-off).
//! - 2^x: [`SWEEP_ROWS`] · 4 values of x in equal steps from 0 down to the port's minimum.
//! - Shading: the light and the eye along z, the normal turned in the x-z plane so that the
//!   specular cosine sweeps as cos does for cos^n, for the same four n; ambient 0.1, diffuse
//!   and specular 0.5, white light.
//!
//! Every [`BUBBLE_EVERY`] valid rows comes one bubble (`in_valid` low, the row repeated). Each
//! real value is the exact value of its code, so the errors measured are the hardware's alone.

use super::{Row, Stimulus};
use crate::netlist::Netlist;
use crate::reference::{shade::Model, Function};

/// The shininess exponents swept (those inside the `n` port's range).
pub const SHININESS: [f64; 4] = [1.0, 10.0, 100.0, 1000.0];
/// Valid rows in one sweep.
pub const SWEEP_ROWS: usize = 64;
/// A bubble follows this many valid rows.
pub const BUBBLE_EVERY: usize = 16;
/// The last cos^n of a sweep: deep in the fall-off, before anything saturates.
pub const LOWEST: f64 = 1.0 / 32.0;

/// The built-in stimulus for `net` and a line describing it, or `None` when the pipeline names
/// no exact function (then `glint sim` draws random rows).
pub fn showcase(net: &Netlist) -> Option<(Stimulus, String)> {
    let reference = net.reference.as_ref()?;
    let args = &reference.args;
    // Every port at its own value unless the sweep sets it: the middle of its range.
    let base: Vec<f64> = net.inputs.iter().map(|p| (p.min + p.max) / 2.0).collect();
    let mut points: Vec<Vec<f64>> = Vec::new();
    let shininess = |port: usize| {
        let p = &net.inputs[port];
        SHININESS
            .into_iter()
            .filter(|n| (p.min..=p.max).contains(n))
            .collect::<Vec<f64>>()
    };
    // cos^n at step i of a sweep.
    let target = |i: usize| 1.0 - (1.0 - LOWEST) * i as f64 / (SWEEP_ROWS - 1) as f64;
    let label = match reference.function {
        Function::CosPow => {
            let (cos, n) = (args[0], args[1]);
            let ns = shininess(n);
            for &e in &ns {
                for i in 0..SWEEP_ROWS {
                    let mut row = base.clone();
                    row[cos] = target(i).powf(1.0 / e);
                    row[n] = e;
                    points.push(row);
                }
            }
            format!(
                "built-in: cos swept from cos^n = 1 to {LOWEST} for n = {}",
                list(&ns)
            )
        }
        Function::Exp2 => {
            let x = args[0];
            let lo = net.inputs[x].min.min(0.0);
            let rows = 4 * SWEEP_ROWS;
            for i in 0..rows {
                let mut row = base.clone();
                row[x] = lo * i as f64 / (rows - 1) as f64;
                points.push(row);
            }
            format!("built-in: x swept from 0 to {lo}")
        }
        Function::Shade(model) => {
            // Argument order: crate::reference::shade::INPUTS.
            let ns = shininess(args[18]);
            for &e in &ns {
                for i in 0..SWEEP_ROWS {
                    let c = target(i).powf(1.0 / e);
                    // Blinn: the half vector is z, so the specular cosine is cos θ; Phong: the
                    // reflected light is at 2θ from the eye.
                    let theta = match model {
                        Model::Blinn => c.acos(),
                        Model::Phong => c.acos() / 2.0,
                    };
                    let mut row = base.clone();
                    let values = [theta.sin(), 0.0, theta.cos(), 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
                    for (k, v) in values.into_iter().enumerate() {
                        row[args[k]] = v;
                    }
                    for (k, v) in [(9, 0.1), (12, 0.5), (15, 0.5), (19, 1.0), (22, 1.0)] {
                        for channel in 0..3 {
                            row[args[k + channel]] = v;
                        }
                    }
                    row[args[18]] = e;
                    points.push(row);
                }
            }
            format!(
                "built-in: the specular cosine swept from cos^n = 1 to {LOWEST} for n = {}",
                list(&ns)
            )
        }
    };
    let mut stimulus = Stimulus::default();
    for (i, values) in points.iter().enumerate() {
        let (codes, reals): (Vec<u64>, Vec<f64>) = net
            .inputs
            .iter()
            .zip(values)
            .map(|(p, &v)| {
                let code = p
                    .format
                    .code_of_real(v.clamp(p.min, p.max), true)
                    .expect("a value inside the range has a code");
                (code, p.format.real_of(code))
            })
            .unzip();
        stimulus.rows.push(Row {
            codes,
            reals,
            valid: true,
        });
        if (i + 1) % BUBBLE_EVERY == 0 {
            let mut bubble = stimulus.rows.last().expect("a row").clone();
            bubble.valid = false;
            stimulus.rows.push(bubble);
        }
    }
    Some((stimulus, label))
}

fn list(values: &[f64]) -> String {
    values
        .iter()
        .map(f64::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fig2_sweep_has_four_exponents_and_a_bubble_every_sixteen_rows() {
        let net = crate::netlist::load("fig2_cosn").unwrap();
        let (s, label) = showcase(&net).unwrap();
        assert_eq!(s.rows.len(), 4 * (SWEEP_ROWS + SWEEP_ROWS / BUBBLE_EVERY));
        assert_eq!(s.valid_rows(), 4 * SWEEP_ROWS);
        assert!(!s.rows[16].valid && s.rows[15].valid && s.rows[17].valid);
        assert_eq!(s.rows[0].reals, [1.0, 1.0]);
        assert_eq!(s.rows[68].reals[1], 10.0);
        assert_eq!(
            label,
            "built-in: cos swept from cos^n = 1 to 0.03125 for n = 1, 10, 100, 1000"
        );
    }
}
