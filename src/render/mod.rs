//! Rendering: a scene's pixel stream bound to a shading pipeline's ports, simulated on the
//! compiled kernel, beside the exact `f64` image of the same front end.
//!
//! - [`Binding`]: each input port of the pipeline is fed by name: `nx ny nz` (the normal),
//!   `lx ly lz` (to the light), `vx vy vz` (to the eye) per pixel; `ka_* kd_* ks_* n` from the
//!   pixel's material and `il_* ia_*` from the light and the ambient (uniforms: the hardware's
//!   material registers). Outputs `r g b` are 8-bit codes.
//! - [`quantise`]: each covered pixel, in raster order, rounded to nearest into the input
//!   formats, as a hardware interpolator hands them over.
//! - [`simulate`]: the rows split into streams and run in lanes on every core
//!   ([`Program::run_batch`]); the results are the reference simulator's (tested). The program
//!   from [`program`] also counts, per gated path of the pipeline ([`gated_paths`]), the pixels
//!   that held it.
//! - [`reference`]: the formula in `f64` on the front end's unrounded vectors, `powf` for
//!   cos^n, the same clamp and the same 8-bit rounding.

pub mod image;
mod shade;
pub mod skip;

pub use shade::{model_of, shade, Model};

use crate::error::{Error, Result};
use crate::kernel::{Options, Program, Stream};
use crate::netlist::Netlist;
use crate::scene::{Frame, Sample, Scene};

/// The cache `glint render` finds identical rows with (measured against the other on every
/// shipped scene: docs/rendering.md).
pub const REUSE: skip::Cache = skip::Cache::Runs;

/// What feeds one input port.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// Component of the surface normal.
    Normal(usize),
    /// Component of the unit vector to the light.
    ToLight(usize),
    /// Component of the unit vector to the eye.
    ToEye(usize),
    /// Channel of the material's ambient coefficient.
    Ka(usize),
    /// Channel of the material's diffuse coefficient.
    Kd(usize),
    /// Channel of the material's specular coefficient.
    Ks(usize),
    /// The material's shininess.
    Shininess,
    /// Channel of the light's intensity.
    Light(usize),
    /// Channel of the ambient intensity.
    Ambient(usize),
}

impl Source {
    /// The source a port of this name reads, if any.
    pub fn of_port(name: &str) -> Option<Source> {
        let axis = |c: &str| ["x", "y", "z"].iter().position(|a| *a == c);
        let channel = |c: &str| ["r", "g", "b"].iter().position(|a| *a == c);
        if name == "n" {
            return Some(Source::Shininess);
        }
        if let Some((head, tail)) = name.split_once('_') {
            let c = channel(tail)?;
            return Some(match head {
                "ka" => Source::Ka(c),
                "kd" => Source::Kd(c),
                "ks" => Source::Ks(c),
                "il" => Source::Light(c),
                "ia" => Source::Ambient(c),
                _ => return None,
            });
        }
        let (head, tail) = name.split_at(1.min(name.len()));
        let a = axis(tail)?;
        Some(match head {
            "n" => Source::Normal(a),
            "l" => Source::ToLight(a),
            "v" => Source::ToEye(a),
            _ => return None,
        })
    }

    /// Whether the value holds for a whole object (a material or light register).
    pub fn is_uniform(self) -> bool {
        !matches!(
            self,
            Source::Normal(_) | Source::ToLight(_) | Source::ToEye(_)
        )
    }

    /// The value for one pixel.
    pub fn value(self, scene: &Scene, sample: &Sample) -> f64 {
        self.value_for(scene, sample.material as usize, Some(sample))
    }

    fn value_for(self, scene: &Scene, material: usize, sample: Option<&Sample>) -> f64 {
        let m = &scene.materials[material];
        let s = || sample.expect("a per-pixel source reads a pixel");
        match self {
            Source::Normal(a) => s().normal[a],
            Source::ToLight(a) => s().to_light[a],
            Source::ToEye(a) => s().to_eye[a],
            Source::Ka(c) => m.ka[c],
            Source::Kd(c) => m.kd[c],
            Source::Ks(c) => m.ks[c],
            Source::Shininess => m.n as f64,
            Source::Light(c) => scene.light[c],
            Source::Ambient(c) => scene.ambient[c],
        }
    }
}

/// A pipeline's ports bound to a scene's pixel stream.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    /// The source of each input port, in [`Netlist::inputs`] order.
    pub sources: Vec<Source>,
    /// Output port index of r, g and b.
    pub rgb: [usize; 3],
}

impl Binding {
    /// Binds `net`'s ports by name; a port no scene drives, a missing `r`, `g` or `b`, or an
    /// output that is not an 8-bit unsigned code is an error naming it.
    pub fn new(net: &Netlist) -> Result<Binding> {
        let sources = net
            .inputs
            .iter()
            .map(|p| {
                Source::of_port(&p.name).ok_or_else(|| {
                    Error::new(format!(
                        "input `{}` is not one a scene drives (nx ny nz, lx ly lz, vx vy vz, \
                         ka_r.. kd_r.. ks_r.. n, il_r.., ia_r..)",
                        p.name
                    ))
                    .in_file(net.file.clone())
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut rgb = [0; 3];
        for (c, name) in ["r", "g", "b"].into_iter().enumerate() {
            let i = net
                .outputs
                .iter()
                .position(|p| p.name == name)
                .ok_or_else(|| {
                    Error::new(format!(
                        "`{}` has no output `{name}`: a shading pipeline outputs r, g, b",
                        net.name
                    ))
                    .in_file(net.file.clone())
                })?;
            let f = net.outputs[i].format;
            if f.signed || f.width != 8 {
                return Err(Error::new(format!(
                    "output `{name}` is {f}: a colour channel is an 8-bit unsigned code (u8.0 or u0.8)"
                ))
                .in_file(net.file.clone()));
            }
            rgb[c] = i;
        }
        Ok(Binding { sources, rgb })
    }
}

/// The covered pixels as pipeline rows: real values and their codes, `rows × inputs`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rows {
    /// Number of inputs per row.
    pub inputs: usize,
    /// The values the front end computed.
    pub reals: Vec<f64>,
    /// The codes handed to the pipeline (rounded to nearest in the port's format, clamped into
    /// its range).
    pub codes: Vec<u64>,
}

impl Rows {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.codes.len().checked_div(self.inputs).unwrap_or(0)
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }
}

/// Checks that every uniform value of the scene, rounded to its port's nearest code (as the
/// material register holds it), fits the port's range; an error names the material (or the
/// light), the port and its range. (A specialised pipeline's port declares the range of the
/// codes its scene gives, so a value is checked as its code.)
fn check_uniforms(net: &Netlist, binding: &Binding, scene: &Scene) -> Result<()> {
    for (p, &source) in net.inputs.iter().zip(&binding.sources) {
        if !source.is_uniform() {
            continue;
        }
        for (m, material) in scene.materials.iter().enumerate() {
            let v = source.value_for(scene, m, None);
            let held = p
                .format
                .code_of_real(v, true)
                .map_or(v, |c| p.format.real_of(c));
            if held < p.min || held > p.max {
                let owner = match source {
                    Source::Light(_) => "light.color".to_string(),
                    Source::Ambient(_) => "ambient".to_string(),
                    _ => format!("material `{}`", material.name),
                };
                return Err(Error::new(format!(
                    "{owner} gives input `{}` of `{}` the value {v}, outside its range [{}, {}]",
                    p.name, net.name, p.min, p.max
                ))
                .in_file(scene.file.clone()));
            }
        }
    }
    Ok(())
}

/// Every covered pixel of `frame`, in raster order, as a row of `net`'s inputs.
pub fn quantise(net: &Netlist, binding: &Binding, scene: &Scene, frame: &Frame) -> Result<Rows> {
    use rayon::prelude::*;
    check_uniforms(net, binding, scene)?;
    let inputs = net.inputs.len();
    let rows: Vec<(Vec<f64>, Vec<u64>)> = frame
        .samples
        .par_chunks(4096)
        .map(|chunk| {
            let mut reals = Vec::with_capacity(chunk.len() * inputs);
            let mut codes = Vec::with_capacity(chunk.len() * inputs);
            for sample in chunk {
                for (p, source) in binding.sources.iter().enumerate() {
                    let v = source.value(scene, sample);
                    let (code, _) = crate::stimulus::code_of(net, p, v, None, true)
                        .expect("a finite value clamped into range has a code");
                    reals.push(v);
                    codes.push(code);
                }
            }
            (reals, codes)
        })
        .collect();
    let mut out = Rows {
        inputs,
        ..Rows::default()
    };
    for (r, c) in rows {
        out.reals.extend(r);
        out.codes.extend(c);
    }
    Ok(out)
}

/// The gated paths of a pipeline: each 1-bit signal named `hold_<path>` (in an instance,
/// `<instance>.hold_<path>`), which is 1 while a valid pixel holds that path, as
/// (`<path>` or `<instance>.<path>`, signal), in signal order.
pub fn gated_paths(net: &Netlist) -> Vec<(String, u32)> {
    net.signals
        .iter()
        .enumerate()
        .filter(|(_, s)| s.format.width == 1)
        .filter_map(|(i, s)| {
            let (prefix, last) = match s.name.rsplit_once('.') {
                Some((prefix, last)) => (Some(prefix), last),
                None => (None, s.name.as_str()),
            };
            let path = last.strip_prefix("hold_")?;
            let name = match prefix {
                Some(prefix) => format!("{prefix}.{path}"),
                None => path.to_string(),
            };
            Some((name, i as u32))
        })
        .collect()
}

/// `net` compiled for rendering: the kernel's program, counting the cycles each gated path's
/// flag ([`gated_paths`]) is 1, i.e. the pixels that held it ([`Simulated::held`]).
pub fn program(net: &Netlist) -> Program {
    Program::new(net).counting(gated_paths(net).into_iter().map(|(_, s)| s).collect())
}

/// The hardware's results: each covered pixel's output codes and the clock cycles one pipeline
/// takes over the whole stream.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Simulated {
    /// Output codes, `rows × outputs`, row-major.
    pub outputs: Vec<u64>,
    /// Number of outputs per row.
    pub width: usize,
    /// Cycles: every row entered one per clock, plus the pipeline's drain.
    pub cycles: u64,
    /// Ops the kernel evaluated, summed over its streams (over its lockstep groups of `LANES`
    /// streams on the lane engine, where one evaluation serves every lane of a group),
    /// power-on included.
    pub ops_evaluated: u64,
    /// Per signal the program counts ([`program`]: each gated path), the cycles it was 1 in:
    /// the pixels that held the path.
    pub held: Vec<u64>,
}

/// Rows per stream handed to the kernel: enough streams to fill every core's lanes, as long as
/// each stays long against the pipeline's latency. A function of the row count alone, so that
/// results do not depend on the thread count.
fn stream_rows(rows: usize) -> usize {
    (rows / 256).clamp(256, 8192)
}

/// Simulates every row on the compiled kernel, a stream at a time per core; `tick(rows_done)`
/// is called as batches complete.
pub fn simulate(program: &Program, rows: &Rows, tick: &mut dyn FnMut(u64)) -> Result<Simulated> {
    let distinct = skip::Distinct::new(rows, skip::Cache::Off);
    let streams = skip::streams_of(&distinct.codes, rows.inputs, rows.len());
    simulate_streams(program, &streams, Options::default(), tick)
}

/// Simulates `streams` as one pipeline would take them one after another: the valid rows'
/// outputs in order, the cycles of the concatenated stream (its drain at the end only) and the
/// ops the kernel evaluated.
fn simulate_streams(
    program: &Program,
    streams: &[Stream],
    options: Options,
    tick: &mut dyn FnMut(u64),
) -> Result<Simulated> {
    let mut outputs = Vec::new();
    let mut cycles = 0;
    let mut ops_evaluated = 0;
    let mut results = 0;
    let mut held = Vec::new();
    let batch = 4 * crate::kernel::LANES * rayon::current_num_threads().max(1);
    // Streams whose runs each report their lockstep group's ops; `batch` is a multiple of it.
    let lockstep = program.batch_group(options);
    for (g, group) in streams.chunks(batch).enumerate() {
        for (i, (stream, run)) in group
            .iter()
            .zip(program.run_batch(group, options))
            .enumerate()
        {
            let run = run?;
            let valid = stream.valid.iter().filter(|&&v| v).count();
            if run.out_cycles.len() != valid {
                return Err(Error::new(format!(
                    "the pipeline gave {} results for {valid} pixels",
                    run.out_cycles.len(),
                )));
            }
            if i % lockstep == 0 {
                ops_evaluated += run.ops_evaluated;
            }
            cycles = if g * batch + i + 1 == streams.len() {
                cycles + run.cycles
            } else {
                cycles + stream.rows() as u64
            };
            results += valid;
            outputs.extend(run.outputs);
            held.resize(run.counts.len(), 0);
            for (total, count) in held.iter_mut().zip(&run.counts) {
                *total += count;
            }
            tick(valid as u64);
        }
    }
    Ok(Simulated {
        width: outputs.len().checked_div(results).unwrap_or(0),
        outputs,
        cycles,
        ops_evaluated,
        held,
    })
}

/// The 8-bit colour of each covered pixel from the pipeline's outputs.
pub fn hardware_colors(binding: &Binding, sim: &Simulated) -> Vec<[u8; 3]> {
    if sim.width == 0 {
        return Vec::new();
    }
    sim.outputs
        .chunks(sim.width)
        .map(|row| binding.rgb.map(|i| row[i] as u8))
        .collect()
}

/// The exact colour of each covered pixel: the formula in `f64` on the unrounded vectors.
pub fn reference(scene: &Scene, frame: &Frame, model: Model) -> Vec<[u8; 3]> {
    use rayon::prelude::*;
    frame
        .samples
        .par_iter()
        .map(|s| {
            let m = &scene.materials[s.material as usize];
            shade(model, s, m, scene.ambient, scene.light).map(image::code_of_intensity)
        })
        .collect()
}
