//! `glint render`: a scene through a shading pipeline on the compiled kernel, beside the exact
//! image; PNGs, the error heat map, ꟻLIP, the pixel stream as a stimulus, a window's waveform.

use super::{print_json, print_text, table};
use crate::error::{Error, Result};
use crate::format::Format;
use crate::kernel::{Options, Program};
use crate::netlist::{self, Driver, Netlist, Port, Signal};
use crate::output::{atomic, gtkw, offload::Offload, wave::WaveFormat, window::Window};
use crate::render::skip::{Cache, Mode};
use crate::render::{self, image, Binding, Rows};
use crate::scene::{self, Frame};
use crate::shard::{Parts, Shard};
use crate::stimulus::{Row, Stimulus};
use clap::Args;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Folder of the default output.
const OUT_DIR: &str = "render_out";

/// The pipeline rendered through when none is named.
pub const DEFAULT_PIPELINE: &str = "shade_blinn";

/// Arguments of `glint render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file, or the name of a built-in scene (spheres, torus, teapot, backlit).
    #[arg(default_value = scene::builtin::DEFAULT)]
    pub scene: String,
    /// Shading pipeline: a file or a built-in name.
    #[arg(long, default_value = DEFAULT_PIPELINE)]
    pub pipeline: String,
    /// Swap an instance's pipeline, e.g. `--instance cosn=fig2_onepct` (repeatable; nested
    /// instances by dotted name).
    #[arg(long = "instance", value_name = "NAME=PIPELINE")]
    pub instance: Vec<crate::netlist::InstanceSwap>,
    /// The hardware image (default: render_out/<scene>.png).
    #[arg(short = 'o', long = "out", value_name = "OUT.png")]
    pub out: Option<PathBuf>,
    /// Also write the exact f64 image of the same scene here.
    #[arg(long, value_name = "REF.png")]
    pub reference: Option<PathBuf>,
    /// Also write the heat map of the largest channel difference per pixel, with a legend.
    #[arg(long, value_name = "ERR.png")]
    pub error: Option<PathBuf>,
    /// Also write NVIDIA's ꟻLIP error map (hardware against exact).
    #[arg(long, value_name = "FLIP.png")]
    pub flip: Option<PathBuf>,
    /// Also write the pixel stream: one row per covered pixel in raster order (x, y, each
    /// input's value, each input's and output's code), a stimulus for `glint sim`.
    #[arg(long, value_name = "FILE.csv")]
    pub inputs: Option<PathBuf>,
    /// Also write the waveform of the pixels in --window (with x and y as signals) and its
    /// GTKWave save file; the extension chooses the format, `.vcd` (text) or `.fst` (GTKWave's
    /// compressed format).
    #[arg(long, value_name = "FILE.vcd|FILE.fst", requires = "window")]
    pub vcd: Option<PathBuf>,
    /// The waveform's pixels: columns X0..=X1 of rows Y0..=Y1.
    #[arg(long, value_name = "X0,Y0,X1,Y1", requires = "vcd")]
    pub window: Option<String>,
    /// Simulate the scene as a naive raster scan: one cycle per pixel of the image, background
    /// pixels as bubbles, every op evaluated every cycle, no reuse (the same image).
    #[arg(long)]
    pub no_skip: bool,
    /// Threads for the front end and the simulation (default: every core, or RAYON_NUM_THREADS).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Simulate only the K-th of N parts of the pixel stream and write its part file (one JSON
    /// object, on stdout or to --part) for `glint merge`, which writes the images
    /// (docs/sharding.md).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// With --shard: write the part file here instead of on stdout.
    #[arg(long, value_name = "FILE.json", requires = "shard")]
    pub part: Option<PathBuf>,
}

/// A part of `glint render --shard`: its streams' results and its simulation time.
#[derive(serde::Serialize, serde::Deserialize)]
struct RenderPart {
    part: render::skip::Part,
    simulate_seconds: f64,
}

/// The summary of a render, as text or JSON.
#[derive(Debug, serde::Serialize)]
pub struct Summary {
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
    /// Pixels whose centre hits a surface (each one a row through the pipeline).
    pub covered_pixels: usize,
    /// Pixels that hit nothing: no cycle at all (bubbles with `--no-skip`).
    pub pixels_background: usize,
    /// Covered pixels given the result of an earlier pixel with the same input codes instead of
    /// being simulated (0 with `--no-skip`, `--vcd`, or where reuse is not proven).
    pub pixels_reused: usize,
    /// Why no pixel could reuse another's result (null when reuse was on).
    pub reuse_refused: Option<String>,
    /// Clock cycles one pipeline takes over the rows it was handed.
    pub cycles: u64,
    /// Ops the kernel evaluated, summed over its lockstep groups of 16 streams.
    pub ops_evaluated: u64,
    /// What `--no-skip` evaluates on this scene minus `ops_evaluated` (0 with `--no-skip`).
    pub ops_skipped: u64,
    /// PSNR of the hardware image against the exact one over the covered pixels (null: equal).
    pub psnr_db: Option<f64>,
    /// Mean ꟻLIP over the whole image (LDR).
    pub flip_mean: f64,
    /// Largest channel difference, 8-bit levels.
    pub max_channel_error: u8,
    /// Mean channel difference over the covered pixels, 8-bit levels.
    pub mean_channel_error: f64,
    /// Covered pixels with any channel different.
    pub pixels_differing: usize,
    /// The whole render, seconds.
    pub seconds: f64,
    /// Camera, rasterisation and interpolation, seconds.
    pub front_end_seconds: f64,
    /// The pipeline's simulation, seconds.
    pub simulate_seconds: f64,
    /// Covered pixels simulated per second of simulation.
    pub pixels_per_s: f64,
    /// Per gated path of the pipeline (its `hold_<path>` flag), the pixels in which the path was
    /// held, counted in the simulation.
    pub pixels_gated: std::collections::BTreeMap<String, u64>,
}

/// Runs `glint render`.
pub fn run(args: RenderArgs) -> Result<()> {
    match args.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| Error::new(format!("--threads {n}: {e}")))?
            .install(|| render_command(&args, None)),
        None => render_command(&args, None),
    }
}

/// `glint merge` of `glint render --shard` parts: writes and prints what the unsharded run
/// does (the timings are the merge's own, the simulation's the sum of the parts').
pub fn merge(args: RenderArgs, parts: &Parts) -> Result<()> {
    render_command(&args, Some(parts))
}

/// The window `X0,Y0,X1,Y1`, inclusive.
fn parse_window(text: &str) -> Result<[u32; 4]> {
    let bad = || {
        Error::new(format!(
            "--window `{text}`: four non-negative integers X0,Y0,X1,Y1 with X0 <= X1 and Y0 <= Y1"
        ))
    };
    let v: Vec<u32> = text
        .split(',')
        .map(|s| s.trim().parse().map_err(|_| bad()))
        .collect::<Result<_>>()?;
    match v[..] {
        [x0, y0, x1, y1] if x0 <= x1 && y0 <= y1 => Ok([x0, y0, x1, y1]),
        _ => Err(bad()),
    }
}

/// Makes the folder a file goes in, if it is missing.
fn ensure_parent(path: &Path) -> Result<()> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.exists() => {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create the folder", e))
        }
        _ => Ok(()),
    }
}

fn render_command(args: &RenderArgs, merging: Option<&Parts>) -> Result<()> {
    let start = Instant::now();
    let net = netlist::load_swapped(&args.pipeline, &args.instance)?;
    let binding = Binding::new(&net)?;
    let scene = scene::load(&args.scene)?;
    let window = args.window.as_deref().map(parse_window).transpose()?;
    let wave_format = args.vcd.as_deref().map(WaveFormat::of_path).transpose()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new(OUT_DIR).join(format!("{}.png", scene.name)));
    let paths: Vec<&Path> = std::iter::once(out.as_path())
        .chain(args.reference.as_deref())
        .chain(args.error.as_deref())
        .chain(args.flip.as_deref())
        .chain(args.inputs.as_deref())
        .chain(args.vcd.as_deref())
        .collect();
    if args.shard.is_none() {
        for p in &paths {
            ensure_parent(p)?;
        }
        // Fail on an unwritable path before the work.
        for p in &paths {
            drop(atomic::AtomicFile::create(p)?);
        }
    }

    let t = Instant::now();
    let frame = scene::front_end(&scene);
    let front_end_seconds = t.elapsed().as_secs_f64();
    let rows = render::quantise(&net, &binding, &scene, &frame)?;

    let pure = netlist::pure_latency(&net);
    let (mode, reuse_refused) = if args.no_skip {
        (Mode::NoSkip, Some("--no-skip".to_string()))
    } else if args.vcd.is_some() {
        (
            Mode::Skip(Cache::Off),
            Some("--vcd: every cycle is simulated".to_string()),
        )
    } else {
        (
            Mode::Skip(render::REUSE),
            pure.as_ref()
                .err()
                .map(|why| format!("not proven pure: {why}")),
        )
    };

    let t = Instant::now();
    let program = render::program(&net);
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(rows.len() as u64),
        indicatif::ProgressDrawTarget::hidden(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} rendering {bar:40} {pos}/{len} pixels {eta}",
        )
        .expect("valid template"),
    );
    let mut shown = false;
    let plan = render::skip::Plan::new(&pure, &frame, &rows, mode);
    let units = plan.units();
    let (parts, simulate_seconds) = match merging {
        Some(parts) => {
            let parts: Vec<RenderPart> = parts.data(units)?;
            let seconds = parts.iter().map(|p| p.simulate_seconds).sum();
            (parts.into_iter().map(|p| p.part).collect(), seconds)
        }
        None => {
            let range = args.shard.map_or(0..units, |s| s.range(units));
            let part = plan.simulate(&program, range, &mut |done| {
                if !shown && t.elapsed().as_secs_f64() > 1.0 {
                    bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                    shown = true;
                }
                bar.inc(done);
            })?;
            bar.finish_and_clear();
            let simulate_seconds = t.elapsed().as_secs_f64();
            if let Some(shard) = args.shard {
                let part = RenderPart {
                    part,
                    simulate_seconds,
                };
                crate::shard::write_part("render", shard, units, part, args.part.as_deref())?;
                return Ok(());
            }
            (vec![part], simulate_seconds)
        }
    };
    let shaded = plan.finish(&program, &frame, &rows, parts);
    let sim = &shaded.sim;

    let hardware = render::hardware_colors(&binding, sim);
    let exact = render::reference(&scene, &frame, render::model_of(&net));
    let errors = image::errors(&hardware, &exact);
    let hw_image = image::Rgb::compose(&frame, scene.background, &hardware);
    let exact_image = image::Rgb::compose(&frame, scene.background, &exact);
    let (flip_mean, flip_map) = image::flip(&exact_image, &hw_image);

    atomic::write(&out, &hw_image.png())?;
    if let Some(p) = &args.reference {
        atomic::write(p, &exact_image.png())?;
    }
    if let Some(p) = &args.error {
        atomic::write(
            p,
            &image::error_map(&frame, &hardware, &exact, &errors)?.png(),
        )?;
    }
    if let Some(p) = &args.flip {
        atomic::write(p, &flip_map.png())?;
    }
    if let Some(p) = &args.inputs {
        let mut file = atomic::AtomicFile::create(p)?;
        write_inputs(&mut file, &net, &frame, &rows, sim).map_err(|e| Error::io(p, "write", e))?;
        file.commit()?;
    }
    if let (Some(p), Some(w), Some(f)) = (&args.vcd, window, wave_format) {
        write_window(p, f, &net, &frame, &rows, w)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    let summary = Summary {
        width: frame.width,
        height: frame.height,
        covered_pixels: frame.samples.len(),
        pixels_background: frame.width * frame.height - frame.samples.len(),
        pixels_reused: shaded.pixels_reused,
        reuse_refused,
        cycles: sim.cycles,
        ops_evaluated: sim.ops_evaluated,
        ops_skipped: shaded.ops_skipped,
        psnr_db: errors.psnr_db,
        flip_mean,
        max_channel_error: errors.max_channel_error,
        mean_channel_error: errors.mean_channel_error,
        pixels_differing: errors.pixels_differing,
        seconds,
        front_end_seconds,
        simulate_seconds,
        pixels_per_s: frame.samples.len() as f64 / simulate_seconds.max(1e-9),
        pixels_gated: render::gated_paths(&net)
            .into_iter()
            .map(|(path, _)| path)
            .zip(sim.held.iter().copied())
            .collect(),
    };
    if args.json {
        print_json(&serde_json::to_value(&summary).expect("a summary serialises"))?;
    } else {
        let mut written = vec![out.display().to_string()];
        written.extend(paths[1..].iter().map(|p| p.display().to_string()));
        if let Some(v) = &args.vcd {
            written.push(v.with_extension("gtkw").display().to_string());
        }
        print_text(&text(&summary, &scene.name, &scene.file, &net, &written))?;
    }
    Ok(())
}

fn text(s: &Summary, scene: &str, file: &str, net: &Netlist, written: &[String]) -> String {
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut row = |k: &str, v: String| rows.push(vec![k.to_string(), v]);
    row(
        "scene",
        format!("{scene} ({file}), {} × {}", s.width, s.height),
    );
    row("pipeline", format!("{} ({})", net.name, net.file));
    row(
        "pixels",
        format!(
            "{} covered, {} background, {} reused",
            s.covered_pixels, s.pixels_background, s.pixels_reused
        ),
    );
    if let Some(why) = &s.reuse_refused {
        row("no reuse", why.clone());
    }
    row("cycles", s.cycles.to_string());
    row(
        "ops",
        format!("{} evaluated, {} skipped", s.ops_evaluated, s.ops_skipped),
    );
    row(
        "PSNR",
        match s.psnr_db {
            Some(p) => format!("{p:.2} dB (covered pixels, against the exact image)"),
            None => "inf (the images agree on every pixel)".into(),
        },
    );
    row("mean FLIP", format!("{:.6}", s.flip_mean));
    row(
        "channel error",
        format!(
            "max {} levels, mean {:.4} levels",
            s.max_channel_error, s.mean_channel_error
        ),
    );
    row("pixels differing", s.pixels_differing.to_string());
    if !s.pixels_gated.is_empty() {
        let gated: Vec<String> = s
            .pixels_gated
            .iter()
            .map(|(path, n)| format!("{path} {n}"))
            .collect();
        row("pixels gated", gated.join(", "));
    }
    row(
        "time",
        format!(
            "{:.3} s ({:.3} s front end, {:.3} s simulation, {:.0} pixels/s)",
            s.seconds, s.front_end_seconds, s.simulate_seconds, s.pixels_per_s
        ),
    );
    row("written", written.join(", "));
    table(&["glint render", ""], &rows)
}

/// The pixel stream as a stimulus: `x, y`, each input's value and code (`<port>, <port>_raw`,
/// as `glint sim --out` writes them), each output's code (`<port>_raw`).
fn write_inputs(
    out: &mut dyn Write,
    net: &Netlist,
    frame: &Frame,
    rows: &Rows,
    sim: &render::Simulated,
) -> std::io::Result<()> {
    let mut header = vec!["x".to_string(), "y".to_string()];
    for p in &net.inputs {
        header.push(p.name.clone());
        header.push(format!("{}_raw", p.name));
    }
    header.extend(net.outputs.iter().map(|p| format!("{}_raw", p.name)));
    writeln!(out, "{}", header.join(","))?;
    let k = rows.inputs;
    let mut line = String::new();
    for (r, s) in frame.samples.iter().enumerate() {
        use std::fmt::Write as _;
        line.clear();
        write!(line, "{},{}", s.x, s.y).expect("to a string");
        for (v, c) in rows.reals[r * k..(r + 1) * k]
            .iter()
            .zip(&rows.codes[r * k..(r + 1) * k])
        {
            write!(line, ",{v},{c}").expect("to a string");
        }
        for c in &sim.outputs[r * sim.width..(r + 1) * sim.width] {
            write!(line, ",{c}").expect("to a string");
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// `net` with two more inputs, `x` and `y`, read by nothing: the pixel entering each cycle,
/// shown in the waveform.
fn with_coordinates(net: &Netlist) -> Netlist {
    let mut net = net.clone();
    let format = Format {
        signed: false,
        width: 16,
        frac: 0,
    };
    for name in ["x", "y"] {
        let signal = net.signals.len() as u32;
        net.signals.push(Signal {
            name: name.into(),
            format,
            driver: Driver::Input(net.inputs.len()),
        });
        net.inputs.push(Port {
            name: name.into(),
            format,
            signal,
            min: 0.0,
            max: 65535.0,
            saturate: false,
            doc: format!("pixel {}", if name == "x" { "column" } else { "row" }),
        });
    }
    net
}

/// The waveform of the window's pixels (in `format`), and its GTKWave save file.
fn write_window(
    path: &Path,
    format: WaveFormat,
    net: &Netlist,
    frame: &Frame,
    rows: &Rows,
    w: [u32; 4],
) -> Result<()> {
    let [x0, y0, x1, y1] = w;
    let net = with_coordinates(net);
    let k = rows.inputs;
    let mut stimulus = Stimulus::default();
    for (r, s) in frame.samples.iter().enumerate() {
        if (x0..=x1).contains(&s.x) && (y0..=y1).contains(&s.y) {
            let mut codes = rows.codes[r * k..(r + 1) * k].to_vec();
            let mut reals = rows.reals[r * k..(r + 1) * k].to_vec();
            codes.extend([s.x as u64, s.y as u64]);
            reals.extend([s.x as f64, s.y as f64]);
            stimulus.rows.push(Row {
                codes,
                reals,
                valid: true,
            });
        }
    }
    if stimulus.rows.is_empty() {
        return Err(Error::new(format!(
            "--window {x0},{y0},{x1},{y1} holds no covered pixel of the {} × {} image",
            frame.width, frame.height
        )));
    }
    let mut file = atomic::AtomicFile::create(path)?;
    let span = {
        let name = path.display().to_string();
        let mut trace = format.trace(&mut file, &net, &name, &Default::default())?;
        // Written on a thread of its own while this one simulates, as `glint sim` writes it.
        std::thread::scope(|scope| -> Result<_> {
            let mut offload = Offload::new(scope, &mut *trace, net.signals.len());
            let mut window = Window::new(&mut offload, &net, 0, None);
            Program::new(&net).run(&stimulus, Some(&mut window), None, Options::default())?;
            Ok(window.span())
        })?
    };
    file.commit()?;
    gtkw::write_files(&net, path, &span)
}
