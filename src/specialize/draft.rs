//! A netlist being rewritten: nodes over sources that can be redirected, removed and added, and
//! its RON text, which elaborates back into a netlist like any pipeline file.

use crate::component::{Const, Kind};
use crate::format::Format;
use crate::netlist::{Driver, Netlist, Port, SignalId};
use crate::reference::{Function, Reference};
use std::collections::HashSet;
use std::fmt::Write;

/// Where a node input, an output port or `out_valid` reads from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Src {
    /// The `in_valid` input.
    InValid,
    /// Input port `i`.
    Input(usize),
    /// The output of node `i`.
    Node(usize),
}

/// A component of a draft.
#[derive(Clone, Debug, PartialEq)]
pub struct DraftNode {
    /// Its name, an identifier (the netlist's hierarchical dots become `_`).
    pub name: String,
    /// Kind, parameters and formats.
    pub kind: Kind,
    /// Its inputs, in the kind's port order.
    pub inputs: Vec<Src>,
}

/// A pipeline as a graph that passes rewrite; [`Draft::ron`] writes it as a pipeline file.
#[derive(Clone, Debug)]
pub struct Draft {
    /// Pipeline name.
    pub name: String,
    /// What it is.
    pub doc: String,
    /// Input ports (their `signal` fields are not used).
    pub inputs: Vec<Port>,
    /// Output ports and what drives each.
    pub outputs: Vec<(Port, Src)>,
    /// What drives `out_valid`.
    pub out_valid: Src,
    /// The components, in the order they are written.
    pub nodes: Vec<DraftNode>,
    /// The exact function the pipeline approximates.
    pub reference: Option<Reference>,
}

impl Draft {
    /// The draft of an elaborated netlist: its flattened components, instance names joined by `_`.
    pub fn of(net: &Netlist) -> Draft {
        let src = |s: SignalId| match net.signals[s as usize].driver {
            Driver::InValid => Src::InValid,
            Driver::Input(i) => Src::Input(i),
            Driver::Node(n) => Src::Node(n),
        };
        let mut taken: HashSet<String> = net.inputs.iter().map(|p| p.name.clone()).collect();
        let nodes = net
            .nodes
            .iter()
            .map(|n| DraftNode {
                name: unique(&mut taken, &n.name.replace('.', "_")),
                kind: n.kind.clone(),
                inputs: n.inputs.iter().map(|&s| src(s)).collect(),
            })
            .collect();
        Draft {
            name: net.name.clone(),
            doc: net.doc.clone(),
            inputs: net.inputs.clone(),
            outputs: net
                .outputs
                .iter()
                .map(|p| (p.clone(), src(p.signal)))
                .collect(),
            out_valid: src(net.out_valid),
            nodes,
            reference: net.reference.clone(),
        }
    }

    /// A name not yet used by a port or component, `base` itself if it is free.
    pub fn fresh_name(&self, base: &str) -> String {
        let mut taken: HashSet<String> = self.inputs.iter().map(|p| p.name.clone()).collect();
        taken.extend(self.nodes.iter().map(|n| n.name.clone()));
        unique(&mut taken, base)
    }

    /// Adds a component and returns the source of its output.
    pub fn add(&mut self, base: &str, kind: Kind, inputs: Vec<Src>) -> Src {
        let name = self.fresh_name(base);
        self.nodes.push(DraftNode { name, kind, inputs });
        Src::Node(self.nodes.len() - 1)
    }

    /// Adds a constant.
    pub fn add_const(&mut self, base: &str, format: Format, code: u64) -> Src {
        self.add(base, Kind::Const(Const { format, code }), Vec::new())
    }

    /// The format of what a source carries.
    pub fn format(&self, src: Src) -> Format {
        match src {
            Src::InValid => Format::BIT,
            Src::Input(i) => self.inputs[i].format,
            Src::Node(n) => self.nodes[n].kind.format(),
        }
    }

    /// The code a source always carries, when it is a constant.
    pub fn constant(&self, src: Src) -> Option<u64> {
        match src {
            Src::Node(n) => match &self.nodes[n].kind {
                Kind::Const(c) => Some(c.code),
                _ => None,
            },
            _ => None,
        }
    }

    /// Makes every reader of node `node` read `by` instead.
    pub fn redirect(&mut self, node: usize, by: Src) {
        let from = Src::Node(node);
        let swap = |s: &mut Src| {
            if *s == from {
                *s = by;
            }
        };
        for n in &mut self.nodes {
            n.inputs.iter_mut().for_each(swap);
        }
        self.outputs.iter_mut().for_each(|(_, s)| swap(s));
        swap(&mut self.out_valid);
    }

    /// Removes every component no output and no `out_valid` depends on; returns their names.
    pub fn remove_dead(&mut self) -> Vec<String> {
        let mut live = vec![false; self.nodes.len()];
        let mut stack: Vec<usize> = self
            .outputs
            .iter()
            .map(|(_, s)| *s)
            .chain([self.out_valid])
            .filter_map(|s| match s {
                Src::Node(n) => Some(n),
                _ => None,
            })
            .collect();
        while let Some(n) = stack.pop() {
            if std::mem::replace(&mut live[n], true) {
                continue;
            }
            for s in &self.nodes[n].inputs {
                if let Src::Node(m) = *s {
                    stack.push(m);
                }
            }
        }
        let mut index = vec![usize::MAX; self.nodes.len()];
        let mut kept = Vec::new();
        let mut removed = Vec::new();
        for (i, node) in std::mem::take(&mut self.nodes).into_iter().enumerate() {
            if live[i] {
                index[i] = kept.len();
                kept.push(node);
            } else {
                removed.push(node.name);
            }
        }
        let map = |s: &mut Src| {
            if let Src::Node(n) = s {
                *n = index[*n];
            }
        };
        for n in &mut kept {
            n.inputs.iter_mut().for_each(map);
        }
        self.outputs.iter_mut().for_each(|(_, s)| map(s));
        map(&mut self.out_valid);
        self.nodes = kept;
        removed
    }

    /// The RON text of a source reference.
    fn reference_of(&self, src: Src) -> String {
        match src {
            Src::InValid => "in_valid".to_string(),
            Src::Input(i) => self.inputs[i].name.clone(),
            Src::Node(n) => self.nodes[n].name.clone(),
        }
    }

    /// The pipeline file: `comments` first (each line as a `//` comment), then the pipeline,
    /// flattened (no instances). Codes are written as their exact decimal values.
    pub fn ron(&self, comments: &[String]) -> String {
        let mut out = String::new();
        for c in comments {
            for line in c.lines() {
                let _ = if line.is_empty() {
                    writeln!(out, "//")
                } else {
                    writeln!(out, "// {line}")
                };
            }
        }
        let q = |s: &str| format!("{s:?}");
        let _ = writeln!(out, "Pipeline(");
        let _ = writeln!(out, "    name: {},", q(&self.name));
        let _ = writeln!(out, "    doc: {},", q(&self.doc));
        let _ = writeln!(out, "    inputs: [");
        for p in &self.inputs {
            let _ = writeln!(
                out,
                "        (name: {}, format: \"{}\", min: {:?}, max: {:?}{}{}),",
                q(&p.name),
                p.format,
                p.min,
                p.max,
                if p.saturate { ", saturate: true" } else { "" },
                doc_field(&p.doc)
            );
        }
        let _ = writeln!(out, "    ],");
        let _ = writeln!(out, "    outputs: [");
        for (p, s) in &self.outputs {
            let _ = writeln!(
                out,
                "        (name: {}, format: \"{}\", from: {}, min: {:?}, max: {:?}{}),",
                q(&p.name),
                p.format,
                q(&self.reference_of(*s)),
                p.min,
                p.max,
                doc_field(&p.doc)
            );
        }
        let _ = writeln!(out, "    ],");
        let _ = writeln!(
            out,
            "    out_valid: {},",
            q(&self.reference_of(self.out_valid))
        );
        if let Some(r) = &self.reference {
            let _ = writeln!(out, "    reference: {},", self.reference_text(r));
        }
        let _ = writeln!(out, "    components: [");
        for n in &self.nodes {
            let _ = writeln!(out, "        {},", self.component_text(n));
        }
        let _ = writeln!(out, "    ],");
        let _ = writeln!(out, ")");
        out
    }

    fn reference_text(&self, r: &Reference) -> String {
        let port = |i: usize| format!("{:?}", self.inputs[i].name);
        let out = format!("{:?}", self.outputs[r.out].0.name);
        let mut targets = String::new();
        if let Some(v) = r.targets.max_rel_highlight {
            let _ = write!(targets, ", max_rel_highlight: {v:?}");
        }
        if let Some(v) = r.targets.max_rel_visible {
            let _ = write!(targets, ", max_rel_visible: {v:?}");
        }
        match r.function {
            Function::CosPow => format!(
                "CosPow(cos: {}, n: {}, out: {out}{targets})",
                port(r.args[0]),
                port(r.args[1])
            ),
            Function::Exp2 => format!("Exp2(x: {}, out: {out}{targets})", port(r.args[0])),
            Function::Shade(model) => format!(
                "Shade(model: {model:?}{})",
                r.max_levels
                    .map(|v| format!(", max_levels: {v:?}"))
                    .unwrap_or_default()
            ),
        }
    }

    fn component_text(&self, n: &DraftNode) -> String {
        let s = |i: usize| format!("{:?}", self.reference_of(n.inputs[i]));
        let list = |from: usize| {
            let items: Vec<String> = (from..n.inputs.len()).map(s).collect();
            format!("[{}]", items.join(", "))
        };
        let name = format!("{:?}", n.name);
        match &n.kind {
            Kind::Const(c) => format!(
                "Const(name: {name}, format: \"{}\", value: {})",
                c.format,
                c.format.decimal_of(c.code)
            ),
            Kind::Rom(r) => {
                let mut values = String::new();
                for (i, &w) in r.words.iter().enumerate() {
                    if i % 8 == 0 {
                        values.push_str("\n            ");
                    } else {
                        values.push(' ');
                    }
                    let _ = write!(values, "{},", r.format.decimal_of(w));
                }
                format!(
                    "Rom(name: {name}, addr: {}, format: \"{}\", contents: Values([{values}\n        ]))",
                    s(0),
                    r.format
                )
            }
            Kind::Cmp(c) => format!("Cmp(name: {name}, op: {:?}, a: {}, b: {})", c.op, s(0), s(1)),
            Kind::Mux(_) => format!("Mux(name: {name}, sel: {}, inputs: {})", s(0), list(1)),
            Kind::Mul(m) => format!(
                "Mul(name: {name}, a: {}, b: {}, format: \"{}\", round: {:?}, overflow: {:?})",
                s(0),
                s(1),
                m.out,
                m.round,
                m.overflow
            ),
            Kind::Add(a) => format!(
                "Add(name: {name}, op: {:?}, a: {}, b: {}, format: \"{}\", round: {:?}, overflow: {:?})",
                a.op,
                s(0),
                s(1),
                a.out,
                a.round,
                a.overflow
            ),
            Kind::Reg(r) => format!(
                "Reg(name: {name}, d: {}{}, reset: {}, format: \"{}\")",
                s(0),
                if r.has_enable {
                    format!(", en: {}", s(1))
                } else {
                    String::new()
                },
                r.format.decimal_of(r.reset),
                r.format
            ),
            Kind::Shift(sh) => format!(
                "Shift(name: {name}, a: {}, dir: {:?}, {}, format: \"{}\", round: {:?}, overflow: {:?})",
                s(0),
                sh.dir,
                match sh.by {
                    Some(by) => format!("by: {by}"),
                    None => format!("amount: {}", s(1)),
                },
                sh.out,
                sh.round,
                sh.overflow
            ),
            Kind::Slice(c) => format!(
                "Slice(name: {name}, a: {}, hi: {}, lo: {}, format: \"{}\")",
                s(0),
                c.lo + c.format.width - 1,
                c.lo,
                c.format
            ),
            Kind::Concat(c) => format!(
                "Concat(name: {name}, parts: {}, format: \"{}\")",
                list(0),
                c.format
            ),
            Kind::Sat(c) => {
                let bound = |field: &str, int: i128, default: i128| {
                    if int == default {
                        String::new()
                    } else {
                        format!(", {field}: {}", c.out.decimal_of(c.out.code_of(int)))
                    }
                };
                format!(
                    "Sat(name: {name}, a: {}, format: \"{}\", round: {:?}{}{})",
                    s(0),
                    c.out,
                    c.round,
                    bound("min", c.min, c.out.min_int()),
                    bound("max", c.max, c.out.max_int())
                )
            }
            Kind::Priority(_) => format!("Priority(name: {name}, inputs: {})", list(0)),
        }
    }
}

fn doc_field(doc: &str) -> String {
    if doc.is_empty() {
        String::new()
    } else {
        format!(", doc: {doc:?}")
    }
}

/// `base`, or `base_2`, `base_3`, … whichever is free first; recorded as taken.
fn unique(taken: &mut HashSet<String>, base: &str) -> String {
    let mut name = base.to_string();
    let mut k = 2;
    while !taken.insert(name.clone()) {
        name = format!("{base}_{k}");
        k += 1;
    }
    name
}
