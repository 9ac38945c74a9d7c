//! glint: a cycle-level register-transfer simulator of a fixed-point shading datapath.
//!
//! Data flows one way: RON text ([`netlist::describe`]) → validated, elaborated [`netlist::Netlist`]
//! → [`sim`] → outputs ([`output`]: CSV, VCD). Components ([`component`]) hold the semantics
//! every stage shares; [`format`] holds the fixed-point arithmetic they are built on.

pub mod accuracy;
pub mod bench;
pub mod builtin;
pub mod cli;
pub mod component;
pub mod cost;
pub mod error;
pub mod export;
pub mod format;
pub mod hdl;
pub mod interrupt;
pub mod kernel;
pub mod metrics;
pub mod netlist;
pub mod output;
pub mod range;
pub mod reference;
pub mod render;
pub mod report;
pub mod scene;
pub mod shard;
pub mod sim;
pub mod specialize;
pub mod stimulus;
pub mod streaming;
pub mod stress;
pub mod sweep;

pub use error::{Error, Result};
