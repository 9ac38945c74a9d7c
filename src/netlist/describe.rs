//! A pipeline file as written: the serde form of the RON text, and its parser.

use super::locate::Locator;
use crate::component::ComponentDesc;
use crate::error::{Error, Pos, Result};
use crate::format::Format;
use crate::reference::ReferenceDesc;
use serde::Deserialize;

/// `Pipeline(name, doc, inputs, outputs, out_valid, reference, components)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, rename = "Pipeline")]
pub struct PipelineDesc {
    /// Pipeline name: the Verilog module and the VCD's top scope.
    pub name: String,
    /// What the pipeline is, for reports.
    #[serde(default)]
    pub doc: String,
    /// Input ports.
    pub inputs: Vec<InputDesc>,
    /// Output ports.
    pub outputs: Vec<OutputDesc>,
    /// The signal that says an output is valid; `in_valid` is the matching input.
    pub out_valid: String,
    /// The exact function the pipeline approximates, for error reports.
    #[serde(default)]
    pub reference: Option<ReferenceDesc>,
    /// The components.
    pub components: Vec<ComponentDesc>,
}

/// An input port.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, rename = "Input")]
pub struct InputDesc {
    /// Port name.
    pub name: String,
    /// Format of the port's code.
    pub format: Format,
    /// Clamp stimulus values outside the port's range instead of rejecting them.
    #[serde(default)]
    pub saturate: bool,
    /// Smallest legal real value (default: the format's minimum).
    #[serde(default)]
    pub min: Option<f64>,
    /// Largest legal real value (default: the format's maximum).
    #[serde(default)]
    pub max: Option<f64>,
    /// What the port carries.
    #[serde(default)]
    pub doc: String,
}

/// An output port.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, rename = "Output")]
pub struct OutputDesc {
    /// Port name.
    pub name: String,
    /// Format the port must have.
    pub format: Format,
    /// The signal driving it.
    pub from: String,
    /// Smallest real value it may carry (default: the format's minimum); `glint stress` checks it.
    #[serde(default)]
    pub min: Option<f64>,
    /// Largest real value it may carry (default: the format's maximum).
    #[serde(default)]
    pub max: Option<f64>,
    /// What the port carries.
    #[serde(default)]
    pub doc: String,
}

/// Parses a pipeline file. Syntax errors, unknown kinds and fields, missing and duplicate fields
/// all come back with the file, line and column, and the component they are in.
pub fn parse(text: &str, file: &str) -> Result<(PipelineDesc, Locator)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let locator = Locator::new(text);
    let options = ron::Options::default().with_default_extension(
        ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES
            | ron::extensions::Extensions::IMPLICIT_SOME,
    );
    match options.from_str::<PipelineDesc>(text) {
        Ok(desc) => Ok((desc, locator)),
        Err(e) => {
            let pos = Pos {
                line: e.span.start.line,
                column: e.span.start.col,
            };
            let mut err = Error::new(message(&e.code)).in_file(file).at(Some(pos));
            if let Some(name) = locator.enclosing(pos) {
                err = err.about(format!("in `{name}`"));
            }
            Err(err)
        }
    }
}

/// serde's wording, made to say what the netlist means where it can.
fn message(code: &ron::Error) -> String {
    let within = |outer: &Option<String>| {
        outer
            .as_ref()
            .map(|o| format!(" in `{o}`"))
            .unwrap_or_default()
    };
    match code {
        ron::Error::MissingStructField { field, outer } => format!(
            "missing field `{field}`{}: every input must be driven and every required parameter given",
            within(outer)
        ),
        ron::Error::DuplicateStructField { field, outer } => {
            format!("field `{field}` given twice{}: an input may be driven only once", within(outer))
        }
        other => other.to_string(),
    }
}
