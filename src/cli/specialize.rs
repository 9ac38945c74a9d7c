//! `glint specialize`: the pipeline a set of input constraints needs, written as a pipeline file.

use super::{print_json, print_text, table};
use crate::error::{Error, Result};
use crate::output::atomic;
use crate::report::{self, Report, DEFAULT_GATE_DELAY_PS};
use crate::specialize::scene::{self as from_scene, PortOverScene};
use crate::specialize::verify::{self, Backend, PixelEquivalence};
use crate::specialize::{self as pass, Bound, Constraints};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `glint specialize`.
#[derive(Debug, Args)]
pub struct SpecializeArgs {
    /// Pipeline file, or the name of a built-in pipeline.
    pub pipeline: String,
    /// Bind an input port to a constant: `n=80` (repeatable).
    #[arg(long = "const", value_name = "PORT=VALUE")]
    pub constants: Vec<String>,
    /// Narrow an input port's range: `cos=0.5:1` (repeatable).
    #[arg(long = "range", value_name = "PORT=MIN:MAX")]
    pub ranges: Vec<String>,
    /// Take the constraints from a scene (a file or a built-in name): a port whose code is the
    /// same on every covered pixel becomes a constant, any other is narrowed to the codes the
    /// pixels hold; the result is also checked on every pixel of the scene.
    #[arg(long, value_name = "SCENE", conflicts_with_all = ["constants", "ranges"])]
    pub scene: Option<String>,
    /// The specialised pipeline file to write.
    #[arg(short, long, value_name = "OUT.ron")]
    pub output: PathBuf,
    /// Rows of the equivalence check against the general pipeline: every combination of input
    /// codes in range when there are at most this many, else this many random ones.
    #[arg(long, value_name = "N", default_value_t = 1 << 18)]
    pub check_rows: usize,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// Figures of one pipeline, before or after.
#[derive(Debug, Serialize)]
struct Figures {
    gates_nand2: f64,
    rom_bits: u64,
    flip_flops: u64,
    critical_path_gates: u32,
    components: usize,
}

impl Figures {
    fn of(r: &Report, components: usize) -> Figures {
        Figures {
            gates_nand2: (r.gates * 10.0).round() / 10.0,
            rom_bits: r.rom_bits,
            flip_flops: r.flip_flops,
            critical_path_gates: r.critical_path_gates(),
            components,
        }
    }
}

/// What `glint specialize` prints: this struct is the JSON object, and the text renders it.
#[derive(Debug, Serialize)]
struct SpecializeOutput<'a> {
    pipeline: &'a str,
    file: &'a str,
    /// The specialised pipeline file written.
    output: String,
    constraints: &'a Constraints,
    before: Figures,
    after: Figures,
    check: &'a verify::Equivalence,
    notes: &'a pass::Notes,
    /// With `--scene`.
    scene: Option<SceneJson<'a>>,
}

/// What `--scene` adds to the JSON report.
#[derive(Debug, Serialize)]
struct SceneJson<'a> {
    scene: &'a str,
    file: &'a str,
    materials: &'a [String],
    pixels: usize,
    ports: &'a [PortOverScene],
    pixel_check: &'a PixelEquivalence,
}

/// Parses `PORT=VALUE`, or `PORT=MIN:MAX` when `range`.
fn parse(text: &str, range: bool) -> Result<(String, Bound)> {
    let option = if range { "--range" } else { "--const" };
    let bad = || {
        Error::new(format!(
            "{option} {text}: expected {}",
            if range { "PORT=MIN:MAX" } else { "PORT=VALUE" }
        ))
    };
    let (port, value) = text.split_once('=').ok_or_else(bad)?;
    let number = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(bad)
    };
    let bound = if range {
        let (lo, hi) = value.split_once(':').ok_or_else(bad)?;
        Bound::Range(number(lo)?, number(hi)?)
    } else {
        Bound::Const(number(value)?)
    };
    Ok((port.trim().to_string(), bound))
}

/// Runs `glint specialize`.
pub fn run(args: SpecializeArgs) -> Result<()> {
    let mut constraints = Constraints::default();
    for c in &args.constants {
        constraints.ports.push(parse(c, false)?);
    }
    for r in &args.ranges {
        constraints.ports.push(parse(r, true)?);
    }
    let out = args.output.display().to_string();
    if !out.ends_with(".ron") {
        return Err(Error::new("the output must be a .ron file").in_file(out));
    }
    let general = crate::specialize::load_general(&args.pipeline)?;
    let scene = match &args.scene {
        Some(spec) => {
            let scene = crate::scene::load(spec)?;
            let over = from_scene::constraints(&general, &scene)?;
            constraints = over.constraints.clone();
            Some((scene, over))
        }
        None => None,
    };
    // Fail on an unwritable path before the work.
    let file = atomic::AtomicFile::create(&args.output)?;
    let special = pass::specialize(&general, &constraints)?;
    let check = verify::check(
        &general,
        &special.netlist,
        args.check_rows.max(1),
        1,
        Backend::Kernel,
    )?;
    if check.mismatches > 0 {
        return Err(Error::new(format!(
            "internal error: the specialised pipeline differs from the general one on {} of {} rows (first: {}); nothing written",
            check.mismatches,
            check.rows,
            check.first_mismatch.unwrap_or_default()
        )));
    }
    let pixel_check = match &scene {
        Some((_, over)) => {
            let c = verify::check_pixels(&general, &special.netlist, &over.rows)?;
            if c.mismatches > 0 {
                return Err(Error::new(format!(
                    "internal error: the specialised pipeline differs from the general one on {} of the scene's {} pixels (first: {}); nothing written",
                    c.mismatches,
                    c.pixels,
                    c.first_mismatch.unwrap_or_default()
                )));
            }
            Some(c)
        }
        None => None,
    };
    {
        use std::io::Write;
        let mut f = file;
        f.write_all(special.ron.as_bytes())
            .map_err(|e| Error::io(&args.output, "write the pipeline", e))?;
        f.commit()?;
    }
    let before = report::report(&general, DEFAULT_GATE_DELAY_PS);
    let after = report::report(&special.netlist, DEFAULT_GATE_DELAY_PS);
    let output = SpecializeOutput {
        pipeline: &general.name,
        file: &general.file,
        output: out,
        constraints: &constraints,
        before: Figures::of(&before, general.nodes.len()),
        after: Figures::of(&after, special.netlist.nodes.len()),
        check: &check,
        notes: &special.notes,
        scene: scene
            .as_ref()
            .zip(pixel_check.as_ref())
            .map(|((sc, over), pc)| SceneJson {
                scene: &sc.name,
                file: &sc.file,
                materials: &over.materials,
                pixels: over.rows.len(),
                ports: &over.ports,
                pixel_check: pc,
            }),
    };
    if args.json {
        print_json(&output)?;
    } else {
        print_text(&text(&output))?;
    }
    Ok(())
}

/// The text `glint specialize` prints without `--json`.
fn text(o: &SpecializeOutput) -> String {
    let mut text = format!("glint specialize {} → {}\n\n", o.file, o.output);
    if let Some(sc) = &o.scene {
        let constant: Vec<&str> = sc
            .ports
            .iter()
            .filter(|p| p.constant)
            .map(|p| p.port.as_str())
            .collect();
        text.push_str(&format!(
            "scene `{}`: {} covered pixels, materials {}; constant over the scene: {}\n\n",
            sc.scene,
            sc.pixels,
            sc.materials.join(", "),
            if constant.is_empty() {
                "none".to_string()
            } else {
                constant.join(" ")
            }
        ));
    }
    let (before, after) = (&o.before, &o.after);
    let rows = vec![
        vec![
            "gates (NAND2)".into(),
            format!("{:.1}", before.gates_nand2),
            format!("{:.1}", after.gates_nand2),
        ],
        vec![
            "ROM bits".into(),
            before.rom_bits.to_string(),
            after.rom_bits.to_string(),
        ],
        vec![
            "flip-flops".into(),
            before.flip_flops.to_string(),
            after.flip_flops.to_string(),
        ],
        vec![
            "critical path (gate delays)".into(),
            before.critical_path_gates.to_string(),
            after.critical_path_gates.to_string(),
        ],
        vec![
            "components".into(),
            before.components.to_string(),
            after.components.to_string(),
        ],
    ];
    text.push_str(&table(&["", "general", "specialised"], &rows));
    let n = o.notes;
    text.push_str(&format!(
        "\nfolded {}, removed {}, multipliers rewritten {}, ROMs cut {}, selects cut {}, registers narrowed {} (the file's comments list them)\n",
        n.folded.len(),
        n.removed.len(),
        n.multipliers.len(),
        n.roms.len(),
        n.selects.len(),
        n.narrowed.len()
    ));
    text.push_str(&format!(
        "checked against the general pipeline on {} rows{}: same output codes and cycles\n",
        o.check.rows,
        if o.check.exhaustive {
            " (every input code in range)"
        } else {
            " (random, and every corner)"
        }
    ));
    if let Some(sc) = &o.scene {
        text.push_str(&format!(
            "and on every one of the scene's {} covered pixels: same output codes\n",
            sc.pixel_check.pixels
        ));
    }
    text
}
