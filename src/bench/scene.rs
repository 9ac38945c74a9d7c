//! `glint bench --scene`: a render's simulation with every skip against the naive raster scan
//! (`--no-skip`), and each cache of identical rows, timed alternately in one run on the same
//! front end; every way must give the same output codes for every covered pixel.

use super::Rate;
use crate::error::{Error, Result};
use crate::kernel::Program;
use crate::netlist::{self, Netlist};
use crate::render::skip::{self, Cache, Mode};
use crate::render::{self, Binding};
use crate::scene::{self, Scene};
use std::time::Instant;

/// Seconds measured several times: the median and every repetition, in order.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Seconds {
    /// The median.
    pub median: f64,
    /// Each repetition, in the order run.
    pub reps: Vec<f64>,
}

impl Seconds {
    fn of(reps: Vec<f64>) -> Seconds {
        Seconds {
            median: Rate::of(reps.clone()).median,
            reps,
        }
    }
}

/// One way of simulating the scene.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Way {
    /// `skip` (every skip, the cache `glint render` uses), `skip_map` and `skip_off` (every
    /// skip, reusing with the hash map or not at all), `no_skip`.
    pub name: &'static str,
    /// The simulation, the finding of identical rows included (the compiled program is shared).
    pub simulate_seconds: Seconds,
    /// Covered pixels that reused another's result.
    pub pixels_reused: usize,
    /// Cycles one pipeline takes over the rows it was handed.
    pub cycles: u64,
    /// Ops the kernel evaluated (summed over its lockstep groups).
    pub ops_evaluated: u64,
}

/// What `glint bench --scene` measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SceneReport {
    /// The scene's name.
    pub scene: String,
    /// The shading pipeline's name.
    pub pipeline: String,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
    /// Pixels whose centre hits a surface.
    pub covered_pixels: usize,
    /// Pixels that hit nothing.
    pub pixels_background: usize,
    /// Timed repetitions of each measurement.
    pub reps: usize,
    /// Threads of rayon's pool.
    pub threads: usize,
    /// Why reuse is off (null: the pipeline is proven pure).
    pub reuse_refused: Option<String>,
    /// Camera, rasterisation and interpolation.
    pub front_end_seconds: Seconds,
    /// The median simulation with every skip (`ways[0]`).
    pub simulate_seconds: f64,
    /// The median simulation with `--no-skip`.
    pub no_skip_simulate_seconds: f64,
    /// `no_skip_simulate_seconds / simulate_seconds`.
    pub speedup: f64,
    /// Every way measured, `skip` first and `no_skip` last.
    pub ways: Vec<Way>,
}

/// Measures `scene` through `net`, `reps` times each way, alternately.
pub fn run(net: &Netlist, scene: &Scene, reps: usize) -> Result<SceneReport> {
    let binding = Binding::new(net)?;
    let mut front = Vec::new();
    let mut frame = None;
    for _ in 0..reps {
        let t = Instant::now();
        frame = Some(scene::front_end(scene));
        front.push(t.elapsed().as_secs_f64());
    }
    let frame = frame.expect("at least one repetition");
    let rows = render::quantise(net, &binding, scene, &frame)?;
    let pure = netlist::pure_latency(net);
    let program = Program::new(net);
    let ways = [
        ("skip", Mode::Skip(render::REUSE)),
        ("skip_map", Mode::Skip(Cache::Map)),
        ("skip_off", Mode::Skip(Cache::Off)),
        ("no_skip", Mode::NoSkip),
    ];
    let mut times = vec![Vec::new(); ways.len()];
    let mut results = vec![None; ways.len()];
    for _ in 0..reps {
        for (w, &(_, mode)) in ways.iter().enumerate() {
            let t = Instant::now();
            let shaded = skip::shade(&program, &pure, &frame, &rows, mode, &mut |_| {})?;
            times[w].push(t.elapsed().as_secs_f64());
            results[w] = Some(shaded);
        }
    }
    let naive = results[ways.len() - 1].clone().expect("measured");
    for (&(name, _), shaded) in ways.iter().zip(&results) {
        let shaded = shaded.as_ref().expect("measured");
        if shaded.sim.outputs != naive.sim.outputs {
            let k = naive.sim.width.max(1);
            let first = shaded
                .sim
                .outputs
                .chunks(k)
                .zip(naive.sim.outputs.chunks(k))
                .position(|(a, b)| a != b)
                .unwrap_or(0);
            let s = frame.samples.get(first);
            return Err(Error::new(format!(
                "{name} and no_skip differ at covered pixel {first} ({}, {})",
                s.map_or(0, |s| s.x),
                s.map_or(0, |s| s.y)
            ))
            .in_file(net.file.clone()));
        }
    }
    let ways: Vec<Way> = ways
        .iter()
        .zip(times)
        .zip(results)
        .map(|((&(name, _), t), shaded)| {
            let shaded = shaded.expect("measured");
            Way {
                name,
                simulate_seconds: Seconds::of(t),
                pixels_reused: shaded.pixels_reused,
                cycles: shaded.sim.cycles,
                ops_evaluated: shaded.sim.ops_evaluated,
            }
        })
        .collect();
    let simulate_seconds = ways[0].simulate_seconds.median;
    let no_skip_simulate_seconds = ways[ways.len() - 1].simulate_seconds.median;
    Ok(SceneReport {
        scene: scene.name.clone(),
        pipeline: net.name.clone(),
        width: frame.width,
        height: frame.height,
        covered_pixels: frame.samples.len(),
        pixels_background: frame.width * frame.height - frame.samples.len(),
        reps,
        threads: rayon::current_num_threads(),
        reuse_refused: pure.err(),
        front_end_seconds: Seconds::of(front),
        simulate_seconds,
        no_skip_simulate_seconds,
        speedup: no_skip_simulate_seconds / simulate_seconds.max(1e-12),
        ways,
    })
}
