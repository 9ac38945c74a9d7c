//! What the two waveform writers ([`super::vcd`] and [`super::fst`]) share: the options, the
//! clock period, the scope tree of a netlist with the variables [`WaveOptions::signals`] keeps,
//! and the bit table.
//!
//! Layout: a top scope named after the pipeline with `clk`, `in_valid`, the ports and
//! `out_valid`; inside it one scope per component (nested by instance) holding its input ports
//! and its output port, each a vector of its real width. A port that is another component's
//! output is the same signal, so both formats store its values once (a VCD identifier, an FST
//! alias).

use crate::error::{Error, Result};
use crate::netlist::{Netlist, SignalId};

/// Nanoseconds per clock cycle in the waveform.
pub const PERIOD_NS: u64 = 10;

/// What the waveform (VCD or FST) holds.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct WaveOptions {
    /// Keep only variables matching this pattern: comma-separated globs (`*` any run of
    /// characters, `?` one) over dotted names below the top scope, e.g. `exp2.*,cos,*.y`. A
    /// glob naming a scope keeps everything in it (`exp2` keeps the whole instance). `None`
    /// keeps every variable.
    pub signals: Option<String>,
}

/// A scope of the waveform: its variables (name, signal) and sub-scopes, in insertion order.
#[derive(Default)]
pub(super) struct Scope {
    pub(super) vars: Vec<(String, SignalId)>,
    pub(super) children: Vec<(String, Scope)>,
}

impl Scope {
    /// The scope tree of `netlist` (below the top scope, whose name is the pipeline's), keeping
    /// the variables `options` selects; `name` (the output file) labels the error of a pattern
    /// that selects nothing.
    pub(super) fn of(netlist: &Netlist, name: &str, options: &WaveOptions) -> Result<Scope> {
        let mut root = Scope::default();
        root.vars.push(("in_valid".into(), netlist.in_valid));
        root.vars
            .extend(netlist.inputs.iter().map(|p| (p.name.clone(), p.signal)));
        root.vars
            .extend(netlist.outputs.iter().map(|p| (p.name.clone(), p.signal)));
        root.vars.push(("out_valid".into(), netlist.out_valid));
        for alias in &netlist.aliases {
            let path: Vec<&str> = alias.name.split('.').collect();
            let (var, scope) = path.split_last().expect("non-empty name");
            root.child(scope).vars.push((var.to_string(), alias.signal));
        }
        for node in &netlist.nodes {
            let path: Vec<&str> = node.name.split('.').collect();
            let scope = root.child(&path);
            for (port, &signal) in node.input_ports.iter().zip(&node.inputs) {
                scope.vars.push((port.clone(), signal));
            }
            scope
                .vars
                .push((node.kind.output_port().to_string(), node.output));
        }
        if let Some(pattern) = &options.signals {
            let globs: Vec<&str> = pattern
                .split(',')
                .map(str::trim)
                .filter(|g| !g.is_empty())
                .collect();
            root.retain("", &|path| selected(&globs, path));
            if root.vars.is_empty() && root.children.is_empty() {
                return Err(Error::new(format!(
                    "--vcd-signals `{pattern}` matches no signal of `{}` (names are dotted below the top scope, e.g. `exp2.mul.y`, `cos`, `exp2.*`)",
                    netlist.name
                ))
                .in_file(name.to_string()));
            }
        }
        Ok(root)
    }

    fn child(&mut self, path: &[&str]) -> &mut Scope {
        let Some((first, rest)) = path.split_first() else {
            return self;
        };
        let index = match self.children.iter().position(|(n, _)| n == first) {
            Some(i) => i,
            None => {
                self.children.push((first.to_string(), Scope::default()));
                self.children.len() - 1
            }
        };
        self.children[index].1.child(rest)
    }

    /// Drops the variables whose dotted path (below the top) `keep` rejects, and the scopes
    /// left empty.
    fn retain(&mut self, prefix: &str, keep: &dyn Fn(&str) -> bool) {
        self.vars
            .retain(|(name, _)| keep(&format!("{prefix}{name}")));
        for (name, child) in &mut self.children {
            child.retain(&format!("{prefix}{name}."), keep);
        }
        self.children
            .retain(|(_, c)| !c.vars.is_empty() || !c.children.is_empty());
    }

    /// Marks in `out` (indexed by signal) every signal the tree holds.
    pub(super) fn signals(&self, out: &mut Vec<bool>) {
        for &(_, s) in &self.vars {
            out[s as usize] = true;
        }
        for (_, c) in &self.children {
            c.signals(out);
        }
    }
}

/// Whether `text` matches the glob `pattern` (`*` any run, `?` one character).
fn glob(pattern: &[u8], text: &[u8]) -> bool {
    let (mut p, mut t) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while t < text.len() {
        if p < pattern.len() && (pattern[p] == b'?' || pattern[p] == text[t]) {
            p += 1;
            t += 1;
        } else if p < pattern.len() && pattern[p] == b'*' {
            star = Some((p, t));
            p += 1;
        } else if let Some((sp, st)) = star {
            p = sp + 1;
            t = st + 1;
            star = Some((sp, st + 1));
        } else {
            return false;
        }
    }
    pattern[p..].iter().all(|&c| c == b'*')
}

/// Whether a variable's dotted path, or a scope above it, matches one of the globs.
fn selected(globs: &[&str], path: &str) -> bool {
    let mut prefixes = path
        .match_indices('.')
        .map(|(i, _)| &path[..i])
        .chain([path]);
    prefixes.any(|p| globs.iter().any(|g| glob(g.as_bytes(), p.as_bytes())))
}

/// `BITS[b]` is the byte `b` written as 8 binary digits, most significant first.
pub(super) const BITS: [[u8; 8]; 256] = {
    let mut table = [[0u8; 8]; 256];
    let mut b = 0;
    while b < 256 {
        let mut i = 0;
        while i < 8 {
            table[b][i] = b'0' + ((b >> (7 - i)) & 1) as u8;
            i += 1;
        }
        b += 1;
    }
    table
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs_and_scopes_select_variables() {
        assert!(glob(b"exp2.*", b"exp2.mul.y"));
        assert!(glob(b"*.y", b"exp2.mul.y"));
        assert!(glob(b"r?_n", b"r1_n"));
        assert!(!glob(b"r?_n", b"r12_n"));
        assert!(glob(b"*", b""));
        assert!(!glob(b"cos", b"cosine"));
        assert!(
            selected(&["exp2"], "exp2.mul.a"),
            "a scope keeps its contents"
        );
        assert!(selected(&["exp2.mul"], "exp2.mul.a"));
        assert!(!selected(&["exp2.mul"], "exp2.mul_a.y"));
        assert!(selected(&["x", "cos"], "cos"));
        assert!(!selected(&["d"], "dd.y"));
    }
}
