//! The results table: one row per result, in input order.

use crate::netlist::Netlist;
use crate::sim::ResultRow;
use crate::stimulus::Stimulus;
use std::io::{self, Write};

/// Writes results as CSV: each input and output port as its exact real value (column named as
/// the port) and raw code (`<port>_raw`), the exact function of the given inputs
/// (`<output>_exact`) where the pipeline names one, and the `cycle` the result came out.
pub fn write_results(
    out: &mut dyn Write,
    netlist: &Netlist,
    stimulus: &Stimulus,
    results: &[ResultRow],
) -> io::Result<()> {
    let mut header: Vec<String> = Vec::new();
    for p in netlist.inputs.iter().chain(&netlist.outputs) {
        header.push(p.name.clone());
        header.push(format!("{}_raw", p.name));
    }
    if let Some(r) = &netlist.reference {
        for &o in &r.outs {
            header.push(format!("{}_exact", netlist.outputs[o].name));
        }
    }
    header.push("cycle".into());
    writeln!(out, "{}", header.join(","))?;
    let mut line = String::new();
    for result in results {
        line.clear();
        let row = &stimulus.rows[result.row];
        let ports = netlist
            .inputs
            .iter()
            .zip(&row.codes)
            .chain(netlist.outputs.iter().zip(&result.outputs));
        for (p, &code) in ports {
            line.push_str(&p.format.decimal_of(code));
            line.push(',');
            line.push_str(&code.to_string());
            line.push(',');
        }
        if let Some(r) = &netlist.reference {
            let args: Vec<f64> = r.args.iter().map(|&a| row.reals[a]).collect();
            for k in 0..r.outs.len() {
                line.push_str(&r.function.eval_output(&args, k).to_string());
                line.push(',');
            }
        }
        line.push_str(&result.out_cycle.to_string());
        writeln!(out, "{line}")?;
    }
    Ok(())
}
