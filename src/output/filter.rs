//! GTKWave translate filters for multiplexer selects: each value a select can take, named by
//! what it means, derived from the netlist (the comparators, and the constants they compare
//! with, that drive the select), e.g. `x in (-0.5, 0]` for the 2^x block's segment select.

use crate::component::cmp::CmpOp;
use crate::component::Primitive;
use crate::netlist::ranges::{port_ranges, signal_ranges};
use crate::netlist::{Netlist, SignalId};

/// One select signal and the names of its values.
#[derive(Clone, Debug, PartialEq)]
pub struct SelectFilter {
    /// The select signal (a multiplexer's `sel`).
    pub signal: SignalId,
    /// `(value, meaning)`, one per value the multiplexers it drives can select.
    pub names: Vec<(u64, String)>,
}

impl SelectFilter {
    /// The filter file's text: `value meaning` lines, the value in decimal as GTKWave shows an
    /// unsigned decimal trace.
    pub fn text(&self) -> String {
        self.names
            .iter()
            .map(|(v, n)| format!("{v} {n}\n"))
            .collect()
    }
}

/// Every distinct multiplexer select of `net`, in node order, with its values' meanings.
pub fn select_filters(net: &Netlist) -> Vec<SelectFilter> {
    let ranges = signal_ranges(net, &port_ranges(net));
    let mut out: Vec<SelectFilter> = Vec::new();
    for node in &net.nodes {
        let Primitive::Mux(mux) = &node.kind else {
            continue;
        };
        let sel = node.inputs[0];
        if out.iter().any(|f| f.signal == sel) {
            continue;
        }
        let names = derived(net, &ranges, sel).unwrap_or_else(|| {
            // No comparator behind it: name each value by the input it selects.
            node.inputs[1..]
                .iter()
                .enumerate()
                .take(mux.count)
                .map(|(k, &s)| (k as u64, format!("selects {}", short(net, s))))
                .collect()
        });
        out.push(SelectFilter { signal: sel, names });
    }
    out
}

/// The signal behind a chain of registers (a select delayed with the data it belongs to).
fn through_registers(net: &Netlist, mut signal: SignalId) -> SignalId {
    while let Some(node) = net.driver_node(signal) {
        match node.kind {
            Primitive::Reg(_) => signal = node.inputs[0],
            _ => break,
        }
    }
    signal
}

/// A comparator of a signal with a constant: the signal, the operator and the constant's value.
fn threshold(net: &Netlist, signal: SignalId) -> Option<(SignalId, CmpOp, f64)> {
    let node = net.driver_node(through_registers(net, signal))?;
    let Primitive::Cmp(cmp) = &node.kind else {
        return None;
    };
    let constant = net.driver_node(node.inputs[1])?;
    let Primitive::Const(k) = &constant.kind else {
        return None;
    };
    Some((node.inputs[0], cmp.op, k.format.real_of(k.code)))
}

/// A number as the filter shows it: the shortest decimal that reads back as it (no `-0`).
fn number(v: f64) -> String {
    format!("{}", v + 0.0)
}

/// A signal's name for a reader: the instance port naming it when one does (`x` inside the
/// 2^x block), otherwise its own name, without the instance prefix.
fn short(net: &Netlist, signal: SignalId) -> String {
    let name = net
        .aliases
        .iter()
        .rev()
        .find(|a| a.signal == signal)
        .map_or(net.signals[signal as usize].name.as_str(), |a| {
            a.name.as_str()
        });
    name.rsplit('.').next().unwrap_or(name).to_string()
}

/// The meanings of a select driven by comparators with constants, if it is.
fn derived(net: &Netlist, ranges: &[(i128, i128)], sel: SignalId) -> Option<Vec<(u64, String)>> {
    if let Some((a, op, t)) = threshold(net, sel) {
        let name = short(net, a);
        let (yes, no) = match op {
            CmpOp::Lt => ("<", ">="),
            CmpOp::Le => ("<=", ">"),
            CmpOp::Gt => (">", "<="),
            CmpOp::Ge => (">=", "<"),
            CmpOp::Eq => ("=", "!="),
            CmpOp::Ne => ("!=", "="),
        };
        let t = number(t);
        return Some(vec![
            (0, format!("{name} {no} {t}")),
            (1, format!("{name} {yes} {t}")),
        ]);
    }
    let node = net.driver_node(through_registers(net, sel))?;
    let Primitive::Priority(_) = node.kind else {
        return None;
    };
    // A priority encoder of comparisons of one signal with falling (`>`, `>=`) or rising
    // (`<`, `<=`) thresholds: value k is the k-th interval.
    let cmps: Vec<(SignalId, CmpOp, f64)> = node
        .inputs
        .iter()
        .map(|&s| threshold(net, s))
        .collect::<Option<_>>()?;
    let (a, op, _) = cmps[0];
    if cmps.iter().any(|&(s, o, _)| s != a || o != op) {
        return None;
    }
    let ts: Vec<f64> = cmps.iter().map(|c| c.2).collect();
    let format = net.signals[a as usize].format;
    let (lo, hi) = ranges[a as usize];
    let (lo, hi) = (
        format.real_of(format.code_of(lo)),
        format.real_of(format.code_of(hi)),
    );
    let name = short(net, a);
    let falling = ts.windows(2).all(|w| w[0] > w[1]);
    let rising = ts.windows(2).all(|w| w[0] < w[1]);
    let n = ts.len();
    let interval = |k: usize| -> Option<String> {
        let (l, h) = match op {
            // x > t0 first: (t0, hi], (t1, t0], ..., [lo, t_last]
            CmpOp::Gt | CmpOp::Ge if falling => (
                if k < n { Some(ts[k]) } else { None },
                if k > 0 { Some(ts[k - 1]) } else { None },
            ),
            // x < t0 first: [lo, t0), [t0, t1), ..., [t_last, hi]
            CmpOp::Lt | CmpOp::Le if rising => (
                if k > 0 { Some(ts[k - 1]) } else { None },
                if k < n { Some(ts[k]) } else { None },
            ),
            _ => return None,
        };
        // Which ends are open: `>` keeps the lower threshold out, `>=` the upper one, and so on.
        let low_open = match (op, l) {
            (_, None) => false,
            (CmpOp::Gt | CmpOp::Le, Some(_)) => true,
            _ => false,
        };
        let high_open = match (op, h) {
            (_, None) => false,
            (CmpOp::Ge | CmpOp::Lt, Some(_)) => true,
            _ => false,
        };
        let l = number(l.unwrap_or(lo));
        let h = number(h.unwrap_or(hi));
        Some(format!(
            "{name} in {}{l}, {h}{}",
            if low_open { "(" } else { "[" },
            if high_open { ")" } else { "]" }
        ))
    };
    (0..=n)
        .map(|k| interval(k).map(|text| (k as u64, text)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig5_segments_are_named_by_their_intervals() {
        let net = crate::netlist::load("fig5_exp2").unwrap();
        let filters = select_filters(&net);
        let texts: Vec<String> = filters.iter().map(SelectFilter::text).collect();
        assert_eq!(
            texts,
            [
                "0 x in (-0.5, 0]\n1 x in (-1, -0.5]\n2 x in (-2, -1]\n3 x in (-3, -2]\n\
                 4 x in (-4, -3]\n5 x in [-8, -4]\n",
                "0 x != 0\n1 x = 0\n",
            ]
        );
    }
}
