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
//!   ([`Program::run_batch`]); the results are the reference simulator's (tested).
//! - [`reference`]: the formula in `f64` on the front end's unrounded vectors, `powf` for
//!   cos^n, the same clamp and the same 8-bit rounding.

pub mod image;
mod shade;

pub use shade::{model_of, shade, Model};

use crate::error::{Error, Result};
use crate::kernel::{Options, Program, Stream};
use crate::netlist::Netlist;
use crate::scene::{Frame, Sample, Scene};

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

/// Checks that every uniform value of the scene fits its port; an error names the material
/// (or the light), the port and its range.
fn check_uniforms(net: &Netlist, binding: &Binding, scene: &Scene) -> Result<()> {
    for (p, &source) in net.inputs.iter().zip(&binding.sources) {
        if !source.is_uniform() {
            continue;
        }
        for (m, material) in scene.materials.iter().enumerate() {
            let v = source.value_for(scene, m, None);
            if v < p.min || v > p.max {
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

/// The hardware's results: each covered pixel's output codes and the clock cycles one pipeline
/// takes over the whole stream.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulated {
    /// Output codes, `rows × outputs`, row-major.
    pub outputs: Vec<u64>,
    /// Number of outputs per row.
    pub width: usize,
    /// Cycles: every row entered one per clock, plus the pipeline's drain.
    pub cycles: u64,
}

/// Rows per stream handed to the kernel: enough streams to fill every core's lanes, as long as
/// each stays long against the pipeline's latency. A function of the row count alone, so that
/// results do not depend on the thread count.
fn stream_rows(rows: usize) -> usize {
    (rows / 256).clamp(256, 8192)
}

/// The number of streams `rows` rows are simulated in, the units a shard takes a range of.
pub fn stream_count(rows: usize) -> usize {
    rows.div_ceil(stream_rows(rows))
}

/// The outputs of a range of streams, and the pipeline's drain (cycles after the last row
/// enters) if the range holds any.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulatedPart {
    /// Output codes, row-major, the streams' rows in order.
    pub outputs: Vec<u64>,
    /// Cycles from the last row's entry to its result, from the range's first stream.
    pub drain: Option<u64>,
}

impl SimulatedPart {
    /// The results of every row from the parts of consecutive ranges of streams covering all
    /// `rows` rows, first range first.
    pub fn join(parts: Vec<SimulatedPart>, rows: usize) -> Simulated {
        let drain = parts.iter().find_map(|p| p.drain);
        let outputs: Vec<u64> = parts.into_iter().flat_map(|p| p.outputs).collect();
        Simulated {
            width: outputs.len().checked_div(rows).unwrap_or(0),
            outputs,
            cycles: rows as u64 + drain.unwrap_or(0),
        }
    }
}

/// Simulates the rows on the compiled kernel, `LANES` streams per core; `tick(rows_done)` is
/// called as batches complete.
pub fn simulate(program: &Program, rows: &Rows, tick: &mut dyn FnMut(u64)) -> Result<Simulated> {
    let part = simulate_streams(program, rows, 0..stream_count(rows.len()), tick)?;
    Ok(SimulatedPart::join(vec![part], rows.len()))
}

/// Simulates streams `units` of the rows (see [`stream_count`]).
pub fn simulate_streams(
    program: &Program,
    rows: &Rows,
    units: std::ops::Range<usize>,
    tick: &mut dyn FnMut(u64),
) -> Result<SimulatedPart> {
    let n = rows.len();
    let per = stream_rows(n);
    let streams: Vec<Stream> = rows
        .codes
        .chunks(per * rows.inputs.max(1))
        .skip(units.start)
        .take(units.len())
        .map(|codes| Stream {
            codes: codes.to_vec(),
            valid: vec![true; codes.len() / rows.inputs.max(1)],
        })
        .collect();
    let mut outputs = Vec::new();
    let mut drain = None;
    let batch = 4 * crate::kernel::LANES * rayon::current_num_threads().max(1);
    for group in streams.chunks(batch) {
        for (stream, run) in group
            .iter()
            .zip(program.run_batch(group, Options::default()))
        {
            let run = run?;
            drain.get_or_insert(run.cycles - stream.rows() as u64);
            if run.out_cycles.len() != stream.rows() {
                return Err(Error::new(format!(
                    "the pipeline gave {} results for {} pixels",
                    run.out_cycles.len(),
                    stream.rows()
                )));
            }
            outputs.extend(run.outputs);
            tick(stream.rows() as u64);
        }
    }
    Ok(SimulatedPart { outputs, drain })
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
