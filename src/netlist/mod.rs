//! The elaborated netlist: one flat, validated graph of primitive components over signals, with
//! the combinational logic levelised. The simulator, the reports and the Verilog exporter all
//! read this and nothing else.

pub mod describe;
mod elaborate;
pub mod locate;
pub mod ranges;
pub mod swap;

use crate::component::Primitive;
use crate::error::Pos;
use crate::format::Format;
use crate::reference::Reference;

pub use elaborate::{
    load, load_edited, load_source, load_swapped, load_swapped_edited, valid_latency, Edit,
    PipelineSource,
};
pub use swap::InstanceSwap;

/// Index of a signal in [`Netlist::signals`].
pub type SignalId = u32;
/// Index of a node in [`Netlist::nodes`].
pub type NodeId = usize;

/// Where something was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Origin {
    /// The file (or built-in pipeline) it is in.
    pub file: String,
    /// Its position there.
    pub pos: Option<Pos>,
}

/// What drives a signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Driver {
    /// The `in_valid` input.
    InValid,
    /// Input port `i`.
    Input(usize),
    /// The output of node `i`.
    Node(NodeId),
}

/// A signal: one driver, one format.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// Hierarchical name, `.`-separated: `exp2.mul` for an instance's component.
    pub name: String,
    /// Its format.
    pub format: Format,
    /// Its driver.
    pub driver: Driver,
}

/// A primitive component in the flattened netlist.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Hierarchical name.
    pub name: String,
    /// The elaborated primitive: kind, parameters and formats.
    pub kind: Primitive,
    /// Input signals, in port order.
    pub inputs: Vec<SignalId>,
    /// Input port names, in port order.
    pub input_ports: Vec<String>,
    /// The output signal.
    pub output: SignalId,
    /// Where the component is written.
    pub origin: Origin,
}

/// An input or output port of the pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct Port {
    /// Port name.
    pub name: String,
    /// Its format.
    pub format: Format,
    /// The signal it is.
    pub signal: SignalId,
    /// Smallest legal real value (inputs: of the stimulus; outputs: declared range).
    pub min: f64,
    /// Largest legal real value.
    pub max: f64,
    /// Clamp out-of-range stimulus instead of rejecting it (inputs).
    pub saturate: bool,
    /// What the port carries.
    pub doc: String,
}

/// A port of an instance, shown in waveforms under the instance's scope: another name for a
/// signal of the enclosing pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct Alias {
    /// Hierarchical name, e.g. `exp2.x`.
    pub name: String,
    /// The signal it names.
    pub signal: SignalId,
}

/// A validated, elaborated pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct Netlist {
    /// Pipeline name.
    pub name: String,
    /// What it is.
    pub doc: String,
    /// The file (or built-in) it came from.
    pub file: String,
    /// Input ports (not counting `in_valid`).
    pub inputs: Vec<Port>,
    /// Output ports (not counting `out_valid`).
    pub outputs: Vec<Port>,
    /// The `in_valid` signal.
    pub in_valid: SignalId,
    /// The `out_valid` signal.
    pub out_valid: SignalId,
    /// Every signal.
    pub signals: Vec<Signal>,
    /// Every primitive component.
    pub nodes: Vec<Node>,
    /// Combinational nodes in evaluation order: each after every node it reads.
    pub comb_order: Vec<NodeId>,
    /// Combinational depth of each node in components (registers and constants 0).
    pub levels: Vec<u32>,
    /// Register nodes.
    pub registers: Vec<NodeId>,
    /// Instance ports.
    pub aliases: Vec<Alias>,
    /// The exact function the pipeline approximates.
    pub reference: Option<Reference>,
}

impl Netlist {
    /// The node driving a signal, if a node does.
    pub fn driver_node(&self, signal: SignalId) -> Option<&Node> {
        match self.signals[signal as usize].driver {
            Driver::Node(n) => Some(&self.nodes[n]),
            _ => None,
        }
    }

    /// Total ROM storage in bits.
    pub fn rom_bits(&self) -> u64 {
        self.nodes
            .iter()
            .map(|n| {
                let Primitive::Rom(r) = &n.kind else { return 0 };
                r.bits()
            })
            .sum()
    }

    /// Number of register bits (D flip-flops).
    pub fn flip_flops(&self) -> u64 {
        self.registers
            .iter()
            .map(|&r| self.nodes[r].kind.format().width as u64)
            .sum()
    }

    /// Input port by name.
    pub fn input(&self, name: &str) -> Option<&Port> {
        self.inputs.iter().find(|p| p.name == name)
    }

    /// Output port by name.
    pub fn output(&self, name: &str) -> Option<&Port> {
        self.outputs.iter().find(|p| p.name == name)
    }
}
