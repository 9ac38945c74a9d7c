//! A GTKWave save file (`.gtkw`) for a waveform: opened with the VCD, it shows the clock, the
//! valid bits and the ports, then the pipeline stage by stage, each stage a collapsible group
//! holding the multiplexer selects computed in it and its registers, then the outputs. Vectors
//! are shown as the real numbers their codes stand for (decimal with GTKWave's fixed-point
//! shift); selects through translate filter files written beside the save file, each value
//! named by what it means (`x in (-0.5, 0]`). The view opens on the action: about
//! [`CLOCKS_SHOWN`] clocks fill the window from a few clocks before the first valid output, with
//! the marker on it.

use crate::format::Format;
use crate::netlist::{Netlist, SignalId};
use crate::output::atomic;
use crate::output::filter::{select_filters, SelectFilter};
use crate::output::scope::PERIOD_NS;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
// Trace flags of GTKWave's save files (gtkwave/src/analyzer.h: TR_*_B bit positions).
const TR_HEX: u64 = 1 << 1;
const TR_DEC: u64 = 1 << 2;
const TR_BIN: u64 = 1 << 3;
const TR_RJUSTIFY: u64 = 1 << 5;
const TR_BLANK: u64 = 1 << 9;
const TR_SIGNED: u64 = 1 << 10;
const TR_FTRANSLATED: u64 = 1 << 13;
const TR_GRP_BEGIN: u64 = 1 << 23;
const TR_GRP_END: u64 = 1 << 24;
const TR_FPDECSHIFT: u64 = 1 << 30;

/// Pipeline stage of every signal: a register's output is 1 + the deepest stage among the
/// signals it reads, a combinational signal the deepest stage it reads (inputs are stage 0).
pub fn signal_stages(net: &Netlist) -> Vec<u32> {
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
    stage_of_signal
}

/// Pipeline stage of every register: 1 + the deepest stage among the registers it reads
/// through combinational logic (inputs are stage 0).
pub fn register_stages(net: &Netlist) -> Vec<(usize, u32)> {
    let stage_of_signal = signal_stages(net);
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

/// Clocks the view's window spans when it opens.
pub const CLOCKS_SHOWN: u64 = 30;
/// Clocks shown before the first valid output.
pub const CLOCKS_BEFORE: u64 = 3;
/// The window GTKWave opens: width and height in pixels.
const WINDOW: (u32, u32) = (1600, 900);
/// The width of the signal names' pane.
const SIGNALS_WIDTH: u32 = 300;
/// Pixels of the window that are not the waves' pane: the names' pane, the folded signal tree
/// and GTKWave's borders and scroll bar (measured on GTKWave 3.3.118 under Xvfb: a 1234-pixel
/// pane).
const WAVE_MARGIN: u32 = SIGNALS_WIDTH + 66;
/// GTKWave's pixels per "frame" of its zoom (`calczoom` in GTKWave's source).
const PIXELS_PER_FRAME: f64 = 200.0;
/// Named markers a save file lists after the primary one (`A`..`Z`, unset).
const NAMED_MARKERS: usize = 26;

/// The part of a run a waveform holds, and where its first valid output is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span {
    /// The first cycle dumped.
    pub from: u64,
    /// The first cycle past the dump.
    pub to: u64,
    /// The first dumped cycle with `out_valid` high, if any.
    pub first_out: Option<u64>,
}

impl Span {
    /// GTKWave's zoom, such that [`CLOCKS_SHOWN`] clocks fill the waves' pane: GTKWave shows
    /// 2^-zoom time units (ns here) in [`PIXELS_PER_FRAME`] pixels.
    pub fn zoom() -> f64 {
        let pixels = f64::from(WINDOW.0 - WAVE_MARGIN);
        let ns_per_pixel = (CLOCKS_SHOWN * PERIOD_NS) as f64 / pixels;
        -(ns_per_pixel * PIXELS_PER_FRAME).log2()
    }

    /// The time at the window's left edge: a few clocks before the first valid output, not
    /// before the dump's start.
    pub fn start_ns(&self) -> u64 {
        let cycle = match self.first_out {
            Some(c) => c.saturating_sub(CLOCKS_BEFORE).max(self.from),
            None => self.from,
        };
        cycle * PERIOD_NS
    }

    /// The marker: the first valid output's rising edge, if there is one.
    pub fn marker_ns(&self) -> Option<u64> {
        self.first_out.map(|c| c * PERIOD_NS)
    }
}

/// A save file and the translate filter files it names.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// The `.gtkw` text.
    pub save: String,
    /// Each filter file: its path (beside the save file) and its text.
    pub filters: Vec<(PathBuf, String)>,
}

/// The save file written beside a waveform.
pub fn view_path(waveform: &Path) -> PathBuf {
    waveform.with_extension("gtkw")
}

/// The translate filter of a select signal, beside the waveform: `<stem>.<signal>.filter`.
pub fn filter_path(waveform: &Path, net: &Netlist, signal: SignalId) -> PathBuf {
    let stem = waveform
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    waveform.with_file_name(format!(
        "{stem}.{}.filter",
        net.signals[signal as usize].name
    ))
}

/// Writes traces, emitting a flags line only when the flags change.
struct Traces<'a> {
    out: &'a mut dyn Write,
    top: &'a str,
    flags: u64,
}

impl Traces<'_> {
    /// A trace shown under its own name with its format.
    fn trace(&mut self, name: &str, format: Format) -> io::Result<()> {
        self.named(name, None, format, None)
    }

    /// A trace shown as `label` (GTKWave's alias), through the numbered translate filter file
    /// `filter` if given.
    fn named(
        &mut self,
        name: &str,
        label: Option<&str>,
        format: Format,
        filter: Option<(usize, &Path)>,
    ) -> io::Result<()> {
        let (flags, shift) = match filter {
            Some(_) => (TR_RJUSTIFY | TR_DEC | TR_FTRANSLATED, None),
            None => display(format),
        };
        self.flags(flags)?;
        if let Some(shift) = shift {
            writeln!(self.out, "[fpshift_count] {shift}")?;
        }
        if let Some((index, path)) = filter {
            writeln!(self.out, "^{index} {}", path.display())?;
        }
        match (label, filter, format.width) {
            // GTKWave translates vectors only: a bit goes through its filter as a 1-bit vector
            // (`#{name} bit`), which the label names.
            (Some(label), Some(_), 1) => {
                return writeln!(self.out, "#{{{label}}} {}.{name}", self.top);
            }
            (Some(label), _, _) => write!(self.out, "+{{{label}}} ")?,
            (None, _, _) => {}
        }
        if format.width == 1 {
            writeln!(self.out, "{}.{name}", self.top)
        } else {
            writeln!(self.out, "{}.{name}[{}:0]", self.top, format.width - 1)
        }
    }

    fn flags(&mut self, flags: u64) -> io::Result<()> {
        if flags != self.flags {
            writeln!(self.out, "@{flags:x}")?;
            self.flags = flags;
        }
        Ok(())
    }

    /// The start (`end` false) or end of a group, open when GTKWave starts.
    fn group(&mut self, text: &str, end: bool) -> io::Result<()> {
        self.flags(TR_BLANK | if end { TR_GRP_END } else { TR_GRP_BEGIN })?;
        writeln!(self.out, "-{text}")
    }
}

/// A register's or select's label: GTKWave shortens dotted aliases to their last part, so a
/// slash keeps the instance visible.
fn label(name: &str) -> String {
    name.replace('.', "/")
}

/// The save file for `net`'s waveform at `waveform`, holding `span`, and its filter files.
pub fn view(net: &Netlist, waveform: &Path, span: &Span) -> View {
    let filters = select_filters(net);
    let mut save = Vec::new();
    write_view(&mut save, net, waveform, span, &filters).expect("writing to memory");
    View {
        save: String::from_utf8(save).expect("the save file is UTF-8"),
        filters: filters
            .iter()
            .map(|f| (filter_path(waveform, net, f.signal), f.text()))
            .collect(),
    }
}

/// Writes the save file beside `waveform` and its filter files, each atomically.
pub fn write_files(net: &Netlist, waveform: &Path, span: &Span) -> crate::error::Result<()> {
    let view = view(net, waveform, span);
    for (path, text) in &view.filters {
        atomic::write(path, text.as_bytes())?;
    }
    atomic::write(&view_path(waveform), view.save.as_bytes())
}

fn write_view(
    out: &mut dyn Write,
    net: &Netlist,
    waveform: &Path,
    span: &Span,
    filters: &[SelectFilter],
) -> io::Result<()> {
    writeln!(
        out,
        "[*] glint {}: view of {}",
        env!("CARGO_PKG_VERSION"),
        net.name
    )?;
    writeln!(out, "[dumpfile] \"{}\"", waveform.display())?;
    writeln!(out, "[timestart] {}", span.start_ns())?;
    writeln!(out, "[size] {} {}", WINDOW.0, WINDOW.1)?;
    writeln!(out, "[sst_expanded] 0")?;
    writeln!(out, "[signals_width] {SIGNALS_WIDTH}")?;
    write!(
        out,
        "*{:.6} {}",
        Span::zoom(),
        span.marker_ns().map_or(-1, |t| t as i64)
    )?;
    for _ in 0..NAMED_MARKERS {
        write!(out, " -1")?;
    }
    writeln!(out)?;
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
    let filter_of = |s: SignalId| {
        filters
            .iter()
            .position(|f| f.signal == s)
            .map(|i| (i + 1, filter_path(waveform, net, s)))
    };
    let signal_stage = signal_stages(net);
    let mut stages = register_stages(net);
    stages.sort_by_key(|&(r, s)| (s, r));
    let last = stages.last().map_or(0, |&(_, s)| s);
    for stage in 1..=last {
        let title = format!("stage {stage}");
        t.group(&title, false)?;
        // The selects computed in this stage's logic (those registers delay are shown as such).
        for f in filters {
            let s = f.signal as usize;
            let Some(node) = net.driver_node(f.signal) else {
                continue;
            };
            if node.kind.is_register() || signal_stage[s] + 1 != stage {
                continue;
            }
            let (index, path) = filter_of(f.signal).expect("a select has its filter");
            t.named(
                &format!("{}.{}", node.name, node.kind.output_port()),
                Some(&format!("{} select", label(&node.name))),
                net.signals[s].format,
                Some((index, &path)),
            )?;
        }
        for &(r, _) in stages.iter().filter(|&&(_, s)| s == stage) {
            let node = &net.nodes[r];
            let filter = filter_of(node.output);
            t.named(
                &format!("{}.q", node.name),
                Some(&format!("{} {}", label(&node.name), node.kind.format())),
                node.kind.format(),
                filter.as_ref().map(|(i, p)| (*i, p.as_path())),
            )?;
        }
        t.group(&title, true)?;
    }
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
        let span = Span {
            from: 0,
            to: 100,
            first_out: Some(5),
        };
        let text = view(&net, Path::new("fig2_cosn.vcd"), &span).save;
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
        assert!(text.contains("@1000200\n-stage 5\n"), "{text}");
    }
}
