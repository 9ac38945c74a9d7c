//! `glint specialize`: a netlist-to-netlist pass that writes the pipeline a set of inputs needs.
//! Input ports bound to constants become constants; constant folding (through each kind's own
//! `eval`), dead logic removal, multipliers by a constant as shifts and adds (canonical signed
//! digits); the remaining ports' ranges narrow the kernel's interval analysis, so ROM entries
//! never addressed go (re-based by a subtractor where the first used entry is not 0), selects
//! that cannot be reached go, and registers lose the bits they never use. The result is a
//! pipeline file like any other, valid for the input ranges it declares on its ports.
//!
//! [`Constraints`] are what a caller knows about the inputs; [`scene::constraints`] derives them
//! from a scene's pixel stream (`glint specialize --scene`).

pub mod csd;
pub mod draft;
pub(crate) mod passes;
pub mod scene;
pub mod verify;

use crate::error::{Error, Result};
use crate::netlist::{self, Netlist, PipelineSource};
use draft::{Draft, Src};
use serde::Serialize;

/// Loads `spec` for specialising, with its power gates tied open: every `live_*` flag of every
/// file of the hierarchy becomes the constant 1. A gated pipeline's outputs equal the ungated
/// one's on every input (tests/gating.rs), but a held register keeps values of other rows, which
/// the range analysis would have to allow for; tied open, the folding removes the gates.
pub fn load_general(spec: &str) -> Result<Netlist> {
    netlist::load_swapped_edited(spec, &[], &mut tie_gates_open)
}

/// Ties every `live_*` component of `desc` to the constant 1 (see [`load_general`]).
pub fn tie_gates_open(_: &str, desc: &mut netlist::describe::PipelineDesc) {
    let options = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
    for c in &mut desc.components {
        if c.name().starts_with("live_") {
            let text = format!(
                "Const(name: \"{}\", format: \"u1.0\", value: 1.0)",
                c.name()
            );
            *c = options
                .from_str::<crate::component::ComponentDesc>(&text)
                .expect("a one-bit constant parses");
        }
    }
}

/// What is known of one input port.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Bound {
    /// The port always holds this value.
    Const(f64),
    /// The port holds values in `min..=max`.
    Range(f64, f64),
}

/// What is known of the inputs: per port, a constant or a range. Ports not named keep their
/// declared range.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Constraints {
    /// `(port, bound)`, in the order given.
    pub ports: Vec<(String, Bound)>,
    /// Where they come from (a scene), said in the written file's comments.
    pub origin: Option<String>,
}

impl Constraints {
    /// Port `port` is always `value`.
    pub fn constant(mut self, port: &str, value: f64) -> Constraints {
        self.ports.push((port.to_string(), Bound::Const(value)));
        self
    }

    /// Port `port` holds values in `min..=max`.
    pub fn range(mut self, port: &str, min: f64, max: f64) -> Constraints {
        self.ports.push((port.to_string(), Bound::Range(min, max)));
        self
    }
}

/// What the pass did, in the words the written file's comments use.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Notes {
    /// Input ports bound to constants: `port = value (code)`.
    pub constants: Vec<String>,
    /// Input ports narrowed: `port in [min, max]`.
    pub ranges: Vec<String>,
    /// Components replaced by the constant they always hold.
    pub folded: Vec<String>,
    /// Components removed because no output depends on them.
    pub removed: Vec<String>,
    /// Multipliers by a constant rewritten as shifts and adds.
    pub multipliers: Vec<String>,
    /// ROMs cut to the entries the ranges address.
    pub roms: Vec<String>,
    /// Priority encoders and multiplexers cut to the inputs that can be selected.
    pub selects: Vec<String>,
    /// Registers narrowed to the bits their values use.
    pub narrowed: Vec<String>,
}

/// A specialised pipeline: its file text, its elaborated netlist, and what was done.
#[derive(Clone, Debug)]
pub struct Specialized {
    /// The pipeline file.
    pub ron: String,
    /// The pipeline, elaborated from [`Specialized::ron`].
    pub netlist: Netlist,
    /// What was folded and pruned.
    pub notes: Notes,
}

/// Passes over the netlist before the rewrite must have settled.
const MAX_PASSES: usize = 32;

/// Specialises `net` to `constraints`. Errors: a port that does not exist, is named twice, or a
/// bound outside the port's declared range or its format.
pub fn specialize(net: &Netlist, constraints: &Constraints) -> Result<Specialized> {
    let file = format!("{} (specialised)", net.file);
    let mut draft = Draft::of(net);
    draft.name = format!("{}_specialized", net.name);
    let mut notes = Notes::default();
    let mut seen = std::collections::HashSet::new();
    for (port, bound) in &constraints.ports {
        let i = net
            .inputs
            .iter()
            .position(|p| &p.name == port)
            .ok_or_else(|| {
                let names: Vec<&str> = net.inputs.iter().map(|p| p.name.as_str()).collect();
                Error::new(format!(
                    "no input port `{port}` (the ports are {})",
                    names.join(", ")
                ))
                .in_file(net.file.clone())
            })?;
        if !seen.insert(port.clone()) {
            return Err(
                Error::new(format!("input port `{port}` is constrained twice"))
                    .in_file(net.file.clone()),
            );
        }
        let p = &net.inputs[i];
        let (min, max) = match *bound {
            Bound::Const(v) => (v, v),
            Bound::Range(lo, hi) => (lo, hi),
        };
        if min.is_nan() || max.is_nan() || min > max || min < p.min || max > p.max {
            return Err(Error::new(format!(
                "input port `{port}`: [{min}, {max}] is not a range inside the port's declared [{}, {}]",
                p.min, p.max
            ))
            .in_file(net.file.clone()));
        }
        draft.inputs[i].min = min;
        draft.inputs[i].max = max;
        match *bound {
            Bound::Const(v) => {
                let code = p
                    .format
                    .code_of_real(v, false)
                    .map_err(|e| Error::new(format!("input port `{port}`: {v} {e}")))?;
                let k = draft.add_const(&format!("{port}_value"), p.format, code);
                for n in &mut draft.nodes {
                    for s in &mut n.inputs {
                        if *s == Src::Input(i) {
                            *s = k;
                        }
                    }
                }
                for (_, s) in &mut draft.outputs {
                    if *s == Src::Input(i) {
                        *s = k;
                    }
                }
                notes.constants.push(format!(
                    "{port} = {} (code {code}, {})",
                    p.format.decimal_of(code),
                    p.format
                ));
            }
            Bound::Range(..) => notes.ranges.push(format!("{port} in [{min}, {max}]")),
        }
    }
    notes.removed.extend(draft.remove_dead());
    let mut current = elaborate(&draft, &file)?;
    let mut text = draft.ron(&[]);
    for final_pass in [false, true] {
        for _ in 0..MAX_PASSES {
            let mut next = Draft::of(&current);
            passes::run(&current, &mut next, final_pass, &mut notes);
            let next_text = next.ron(&[]);
            if next_text == text {
                break;
            }
            current = elaborate(&next, &file)?;
            text = next_text;
            if final_pass {
                break;
            }
        }
    }
    let draft = Draft::of(&current);
    let ron = draft.ron(&comments(net, constraints, &notes));
    let netlist = netlist::load_source(&ron, &PipelineSource::Text(file))?;
    Ok(Specialized {
        ron,
        netlist,
        notes,
    })
}

/// Elaborates a draft through its RON text, as the written file will be.
fn elaborate(draft: &Draft, file: &str) -> Result<Netlist> {
    netlist::load_source(&draft.ron(&[]), &PipelineSource::Text(file.to_string())).map_err(|e| {
        Error::new(format!(
            "internal error: the specialised pipeline does not elaborate: {e}"
        ))
    })
}

/// The file's leading comments: where it comes from, what it is valid for, what was done.
fn comments(net: &Netlist, constraints: &Constraints, notes: &Notes) -> Vec<String> {
    let mut c = vec![format!(
        "{} specialised by `glint specialize` from {}.",
        net.name, net.file
    )];
    c.push(
        "Valid only for inputs inside the ranges its ports declare (min/max); there it gives the \
         same output codes as the general pipeline."
            .to_string(),
    );
    if let Some(origin) = &constraints.origin {
        c.push(format!("Constraints from {origin}."));
    }
    let mut section = |title: &str, items: &[String]| {
        if !items.is_empty() {
            c.push(String::new());
            c.push(format!("{title}:"));
            c.extend(items.iter().map(|i| format!("  - {i}")));
        }
    };
    section(
        "Inputs bound to constants (their ports stay, unread)",
        &notes.constants,
    );
    section("Input ranges", &notes.ranges);
    section("Folded to constants", &notes.folded);
    section(
        "Multipliers by a constant, as shifts and adds",
        &notes.multipliers,
    );
    section("ROMs cut to the entries addressed", &notes.roms);
    section("Selects cut to the inputs reachable", &notes.selects);
    section("Registers narrowed to the bits used", &notes.narrowed);
    section("Removed (nothing depends on them)", &notes.removed);
    c.push(String::new());
    c
}
