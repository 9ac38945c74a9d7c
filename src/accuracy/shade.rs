//! Accuracy of a shading pipeline (a `Shade` reference) over the shading grid: its 25 inputs
//! are far too many for "every code", so the grid is built from what a scene can present.
//!
//! The grid (every value rounded to the nearest code of its port, and the exact formula
//! evaluated on those codes' real values, so the error is the datapath's alone):
//! - L: 4 unit directions (the axis z, the shipped scenes' (−0.4, 0.6, 1)/|·|, (0.7, −0.3, 0.2)/|·|
//!   and (1, 0, 0)); V: 3 ((0, 0, 1), (0.3, 0.2, 1)/|·|, (−0.8, 0.1, 0.6)/|·|); all 12 pairs.
//! - N, for each pair: 400 directions spread over the whole sphere (a Fibonacci lattice: half
//!   face away from the light and check the clamps), and 113 around the highlight's centre H =
//!   (L + V)/|L + V| (where both the Blinn and the Phong cosine are 1): H itself and 8 azimuths
//!   at each of 14 angles from 0.25° to 30°, so that every n's highlight, from n = 1000
//!   (half width ≈ 2°) to n = 1, is crossed; each at lengths 1, 0.85 and 0.7 (interpolated
//!   normals are shorter than 1).
//! - n: 0, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000.
//! - Three material and light sets, each channel its own: (ka, kd, ks) = (0.1, 0.9, 1.0),
//!   (0.3, 0.5, 0.5), (0, 0.2, 0.8) under Il = 1, Ia = 0.2; a saturating red (1, 1, 1) under
//!   Il = Ia = 1, a specular-only green (0, 0, 1) and a diffuse-only blue (0, 1, 0) under Il = 1,
//!   Ia = 0, which isolate the specular and the diffuse paths; and a black red (0, 0, 0) under
//!   Il = Ia = 1, a white green (1, 1, 1) in the dark (Il = Ia = 0), and (0.5, 0.3, 0.9) under
//!   Il = 0.7, Ia = 0.1.
//!
//! 12 × 513 × 3 × 11 × 3 = 609,444 rows, 3 channels each.

use super::Backend;
use crate::error::{Error, Result};
use crate::netlist::Netlist;
use crate::reference::{shade, Function};
use rayon::prelude::*;
use serde::Serialize;

/// Rows per parallel batch.
const BATCH: usize = 8192;
/// Values of n on the grid.
pub const N_VALUES: [f64; 11] = [
    0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0,
];
/// Angles (degrees) of the normals placed around H.
const NEAR_H_DEGREES: [f64; 14] = [
    0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 11.0, 15.0, 20.0, 25.0, 30.0,
];
/// Normals over the whole sphere.
const SPHERE_POINTS: usize = 400;
/// Lengths of the normals.
const LENGTHS: [f64; 3] = [1.0, 0.85, 0.7];

type V3 = [f64; 3];

fn unit(v: V3) -> V3 {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The light directions of the grid.
pub fn lights() -> Vec<V3> {
    vec![
        [0.0, 0.0, 1.0],
        unit([-0.4, 0.6, 1.0]),
        unit([0.7, -0.3, 0.2]),
        [1.0, 0.0, 0.0],
    ]
}

/// The view directions of the grid.
pub fn views() -> Vec<V3> {
    vec![
        [0.0, 0.0, 1.0],
        unit([0.3, 0.2, 1.0]),
        unit([-0.8, 0.1, 0.6]),
    ]
}

/// Unit normals for one (L, V) pair: the sphere lattice, then H and the rings around it.
pub fn normals(l: V3, v: V3) -> Vec<V3> {
    let mut out = Vec::new();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for i in 0..SPHERE_POINTS {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / SPHERE_POINTS as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = golden * i as f64;
        out.push([r * phi.cos(), r * phi.sin(), z]);
    }
    let h = unit([l[0] + v[0], l[1] + v[1], l[2] + v[2]]);
    let helper = if h[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = unit(cross(h, helper));
    let e2 = cross(h, e1);
    out.push(h);
    for deg in NEAR_H_DEGREES {
        let t = deg.to_radians();
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let (s, c) = (t.sin(), t.cos());
            out.push(std::array::from_fn(|j| {
                c * h[j] + s * (a.cos() * e1[j] + a.sin() * e2[j])
            }));
        }
    }
    out
}

/// A material and light set: per channel (ka, kd, ks), then Il and Ia per channel.
struct Lighting {
    k: [[f64; 3]; 3],
    il: V3,
    ia: V3,
}

fn lightings() -> [Lighting; 3] {
    [
        Lighting {
            k: [[0.1, 0.9, 1.0], [0.3, 0.5, 0.5], [0.0, 0.2, 0.8]],
            il: [1.0; 3],
            ia: [0.2; 3],
        },
        Lighting {
            k: [[1.0, 1.0, 1.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
            il: [1.0; 3],
            ia: [1.0, 0.0, 0.0],
        },
        Lighting {
            k: [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.5, 0.3, 0.9]],
            il: [1.0, 0.0, 0.7],
            ia: [1.0, 0.0, 0.1],
        },
    ]
}

/// The grid's rows as the 25 reals of [`shade::INPUTS`], before rounding to codes, with the
/// values of n given (`None`: [`N_VALUES`]).
pub fn grid_reals(ns: Option<&[f64]>) -> Vec<[f64; 25]> {
    let ns = ns.unwrap_or(&N_VALUES);
    let mut rows = Vec::new();
    for l in lights() {
        for v in views() {
            for n_dir in normals(l, v) {
                for length in LENGTHS {
                    for &n in ns {
                        for set in lightings() {
                            let mut row = [0.0; 25];
                            for j in 0..3 {
                                row[j] = n_dir[j] * length;
                                row[3 + j] = l[j];
                                row[6 + j] = v[j];
                                row[9 + j] = set.k[j][0];
                                row[12 + j] = set.k[j][1];
                                row[15 + j] = set.k[j][2];
                                row[19 + j] = set.il[j];
                                row[22 + j] = set.ia[j];
                            }
                            row[18] = n;
                            rows.push(row);
                        }
                    }
                }
            }
        }
    }
    rows
}

/// The grid as rows of input codes in the pipeline's port order (at most `limit` rows, evenly
/// strided, when given; the values of n given, when given).
pub fn grid_codes(
    net: &Netlist,
    args: &[usize],
    limit: Option<u64>,
    ns: Option<&[f64]>,
) -> Result<Vec<u64>> {
    let reals = grid_reals(ns);
    let stride = match limit {
        Some(l) if (reals.len() as u64) > l.max(1) => (reals.len() as u64).div_ceil(l.max(1)),
        _ => 1,
    } as usize;
    let width = net.inputs.len();
    let mut codes = Vec::with_capacity(reals.len().div_ceil(stride) * width);
    for row in reals.iter().step_by(stride) {
        let mut line = vec![0u64; width];
        for (k, &port) in args.iter().enumerate() {
            let p = &net.inputs[port];
            let value = row[k].clamp(p.min, p.max);
            line[port] = p.format.code_of_real(value, true).map_err(|e| {
                Error::new(format!("grid value {value} for `{}`: {e}", p.name))
                    .in_file(net.file.clone())
            })?;
        }
        codes.extend(line);
    }
    Ok(codes)
}

/// The worst channel of the grid.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct WorstPixel {
    /// Error in 8-bit levels.
    pub levels: f64,
    /// The channel's output port.
    pub channel: String,
    /// The real inputs, in the pipeline's input order.
    pub inputs: Vec<f64>,
    /// The exact code.
    pub exact: f64,
    /// The pipeline's code.
    pub approx: f64,
}

/// The largest error at one n.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ByN {
    /// n.
    pub n: f64,
    /// Largest error there, in 8-bit levels.
    pub max_levels: f64,
    /// Channels off by at least one level there.
    pub differing: u64,
}

/// A shading pipeline's errors over the grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShadeReport {
    /// Pipeline name.
    pub pipeline: String,
    /// Where it came from.
    pub file: String,
    /// The exact function.
    pub function: String,
    /// Input port names.
    pub input_names: Vec<String>,
    /// How the inputs were covered.
    pub plan: String,
    /// Rows (pixels) evaluated.
    pub rows: u64,
    /// Channels compared (3 a row).
    pub channels: u64,
    /// Largest error in 8-bit levels.
    pub max_levels: f64,
    /// Mean error in 8-bit levels.
    pub mean_levels: f64,
    /// Channels off by 0, 1, 2, 3 and ≥ 4 levels.
    pub histogram: [u64; 5],
    /// The worst channel.
    pub worst: WorstPixel,
    /// The largest error at each n of the grid.
    pub by_n: Vec<ByN>,
    /// The declared bound (`max_levels` on the reference) and whether it holds.
    pub target: Option<f64>,
}

#[derive(Default)]
struct Partial {
    max: WorstPixel,
    sum: f64,
    histogram: [u64; 5],
    by_n_max: Vec<f64>,
    by_n_differing: Vec<u64>,
}

/// Runs the grid (at most `limit` rows; with the values of n given, when given) through
/// `backend` and measures every channel.
pub fn measure(
    net: &Netlist,
    backend: &dyn Backend,
    limit: Option<u64>,
    ns: Option<&[f64]>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<ShadeReport> {
    let err = |m: String| Error::new(m).in_file(net.file.clone());
    let reference = net.reference.as_ref().ok_or_else(|| {
        err("the pipeline names no exact function (`reference`) to measure against".into())
    })?;
    let Function::Shade(model) = reference.function else {
        return Err(err(
            "not a shading pipeline (`reference: Shade(...)`)".into()
        ));
    };
    if let Some(bad) = ns.and_then(|ns| {
        ns.iter()
            .find(|&&n| !(n.fract() == 0.0 && (0.0..=1000.0).contains(&n)))
    }) {
        return Err(err(format!("n = {bad} is not an integer in 0..=1000")));
    }
    let n_values: Vec<f64> = ns.map_or(N_VALUES.to_vec(), <[f64]>::to_vec);
    let codes = grid_codes(net, &reference.args, limit, ns)?;
    let width = net.inputs.len();
    let rows = codes.len() / width;
    let n_port = reference.args[18];
    let batches: Vec<&[u64]> = codes.chunks(BATCH * width).collect();
    let partials: Vec<Result<Partial>> = batches
        .par_iter()
        .map(|batch| {
            let outputs = backend.eval(net, batch)?;
            let mut part = Partial {
                by_n_max: vec![0.0; n_values.len()],
                by_n_differing: vec![0; n_values.len()],
                ..Partial::default()
            };
            let mut args = vec![0.0; reference.args.len()];
            for (row, outs) in batch.chunks(width).zip(outputs.chunks(net.outputs.len())) {
                for (a, &p) in args.iter_mut().zip(&reference.args) {
                    *a = net.inputs[p].format.real_of(row[p]);
                }
                let intensities = shade::intensities(model, &args);
                let n = net.inputs[n_port].format.real_of(row[n_port]);
                let slot = n_values.iter().position(|&v| v == n);
                for (k, &o) in reference.outs.iter().enumerate() {
                    let exact = shade::code(intensities[k]);
                    let approx = net.outputs[o].format.real_of(outs[o]);
                    let levels = (approx - exact).abs();
                    part.sum += levels;
                    part.histogram[(levels as usize).min(4)] += 1;
                    if let Some(s) = slot {
                        part.by_n_max[s] = part.by_n_max[s].max(levels);
                        part.by_n_differing[s] += u64::from(levels >= 1.0);
                    }
                    if levels > part.max.levels {
                        part.max = WorstPixel {
                            levels,
                            channel: net.outputs[o].name.clone(),
                            inputs: net
                                .inputs
                                .iter()
                                .zip(row)
                                .map(|(p, &c)| p.format.real_of(c))
                                .collect(),
                            exact,
                            approx,
                        };
                    }
                }
            }
            if let Some(bar) = progress {
                bar.inc((batch.len() / width) as u64);
            }
            Ok(part)
        })
        .collect();
    let mut total = Partial {
        by_n_max: vec![0.0; n_values.len()],
        by_n_differing: vec![0; n_values.len()],
        ..Partial::default()
    };
    for part in partials {
        let part = part?;
        if part.max.levels > total.max.levels {
            total.max = part.max;
        }
        total.sum += part.sum;
        for (t, p) in total.histogram.iter_mut().zip(part.histogram) {
            *t += p;
        }
        for (t, p) in total.by_n_max.iter_mut().zip(&part.by_n_max) {
            *t = t.max(*p);
        }
        for (t, p) in total.by_n_differing.iter_mut().zip(&part.by_n_differing) {
            *t += p;
        }
    }
    let channels = (rows * reference.outs.len()) as u64;
    let all = grid_reals(ns).len();
    Ok(ShadeReport {
        pipeline: net.name.clone(),
        file: net.file.clone(),
        function: reference.function.label().to_string(),
        input_names: net.inputs.iter().map(|p| p.name.clone()).collect(),
        plan: if rows == all {
            format!(
                "shading grid: {rows} rows (12 L, V pairs × 513 normals × 3 lengths × {} n × 3 material sets)",
                n_values.len()
            )
        } else {
            format!(
                "shading grid, 1 in {} of its {all} rows: {rows} rows",
                all.div_ceil(rows)
            )
        },
        rows: rows as u64,
        channels,
        max_levels: total.max.levels,
        mean_levels: if channels == 0 {
            0.0
        } else {
            total.sum / channels as f64
        },
        histogram: total.histogram,
        worst: total.max,
        by_n: n_values
            .iter()
            .zip(total.by_n_max.iter().zip(&total.by_n_differing))
            .map(|(&n, (&max_levels, &differing))| ByN {
                n,
                max_levels,
                differing,
            })
            .collect(),
        target: reference.max_levels,
    })
}

impl ShadeReport {
    /// True unless a declared bound is exceeded.
    pub fn holds(&self) -> bool {
        self.target.is_none_or(|t| self.max_levels <= t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_shape() {
        let rows = grid_reals(None);
        assert_eq!(rows.len(), 12 * 513 * 3 * 11 * 3);
        // Normals around H: the first after the lattice is H itself, unit length.
        let (l, v) = (lights()[1], views()[2]);
        let ns = normals(l, v);
        let h = unit([l[0] + v[0], l[1] + v[1], l[2] + v[2]]);
        assert_eq!(ns.len(), 513);
        assert!(ns[400].iter().zip(h).all(|(a, b)| (a - b).abs() < 1e-15));
        for n in &ns {
            assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-12);
        }
        // The ring at 2°: its normals are 2° from H.
        let at = ns[401 + 4 * 8];
        let angle = (at[0] * h[0] + at[1] * h[1] + at[2] * h[2])
            .acos()
            .to_degrees();
        assert!((angle - 2.0).abs() < 1e-9, "{angle}");
    }
}
