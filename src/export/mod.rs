//! Exporters: the elaborated netlist written for other tools.

pub mod names;
pub mod rom;
pub mod verilog;
