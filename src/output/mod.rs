//! Everything glint writes: result tables, waveforms, and the atomic files they go through.

pub mod atomic;
mod changes;
pub mod csv;
pub mod filter;
pub mod fst;
pub mod gtkw;
pub mod offload;
pub mod scope;
pub mod vcd;
pub mod wave;
pub mod window;
