//! `glint check` and `glint list`.

use super::{print_json, print_text, table};
use crate::builtin;
use crate::error::Result;
use crate::netlist::{self, Driver};
use clap::Args;
use serde::Serialize;

/// Arguments of `glint check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Pipeline file, or the name of a built-in pipeline.
    #[arg(default_value = builtin::DEFAULT)]
    pub pipeline: String,
    /// Swap an instance's pipeline, e.g. `--instance cosn=fig2_onepct` (repeatable; nested
    /// instances by dotted name, `cosn.exp2=exp2_cubic`).
    #[arg(long = "instance", value_name = "NAME=PIPELINE")]
    pub instance: Vec<crate::netlist::InstanceSwap>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `glint list`.
#[derive(Debug, Args)]
pub struct ListArgs {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `glint check`'s report: a validated pipeline's ports and elaborated components.
#[derive(Debug, Serialize)]
pub struct CheckReport {
    /// The pipeline's name.
    pub pipeline: String,
    /// Where it was read from.
    pub file: String,
    /// Its description (text only).
    #[serde(skip)]
    pub doc: String,
    /// Input ports.
    pub inputs: Vec<InputPort>,
    /// Output ports.
    pub outputs: Vec<OutputPort>,
    /// Elaborated components in evaluation order.
    pub components: Vec<ComponentRow>,
    /// Number of registers.
    pub registers: usize,
    /// Flip-flops in all registers.
    pub flip_flops: u64,
    /// Bits in all ROMs.
    pub rom_bits: u64,
}

/// An input port of [`CheckReport`].
#[derive(Debug, Serialize)]
pub struct InputPort {
    /// Port name.
    pub name: String,
    /// Its format, e.g. `u1.15`.
    pub format: String,
    /// Smallest value declared.
    pub min: f64,
    /// Largest value declared.
    pub max: f64,
}

/// An output port of [`CheckReport`].
#[derive(Debug, Serialize)]
pub struct OutputPort {
    /// Port name.
    pub name: String,
    /// Its format.
    pub format: String,
}

/// One elaborated component of [`CheckReport`].
#[derive(Debug, Serialize)]
pub struct ComponentRow {
    /// Dotted name.
    pub name: String,
    /// Kind, e.g. `Mul`.
    pub kind: String,
    /// Output format.
    pub format: String,
    /// Combinational level (0 reads only registers and inputs).
    pub level: u32,
    /// What drives each input port.
    pub inputs: Vec<Binding>,
}

/// An input port of a component and the component or signal driving it.
#[derive(Debug, Serialize)]
pub struct Binding {
    /// The port.
    pub port: String,
    /// The driving component (or input signal).
    pub from: String,
}

impl CheckReport {
    /// The report of a loaded netlist.
    pub fn of(net: &netlist::Netlist) -> CheckReport {
        let source = |s: u32| match net.signals[s as usize].driver {
            Driver::Node(n) => net.nodes[n].name.clone(),
            _ => net.signals[s as usize].name.clone(),
        };
        CheckReport {
            pipeline: net.name.clone(),
            file: net.file.clone(),
            doc: net.doc.clone(),
            inputs: net
                .inputs
                .iter()
                .map(|p| InputPort {
                    name: p.name.clone(),
                    format: p.format.to_string(),
                    min: p.min,
                    max: p.max,
                })
                .collect(),
            outputs: net
                .outputs
                .iter()
                .map(|p| OutputPort {
                    name: p.name.clone(),
                    format: p.format.to_string(),
                })
                .collect(),
            components: net
                .nodes
                .iter()
                .enumerate()
                .map(|(i, n)| ComponentRow {
                    name: n.name.clone(),
                    kind: n.kind.name().into(),
                    format: n.kind.format().to_string(),
                    level: net.levels[i],
                    inputs: n
                        .input_ports
                        .iter()
                        .zip(&n.inputs)
                        .map(|(p, &s)| Binding {
                            port: p.clone(),
                            from: source(s),
                        })
                        .collect(),
                })
                .collect(),
            registers: net.registers.len(),
            flip_flops: net.flip_flops(),
            rom_bits: net.rom_bits(),
        }
    }

    /// The report as text: a header and a table of the components.
    pub fn text(&self) -> String {
        let mut out = format!("{}: {} ({})\n", self.pipeline, self.doc, self.file);
        out.push_str(&format!(
            "{} components, {} registers ({} flip-flops), {} ROM bits\n\n",
            self.components.len(),
            self.registers,
            self.flip_flops,
            self.rom_bits
        ));
        let rows: Vec<Vec<String>> = self
            .components
            .iter()
            .map(|c| {
                let inputs: Vec<String> = c
                    .inputs
                    .iter()
                    .map(|b| format!("{}={}", b.port, b.from))
                    .collect();
                vec![
                    c.name.clone(),
                    c.kind.clone(),
                    c.format.clone(),
                    c.level.to_string(),
                    inputs.join(" "),
                ]
            })
            .collect();
        out.push_str(&table(
            &["component", "kind", "format", "level", "inputs"],
            &rows,
        ));
        out
    }
}

/// `glint list`'s report: the built-in pipelines.
#[derive(Debug, Serialize)]
pub struct PipelineList {
    /// Each built-in, in the order `glint list` shows them.
    pub pipelines: Vec<ListedPipeline>,
}

/// One built-in pipeline of [`PipelineList`].
#[derive(Debug, Serialize)]
pub struct ListedPipeline {
    /// Its name.
    pub name: String,
    /// Its description.
    pub doc: String,
    /// Whether it is the one run when none is named.
    pub default: bool,
}

impl PipelineList {
    /// The report as text: a table.
    pub fn text(&self) -> String {
        let cells: Vec<Vec<String>> = self
            .pipelines
            .iter()
            .map(|p| {
                let mark = if p.default { " (default)" } else { "" };
                vec![format!("{}{mark}", p.name), p.doc.clone()]
            })
            .collect();
        table(&["pipeline", "description"], &cells)
    }
}

/// Validates a pipeline and lists its components.
pub fn run(args: CheckArgs) -> Result<()> {
    let report = CheckReport::of(&netlist::load_swapped(&args.pipeline, &args.instance)?);
    if args.json {
        print_json(&report)?;
    } else {
        print_text(&report.text())?;
    }
    Ok(())
}

/// Lists the built-in pipelines.
pub fn list(args: ListArgs) -> Result<()> {
    let mut pipelines = Vec::new();
    for b in builtin::BUILTINS {
        let net = netlist::load(b.name)?;
        pipelines.push(ListedPipeline {
            name: b.name.to_string(),
            doc: net.doc,
            default: b.name == builtin::DEFAULT,
        });
    }
    let report = PipelineList { pipelines };
    if args.json {
        print_json(&report)?;
    } else {
        print_text(&report.text())?;
    }
    Ok(())
}
