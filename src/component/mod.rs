//! Register-transfer components. Each kind has its own file, named after it, holding its
//! description as written in RON (`…Desc`, [`Describe`]: its elaboration, checking the formats
//! that reach its inputs and fixing its output format) and what the elaborated kind knows about
//! itself ([`Component`]: its semantics, which every backend follows, its misfits, range
//! transfer, cost, report summary and Verilog). Kinds are registered once, in `primitives!`;
//! `docs/adding-a-component.md` walks through adding one.
//!
//! Every primitive component has exactly one output port; its inputs are named ports.

pub mod add;
pub mod cmp;
pub mod concat;
pub mod r#const;
pub mod mul;
pub mod mux;
pub mod priority;
pub mod reg;
pub mod rom;
pub mod sat;
pub mod shift;
pub mod slice;

use crate::cost::{Cost, Operand};
use crate::format::{FitOutcome, Format, Overflow};
use crate::hdl::Writer;
use crate::range::Interval;
use serde::Deserialize;
use std::path::Path;

pub use add::{Add, AddDesc, AddOp};
pub use cmp::{Cmp, CmpDesc, CmpOp};
pub use concat::{Concat, ConcatDesc};
pub use mul::{Mul, MulDesc};
pub use mux::{Mux, MuxDesc};
pub use priority::{Priority, PriorityDesc};
pub use r#const::{Const, ConstDesc};
pub use reg::{Reg, RegDesc};
pub use rom::{Rom, RomDesc};
pub use sat::{Sat, SatDesc};
pub use shift::{Shift, ShiftDesc};
pub use slice::{Slice, SliceDesc};

/// Largest number of inputs a multiplexer, concatenation or priority encoder may have.
pub const MAX_FAN_IN: usize = 4096;

/// The one registration of every primitive kind: `Kind(Desc) "doc"`, in RON's order. It
/// declares [`ComponentDesc`] (the RON enum) and [`Primitive`] (the elaborated one); every
/// match over kinds is generated here or is exhaustive, so a kind added to this list but
/// missing a method of [`Describe`] or [`Component`] does not compile.
macro_rules! primitives {
    ($($kind:ident($desc:ident) $doc:literal,)*) => {
        /// A component as written in a pipeline file: `Kind(name: "…", …)`.
        #[derive(Clone, Debug, Deserialize)]
        #[serde(rename = "Component")]
        pub enum ComponentDesc {
            $(#[doc = $doc] $kind($desc),)*
            /// An instance of another pipeline file.
            Instance(InstanceDesc),
        }

        impl ComponentDesc {
            /// The description as a primitive component, `None` for an instance.
            pub fn primitive(&self) -> Option<&dyn Describe> {
                match self {
                    $(ComponentDesc::$kind(d) => Some(d),)*
                    ComponentDesc::Instance(_) => None,
                }
            }

            /// The description as a primitive component to edit, `None` for an instance.
            pub fn primitive_mut(&mut self) -> Option<&mut dyn Describe> {
                match self {
                    $(ComponentDesc::$kind(d) => Some(d),)*
                    ComponentDesc::Instance(_) => None,
                }
            }
        }

        /// An elaborated primitive component: its kind, parameters and resolved formats.
        #[derive(Clone, Debug, PartialEq)]
        pub enum Primitive {
            $(#[doc = concat!("See [`", stringify!($kind), "`].")] $kind($kind),)*
        }

        impl Primitive {
            /// What the kind knows about itself.
            pub fn component(&self) -> &dyn Component {
                match self {
                    $(Primitive::$kind(c) => c,)*
                }
            }

            /// The combinational function: the output code for these inputs, and how it
            /// fitted. A register's function is its next state.
            #[inline]
            pub fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
                match self {
                    $(Primitive::$kind(c) => Component::eval(c, ins),)*
                }
            }

            /// The kind's name as written in RON.
            pub fn name(&self) -> &'static str {
                match self {
                    $(Primitive::$kind(_) => stringify!($kind),)*
                }
            }
        }
    };
}

primitives! {
    Const(ConstDesc) "A constant value.",
    Rom(RomDesc) "A read-only memory.",
    Cmp(CmpDesc) "A comparator.",
    Mux(MuxDesc) "A multiplexer.",
    Mul(MulDesc) "A multiplier.",
    Add(AddDesc) "An adder or subtractor.",
    Reg(RegDesc) "A D flip-flop register with enable.",
    Shift(ShiftDesc) "A shifter by a constant or a variable amount.",
    Slice(SliceDesc) "A bit slice.",
    Concat(ConcatDesc) "A concatenation of bit fields.",
    Sat(SatDesc) "A saturating format conversion and clamp.",
    Priority(PriorityDesc) "A priority encoder.",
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
        match (self, self.primitive()) {
            (_, Some(p)) => p.name(),
            (ComponentDesc::Instance(i), None) => &i.name,
            (_, None) => unreachable!("only an instance is not a primitive"),
        }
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
    fn elaborate(&self, inputs: &[Format], env: &Env) -> Result<Primitive, Fault>;
    /// The declared format that sets a width and rounds to it, which the width search may
    /// narrow or widen (`None`: nothing to adjust).
    fn adjustable_format(&mut self) -> Option<&mut Format>;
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

impl Primitive {
    /// The output port's format.
    pub fn format(&self) -> Format {
        self.component().format()
    }

    /// The output port's name.
    pub fn output_port(&self) -> &'static str {
        self.component().output_port()
    }

    /// True for state elements, which break combinational paths.
    pub fn is_register(&self) -> bool {
        matches!(self, Primitive::Reg(_))
    }
}

/// Which count a component's misfits go to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Misfit {
    /// Clamped to the output's range.
    Saturated,
    /// High bits dropped.
    Wrapped,
    /// A select or address past the last entry.
    Unmapped,
}

impl Misfit {
    /// The misfit an output overflow mode gives.
    pub fn of(overflow: Overflow) -> Misfit {
        match overflow {
            Overflow::Saturate => Misfit::Saturated,
            Overflow::Wrap => Misfit::Wrapped,
        }
    }
}

/// What an elaborated component kind knows about itself, beyond its description
/// ([`Describe`]): every backend, analysis and report reads a kind through this, so a new kind
/// is one file implementing it plus one line in `primitives!`. (The kernel's specialised ops
/// are chosen by an exhaustive match in `kernel::op::compile`.)
pub trait Component {
    /// The output port's format.
    fn format(&self) -> Format;
    /// The output port's name (`y`; a register's is `q`).
    fn output_port(&self) -> &'static str;
    /// The combinational function: the output code for these inputs, and how it fitted (a
    /// register's function is its next state, applied by the simulators, so it has none).
    fn eval(&self, ins: Ins) -> (u64, FitOutcome);
    /// The count its misfits go to, `None` when it never misfits.
    fn misfit(&self) -> Option<Misfit>;
    /// Range transfer: from the integers each input can hold (in its format's scale), whether
    /// the output can misfit and what integers it can hold (over-approximated).
    fn range(&self, inputs: &[Interval]) -> (bool, Interval);
    /// Area and delay in the cost model ([`crate::cost`]), given what is known of its inputs.
    fn cost(&self, ins: &[Operand]) -> Cost;
    /// The report's one-line summary of its formats, given its input formats.
    fn summary(&self, inputs: &[Format]) -> String;
    /// The Verilog comment above it: what it computes.
    fn verilog_comment(&self, ins: &[(String, Format)]) -> String;
    /// Its Verilog: drives `y` from the inputs `ins` (identifier and format); `name` is the
    /// component's name in the netlist.
    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], name: &str);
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
    pub fn build(desc: &dyn Describe, inputs: &[&str]) -> Primitive {
        try_build(desc, inputs).unwrap()
    }

    /// Elaborates a description against input formats.
    pub fn try_build(desc: &dyn Describe, inputs: &[&str]) -> Result<Primitive, Fault> {
        let formats: Vec<Format> = inputs.iter().map(|f| f.parse().unwrap()).collect();
        desc.elaborate(&formats, &Env { dir: None })
    }

    /// Evaluates a component on raw input codes.
    pub fn eval(kind: &Primitive, codes: &[u64]) -> (u64, FitOutcome) {
        let ids: Vec<u32> = (0..codes.len() as u32).collect();
        kind.eval(Ins::new(codes, &ids))
    }

    /// A format from its text.
    pub fn fmt(text: &str) -> Format {
        text.parse().unwrap()
    }
}
