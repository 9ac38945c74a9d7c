//! `glint check` and `glint list`.

use super::{print_json, table};
use crate::builtin;
use crate::error::Result;
use crate::netlist::{self, Driver};
use clap::Args;
use serde_json::json;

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

/// Validates a pipeline and lists its components.
pub fn run(args: CheckArgs) -> Result<()> {
    let net = netlist::load_swapped(&args.pipeline, &args.instance)?;
    let source = |s: u32| match net.signals[s as usize].driver {
        Driver::Node(n) => net.nodes[n].name.clone(),
        _ => net.signals[s as usize].name.clone(),
    };
    if args.json {
        let components: Vec<_> = net
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| {
                json!({
                    "name": n.name,
                    "kind": n.kind.name(),
                    "format": n.kind.format().to_string(),
                    "level": net.levels[i],
                    "inputs": n.input_ports.iter().zip(&n.inputs).map(|(p, &s)| json!({"port": p, "from": source(s)})).collect::<Vec<_>>(),
                })
            })
            .collect();
        print_json(&json!({
            "pipeline": net.name,
            "file": net.file,
            "inputs": net.inputs.iter().map(|p| json!({"name": p.name, "format": p.format.to_string(), "min": p.min, "max": p.max})).collect::<Vec<_>>(),
            "outputs": net.outputs.iter().map(|p| json!({"name": p.name, "format": p.format.to_string()})).collect::<Vec<_>>(),
            "components": components,
            "registers": net.registers.len(),
            "flip_flops": net.flip_flops(),
            "rom_bits": net.rom_bits(),
        }));
        return Ok(());
    }
    println!("{}: {} ({})", net.name, net.doc, net.file);
    println!(
        "{} components, {} registers ({} flip-flops), {} ROM bits\n",
        net.nodes.len(),
        net.registers.len(),
        net.flip_flops(),
        net.rom_bits()
    );
    let rows: Vec<Vec<String>> = net
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let inputs: Vec<String> = n
                .input_ports
                .iter()
                .zip(&n.inputs)
                .map(|(p, &s)| format!("{p}={}", source(s)))
                .collect();
            vec![
                n.name.clone(),
                n.kind.name().into(),
                n.kind.format().to_string(),
                net.levels[i].to_string(),
                inputs.join(" "),
            ]
        })
        .collect();
    print!(
        "{}",
        table(&["component", "kind", "format", "level", "inputs"], &rows)
    );
    Ok(())
}

/// Lists the built-in pipelines.
pub fn list(args: ListArgs) -> Result<()> {
    let mut rows = Vec::new();
    for b in builtin::BUILTINS {
        let net = netlist::load(b.name)?;
        rows.push((b.name, net));
    }
    if args.json {
        let list: Vec<_> = rows
            .iter()
            .map(|(name, net)| json!({"name": name, "doc": net.doc, "default": *name == builtin::DEFAULT}))
            .collect();
        print_json(&json!({ "pipelines": list }));
    } else {
        let cells: Vec<Vec<String>> = rows
            .iter()
            .map(|(name, net)| {
                let mark = if *name == builtin::DEFAULT {
                    " (default)"
                } else {
                    ""
                };
                vec![format!("{name}{mark}"), net.doc.clone()]
            })
            .collect();
        print!("{}", table(&["pipeline", "description"], &cells));
    }
    Ok(())
}
