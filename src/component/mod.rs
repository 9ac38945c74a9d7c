//! Register-transfer components. Each kind has its own file holding three things: its
//! description as written in RON (`…Desc`), its elaboration (checking the formats that reach its
//! inputs and fixing its output format), and its semantics (`eval`), which every backend follows.
//!
//! Every primitive component has exactly one output port; its inputs are named ports.

pub mod add;
pub mod compare;
pub mod concat;
pub mod const_value;
pub mod constant;
pub mod mul;
pub mod mux;
pub mod priority;
pub mod reg;
pub mod rom;
pub mod saturate;
pub mod shift;
pub mod slice;

use crate::format::{Fit, Format};
use serde::Deserialize;
use std::path::Path;

pub use add::{Add, AddDesc, AddOp};
pub use compare::{CmpOp, Compare, CompareDesc};
pub use concat::{Concat, ConcatDesc};
pub use constant::{Const, ConstDesc};
pub use mul::{Mul, MulDesc};
pub use mux::{Mux, MuxDesc};
pub use priority::{Priority, PriorityDesc};
pub use reg::{Reg, RegDesc};
pub use rom::{Rom, RomDesc};
pub use saturate::{Saturate, SaturateDesc};
pub use shift::{Shift, ShiftDesc};
pub use slice::{Slice, SliceDesc};

/// Largest number of inputs a multiplexer, concatenation or priority encoder may have.
pub const MAX_FAN_IN: usize = 4096;

/// A component as written in a pipeline file: `Kind(name: "…", …)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename = "Component")]
pub enum ComponentDesc {
    /// A constant value.
    Const(ConstDesc),
    /// A read-only memory.
    Rom(RomDesc),
    /// A comparator.
    Cmp(CompareDesc),
    /// A multiplexer.
    Mux(MuxDesc),
    /// A multiplier.
    Mul(MulDesc),
    /// An adder or subtractor.
    Add(AddDesc),
    /// A D flip-flop register with enable.
    Reg(RegDesc),
    /// A shifter by a constant or a variable amount.
    Shift(ShiftDesc),
    /// A bit slice.
    Slice(SliceDesc),
    /// A concatenation of bit fields.
    Concat(ConcatDesc),
    /// A saturating format conversion and clamp.
    Sat(SaturateDesc),
    /// A priority encoder.
    Priority(PriorityDesc),
    /// An instance of another pipeline file.
    Instance(InstanceDesc),
}

/// An instance of another pipeline, flattened into this one at elaboration.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceDesc {
    /// Instance name; its components appear as `<name>.<component>`.
    pub name: String,
    /// The pipeline: a path relative to this file, or the name of a built-in pipeline.
    pub pipeline: String,
    /// The instance's inputs (and `in_valid`), each bound to a signal of this pipeline.
    pub inputs: Bindings,
    /// The instance's slot in cycles: its outputs and `out_valid` are delayed by registers to
    /// exactly this latency, so that any block of this latency or less can be swapped in
    /// (`--instance`); a block that takes longer is an error.
    #[serde(default)]
    pub latency: Option<u32>,
}

/// Port-to-signal bindings of an instance, in file order, repetitions kept so that a port
/// bound twice can be reported.
#[derive(Clone, Debug, Default)]
pub struct Bindings(pub Vec<(String, String)>);

impl<'de> Deserialize<'de> for Bindings {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Bindings;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(
                    f,
                    "a map from port names to signals, e.g. {{\"x\": \"mul\"}}"
                )
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Bindings, A::Error> {
                let mut pairs = Vec::new();
                while let Some(pair) = map.next_entry::<String, String>()? {
                    pairs.push(pair);
                }
                Ok(Bindings(pairs))
            }
        }
        deserializer.deserialize_map(Visitor)
    }
}

impl ComponentDesc {
    /// The component's name.
    pub fn name(&self) -> &str {
        match self {
            ComponentDesc::Instance(i) => &i.name,
            other => other.primitive().expect("not an instance").name(),
        }
    }

    /// The description as a primitive component, `None` for an instance.
    pub fn primitive(&self) -> Option<&dyn Describe> {
        Some(match self {
            ComponentDesc::Const(d) => d,
            ComponentDesc::Rom(d) => d,
            ComponentDesc::Cmp(d) => d,
            ComponentDesc::Mux(d) => d,
            ComponentDesc::Mul(d) => d,
            ComponentDesc::Add(d) => d,
            ComponentDesc::Reg(d) => d,
            ComponentDesc::Shift(d) => d,
            ComponentDesc::Slice(d) => d,
            ComponentDesc::Concat(d) => d,
            ComponentDesc::Sat(d) => d,
            ComponentDesc::Priority(d) => d,
            ComponentDesc::Instance(_) => return None,
        })
    }
}

/// One input connection of a component: the port, the signal it reads, and where the RON has it.
#[derive(Clone, Debug)]
pub struct Source<'a> {
    /// Port name, e.g. `a` or `in3`.
    pub port: String,
    /// The signal reference as written: `comp`, `comp.port` or an input name.
    pub signal: &'a str,
    /// The RON field holding the reference.
    pub field: &'static str,
    /// The element index when the field is a list.
    pub index: Option<usize>,
}

impl<'a> Source<'a> {
    /// A source held in a plain field named like its port.
    pub fn field(field: &'static str, signal: &'a str) -> Source<'a> {
        Source {
            port: field.to_string(),
            signal,
            field,
            index: None,
        }
    }

    /// Sources held in a list field, ports named `<prefix><index>`.
    pub fn list(field: &'static str, prefix: &str, signals: &'a [String]) -> Vec<Source<'a>> {
        signals
            .iter()
            .enumerate()
            .map(|(i, s)| Source {
                port: format!("{prefix}{i}"),
                signal: s,
                field,
                index: Some(i),
            })
            .collect()
    }
}

/// What a component's elaboration found wrong, and where in its description.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// The port at fault, if one is.
    pub port: Option<String>,
    /// The RON field at fault.
    pub field: Option<&'static str>,
    /// The list element at fault.
    pub index: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl Fault {
    /// A fault in a parameter field.
    pub fn field(field: &'static str, message: impl Into<String>) -> Fault {
        Fault {
            port: None,
            field: Some(field),
            index: None,
            message: message.into(),
        }
    }

    /// A fault at an input port.
    pub fn port(source: &Source, message: impl Into<String>) -> Fault {
        Fault {
            port: Some(source.port.clone()),
            field: Some(source.field),
            index: source.index,
            message: message.into(),
        }
    }
}

/// What elaboration may need beyond the description: where relative files are.
pub struct Env<'a> {
    /// Folder of the pipeline file, for relative paths (ROM hex files).
    pub dir: Option<&'a Path>,
}

/// A component description: its connections and how it elaborates.
pub trait Describe {
    /// The component's name.
    fn name(&self) -> &str;
    /// Its input connections, in port order.
    fn sources(&self) -> Vec<Source<'_>>;
    /// Its output format when the description fixes it, before any input is known.
    fn declared_format(&self) -> Option<Format>;
    /// Checks the formats reaching its inputs (in `sources` order) and builds the component.
    fn elaborate(&self, inputs: &[Format], env: &Env) -> Result<Kind, Fault>;
}

/// The input values of one evaluation: the signal array and the component's input signals.
#[derive(Clone, Copy)]
pub struct Ins<'a> {
    values: &'a [u64],
    ids: &'a [u32],
}

impl<'a> Ins<'a> {
    /// Inputs `ids` read from `values`.
    pub fn new(values: &'a [u64], ids: &'a [u32]) -> Ins<'a> {
        Ins { values, ids }
    }

    /// The code at input `i`.
    #[inline]
    pub fn get(&self, i: usize) -> u64 {
        self.values[self.ids[i] as usize]
    }

    /// Number of inputs.
    #[inline]
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// True when there are no inputs.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}

/// An elaborated component: its kind, parameters and resolved formats.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// See [`Const`].
    Const(Const),
    /// See [`Rom`].
    Rom(Rom),
    /// See [`Compare`].
    Cmp(Compare),
    /// See [`Mux`].
    Mux(Mux),
    /// See [`Mul`].
    Mul(Mul),
    /// See [`Add`].
    Add(Add),
    /// See [`Reg`].
    Reg(Reg),
    /// See [`Shift`].
    Shift(Shift),
    /// See [`Slice`].
    Slice(Slice),
    /// See [`Concat`].
    Concat(Concat),
    /// See [`Saturate`].
    Sat(Saturate),
    /// See [`Priority`].
    Priority(Priority),
}

impl Kind {
    /// The combinational function: the output code for these inputs, and how it fitted. A
    /// register's function is its next state.
    #[inline]
    pub fn eval(&self, ins: Ins) -> (u64, Fit) {
        match self {
            Kind::Const(c) => (c.code, Fit::Exact),
            Kind::Rom(c) => c.eval(ins.get(0)),
            Kind::Cmp(c) => (c.eval(ins.get(0), ins.get(1)), Fit::Exact),
            Kind::Mux(c) => c.eval(ins),
            Kind::Mul(c) => c.eval(ins.get(0), ins.get(1)),
            Kind::Add(c) => c.eval(ins.get(0), ins.get(1)),
            Kind::Reg(c) => unreachable!("register `{c:?}` has no combinational function"),
            Kind::Shift(c) => c.eval(ins),
            Kind::Slice(c) => (c.eval(ins.get(0)), Fit::Exact),
            Kind::Concat(c) => (c.eval(ins), Fit::Exact),
            Kind::Sat(c) => c.eval(ins.get(0)),
            Kind::Priority(c) => (c.eval(ins), Fit::Exact),
        }
    }

    /// The output port's format.
    pub fn format(&self) -> Format {
        match self {
            Kind::Const(c) => c.format,
            Kind::Rom(c) => c.format,
            Kind::Cmp(_) => Format::BIT,
            Kind::Mux(c) => c.format,
            Kind::Mul(c) => c.out,
            Kind::Add(c) => c.out,
            Kind::Reg(c) => c.format,
            Kind::Shift(c) => c.out,
            Kind::Slice(c) => c.format,
            Kind::Concat(c) => c.format,
            Kind::Sat(c) => c.out,
            Kind::Priority(c) => c.format,
        }
    }

    /// The kind's name as written in RON.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::Const(_) => "Const",
            Kind::Rom(_) => "Rom",
            Kind::Cmp(_) => "Cmp",
            Kind::Mux(_) => "Mux",
            Kind::Mul(_) => "Mul",
            Kind::Add(_) => "Add",
            Kind::Reg(_) => "Reg",
            Kind::Shift(_) => "Shift",
            Kind::Slice(_) => "Slice",
            Kind::Concat(_) => "Concat",
            Kind::Sat(_) => "Sat",
            Kind::Priority(_) => "Priority",
        }
    }

    /// The output port's name.
    pub fn output_port(&self) -> &'static str {
        match self {
            Kind::Reg(_) => "q",
            _ => "y",
        }
    }

    /// True for state elements, which break combinational paths.
    pub fn is_register(&self) -> bool {
        matches!(self, Kind::Reg(_))
    }
}

/// Checks that a port's format is exactly `want`.
pub fn expect_format(source: &Source, got: Format, want: Format) -> Result<(), Fault> {
    if got == want {
        Ok(())
    } else {
        Err(Fault::port(
            source,
            format!(
                "format mismatch: `{}` is {got}, the port needs {want}",
                source.signal
            ),
        ))
    }
}

/// Checks that a port carries a one-bit flag.
pub fn expect_bit(source: &Source, got: Format) -> Result<(), Fault> {
    if got.width == 1 && !got.signed && got.frac == 0 {
        Ok(())
    } else {
        Err(Fault::port(
            source,
            format!(
                "width mismatch: `{}` is {got}, the port needs a 1-bit flag (u1.0)",
                source.signal
            ),
        ))
    }
}

/// Checks that a port carries an unsigned integer (a select, address or shift amount).
pub fn expect_uint(source: &Source, got: Format) -> Result<(), Fault> {
    if !got.signed && got.frac == 0 {
        Ok(())
    } else {
        Err(Fault::port(
            source,
            format!(
                "format mismatch: `{}` is {got}, the port needs an unsigned integer (u<n>.0)",
                source.signal
            ),
        ))
    }
}

/// Checks that an exact intermediate result of `bits` bits fits the 128-bit arithmetic.
pub fn expect_intermediate(bits: i64, what: &str) -> Result<(), Fault> {
    if bits <= 126 {
        Ok(())
    } else {
        Err(Fault::field(
            "format",
            format!("the exact {what} needs {bits} bits; glint's arithmetic holds at most 126"),
        ))
    }
}

#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    /// Elaborates a description against input formats (panics on a fault).
    pub fn build(desc: &dyn Describe, inputs: &[&str]) -> Kind {
        try_build(desc, inputs).unwrap()
    }

    /// Elaborates a description against input formats.
    pub fn try_build(desc: &dyn Describe, inputs: &[&str]) -> Result<Kind, Fault> {
        let formats: Vec<Format> = inputs.iter().map(|f| f.parse().unwrap()).collect();
        desc.elaborate(&formats, &Env { dir: None })
    }

    /// Evaluates a component on raw input codes.
    pub fn eval(kind: &Kind, codes: &[u64]) -> (u64, Fit) {
        let ids: Vec<u32> = (0..codes.len() as u32).collect();
        kind.eval(Ins::new(codes, &ids))
    }

    /// A format from its text.
    pub fn fmt(text: &str) -> Format {
        text.parse().unwrap()
    }
}
