//! A GTKWave save file (`.gtkw`) for a waveform: opened with the VCD, it shows the clock, the
//! valid bits and the ports, then the pipeline registers stage by stage, each vector displayed as
//! the real number its code stands for (decimal with GTKWave's fixed-point shift).

use crate::format::Format;
use crate::netlist::Netlist;
use std::io::{self, Write};

// Trace flags of GTKWave's save files (gtkwave/src/analyzer.h: TR_*_B bit positions).
const TR_HEX: u64 = 1 << 1;
const TR_DEC: u64 = 1 << 2;
const TR_BIN: u64 = 1 << 3;
const TR_RJUSTIFY: u64 = 1 << 5;
const TR_BLANK: u64 = 1 << 9;
const TR_SIGNED: u64 = 1 << 10;
const TR_FPDECSHIFT: u64 = 1 << 30;

/// Pipeline stage of every register: 1 + the deepest stage among the registers it reads
/// through combinational logic (inputs are stage 0).
pub fn register_stages(net: &Netlist) -> Vec<(usize, u32)> {
    let mut stage_of_signal = vec![0u32; net.signals.len()];
    // Registers only ever read registers of earlier stages, so settling to a fixpoint over the
    // levelised order converges in as many rounds as there are stages.
    let mut changed = true;
    let mut rounds = 0;
    while changed && rounds <= net.registers.len() {
        changed = false;
        rounds += 1;
        for &n in &net.comb_order {
            let node = &net.nodes[n];
            let s = node
                .inputs
                .iter()
                .map(|&i| stage_of_signal[i as usize])
                .max()
                .unwrap_or(0);
            if stage_of_signal[node.output as usize] != s {
                stage_of_signal[node.output as usize] = s;
                changed = true;
            }
        }
        for &r in &net.registers {
            let node = &net.nodes[r];
            let s = 1 + node
                .inputs
                .iter()
                .map(|&i| stage_of_signal[i as usize])
                .max()
                .unwrap_or(0);
            let s = s.min(net.registers.len() as u32);
            if stage_of_signal[node.output as usize] != s {
                stage_of_signal[node.output as usize] = s;
                changed = true;
            }
        }
    }
    net.registers
        .iter()
        .map(|&r| (r, stage_of_signal[net.nodes[r].output as usize]))
        .collect()
}

/// Display flags and fixed-point shift for a format.
fn display(format: Format) -> (u64, Option<i32>) {
    if format.width == 1 {
        return (TR_RJUSTIFY | TR_BIN, None);
    }
    let signed = if format.signed { TR_SIGNED } else { 0 };
    if format.frac > 0 && format.frac < 64 {
        (
            TR_RJUSTIFY | TR_DEC | signed | TR_FPDECSHIFT,
            Some(format.frac),
        )
    } else if format.frac == 0 {
        (TR_RJUSTIFY | TR_DEC | signed, None)
    } else {
        (TR_RJUSTIFY | TR_HEX, None)
    }
}

/// Writes traces, emitting a flags line only when the flags change.
struct Traces<'a> {
    out: &'a mut dyn Write,
    top: &'a str,
    flags: u64,
}

impl Traces<'_> {
    /// A trace shown as `label` (GTKWave's alias) with its format, or under its own name.
    fn trace(&mut self, name: &str, format: Format) -> io::Result<()> {
        self.named(name, None, format)
    }

    fn named(&mut self, name: &str, label: Option<&str>, format: Format) -> io::Result<()> {
        let (flags, shift) = display(format);
        if flags != self.flags {
            writeln!(self.out, "@{flags:x}")?;
            self.flags = flags;
        }
        if let Some(shift) = shift {
            writeln!(self.out, "[fpshift_count] {shift}")?;
        }
        if let Some(label) = label {
            write!(self.out, "+{{{label} {format}}} ")?;
        }
        if format.width == 1 {
            writeln!(self.out, "{}.{name}", self.top)
        } else {
            writeln!(self.out, "{}.{name}[{}:0]", self.top, format.width - 1)
        }
    }

    fn label(&mut self, text: &str) -> io::Result<()> {
        writeln!(self.out, "@{TR_BLANK:x}")?;
        self.flags = TR_BLANK;
        writeln!(self.out, "-{text}")
    }
}

/// Writes the save file for `net`'s waveform at `dumpfile`.
pub fn write_view(out: &mut dyn Write, net: &Netlist, dumpfile: &str) -> io::Result<()> {
    writeln!(
        out,
        "[*] glint {}: view of {}",
        env!("CARGO_PKG_VERSION"),
        net.name
    )?;
    writeln!(out, "[dumpfile] \"{dumpfile}\"")?;
    writeln!(out, "[timestart] 0")?;
    writeln!(out, "[size] 1400 800")?;
    writeln!(out, "[signals_width] 260")?;
    let mut t = Traces {
        out,
        top: &net.name,
        flags: u64::MAX,
    };
    t.trace("clk", Format::BIT)?;
    t.trace("in_valid", Format::BIT)?;
    for p in &net.inputs {
        t.trace(&p.name, p.format)?;
    }
    let mut stages = register_stages(net);
    stages.sort_by_key(|&(r, s)| (s, r));
    let mut current = 0;
    for (r, stage) in stages {
        if stage != current {
            t.label(&format!("stage {stage} registers"))?;
            current = stage;
        }
        let node = &net.nodes[r];
        // GTKWave shortens dotted aliases to their last part; a slash keeps the instance visible.
        t.named(
            &format!("{}.q", node.name),
            Some(&node.name.replace('.', "/")),
            node.kind.format(),
        )?;
    }
    t.label("outputs")?;
    t.trace("out_valid", Format::BIT)?;
    for p in &net.outputs {
        t.trace(&p.name, p.format)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig2_registers_fall_into_five_stages() {
        let net = crate::netlist::load("fig2_cosn").unwrap();
        let stage = |name: &str| {
            let r = net.nodes.iter().position(|n| n.name == name).unwrap();
            register_stages(&net)
                .into_iter()
                .find(|&(n, _)| n == r)
                .unwrap()
                .1
        };
        assert_eq!(stage("v1"), 1);
        assert_eq!(stage("r1_log"), 1);
        assert_eq!(stage("r2_x"), 2);
        assert_eq!(stage("exp2.r1_a"), 3);
        assert_eq!(stage("exp2.r3_y"), 5);
        let mut text = Vec::new();
        write_view(&mut text, &net, "fig2_cosn.vcd").unwrap();
        let text = String::from_utf8(text).unwrap();
        assert!(
            text.contains("@40000024\n[fpshift_count] 15\nfig2_cosn.cos[15:0]\n"),
            "{text}"
        );
        assert!(
            text.contains(
                "@40000424\n[fpshift_count] 17\n+{r1_log s4.17} fig2_cosn.r1_log.q[20:0]\n"
            ),
            "{text}"
        );
        assert!(text.contains("-stage 5 registers\n"));
    }
}
