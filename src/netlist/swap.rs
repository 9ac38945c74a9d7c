//! `--instance NAME=PIPELINE`: swapping the pipeline an instance instantiates, and the padding
//! of an instance to its declared latency slot.
//!
//! A swapped block fits when it has the same input ports as the block it replaces, each in the
//! same format or in one that holds every value of the old format exactly (a wider port is fed
//! through a lossless `Sat`, which is wires and zero bits in hardware), and every output port of
//! the old block, in the same format. Anything else is an error naming both pipelines and the
//! port.

use super::describe::PipelineDesc;
use crate::component::{ComponentDesc, RegDesc, SatDesc};
use crate::error::{Error, Result};
use crate::format::{Format, Round};
use std::str::FromStr;

/// One `--instance NAME=PIPELINE`: the instance (dotted for nested ones, `cosn.exp2`) and the
/// pipeline (a file or a built-in's name) it instantiates instead.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InstanceSwap {
    /// The instance's hierarchical name.
    pub instance: String,
    /// The pipeline to instantiate there.
    pub pipeline: String,
}

impl FromStr for InstanceSwap {
    type Err = String;

    fn from_str(text: &str) -> std::result::Result<InstanceSwap, String> {
        match text.split_once('=') {
            Some((name, pipeline)) if !name.trim().is_empty() && !pipeline.trim().is_empty() => {
                Ok(InstanceSwap {
                    instance: name.trim().to_string(),
                    pipeline: pipeline.trim().to_string(),
                })
            }
            _ => Err(format!(
                "`{text}`: expected NAME=PIPELINE, e.g. cosn=fig2_onepct"
            )),
        }
    }
}

impl std::fmt::Display for InstanceSwap {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{}={}", self.instance, self.pipeline)
    }
}

/// True when every value of `from` is a value of `to`.
pub fn holds_exactly(to: Format, from: Format) -> bool {
    to.frac >= from.frac && to.min_real() <= from.min_real() && to.max_real() >= from.max_real()
}

/// An input of the new block that needs its bound signal widened, losslessly.
#[derive(Clone, Debug, PartialEq)]
pub struct Widening {
    /// The port.
    pub port: String,
    /// Its format in the new block.
    pub format: Format,
}

/// Checks that `new` can replace `old` at instance `swap.instance`; the inputs that need a
/// lossless widening. `old_name`/`new_name` name the two pipelines in errors.
pub fn widenings(
    swap: &InstanceSwap,
    old: &PipelineDesc,
    old_name: &str,
    new: &PipelineDesc,
    new_name: &str,
) -> Result<Vec<Widening>> {
    let err = |m: String| {
        Error::new(format!(
            "--instance {swap}: `{new_name}` does not fit instance `{}` (`{old_name}`): {m}",
            swap.instance
        ))
    };
    let mut widenings = Vec::new();
    for input in &new.inputs {
        let Some(was) = old.inputs.iter().find(|i| i.name == input.name) else {
            return Err(err(format!(
                "input port `{}` of `{new_name}` is not an input of `{old_name}` (it has {})",
                input.name,
                names(old.inputs.iter().map(|i| i.name.as_str()))
            )));
        };
        if input.format != was.format {
            if !holds_exactly(input.format, was.format) {
                return Err(err(format!(
                    "input port `{}` is {} in `{new_name}` and {} in `{old_name}`; a swapped block's input must hold every value of the old one exactly",
                    input.name, input.format, was.format
                )));
            }
            widenings.push(Widening {
                port: input.name.clone(),
                format: input.format,
            });
        }
    }
    if let Some(missing) = old
        .inputs
        .iter()
        .find(|i| !new.inputs.iter().any(|n| n.name == i.name))
    {
        return Err(err(format!(
            "input port `{}` of `{old_name}` is not an input of `{new_name}` (it has {})",
            missing.name,
            names(new.inputs.iter().map(|i| i.name.as_str()))
        )));
    }
    for output in &old.outputs {
        match new.outputs.iter().find(|o| o.name == output.name) {
            None => {
                return Err(err(format!(
                    "output port `{}` of `{old_name}` is not an output of `{new_name}` (it has {})",
                    output.name,
                    names(new.outputs.iter().map(|o| o.name.as_str()))
                )))
            }
            Some(o) if o.format != output.format => {
                return Err(err(format!(
                    "output port `{}` is {} in `{new_name}` and {} in `{old_name}`",
                    output.name, o.format, output.format
                )))
            }
            Some(_) => {}
        }
    }
    Ok(widenings)
}

fn names<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let list: Vec<&str> = names.collect();
    if list.is_empty() {
        "none".into()
    } else {
        list.join(", ")
    }
}

/// The lossless conversion feeding a widened port: a `Sat` named `name` from `signal`.
pub fn widening_component(name: &str, signal: &str, format: Format) -> ComponentDesc {
    ComponentDesc::Sat(SatDesc {
        name: name.to_string(),
        a: signal.to_string(),
        format,
        round: Round::Truncate,
        min: None,
        max: None,
    })
}

/// Delays every output of `desc` and its `out_valid` by `cycles` registers (data registers
/// enabled by the valid bit beside them), named `slot<k>_<output>` and `slot<k>_valid`.
pub fn pad(desc: &mut PipelineDesc, cycles: u32) {
    for k in 1..=cycles {
        let valid = desc.out_valid.clone();
        for out in &mut desc.outputs {
            let name = format!("slot{k}_{}", out.name);
            desc.components.push(ComponentDesc::Reg(RegDesc {
                name: name.clone(),
                d: out.from.clone(),
                en: Some(valid.clone()),
                reset: 0.0,
                format: None,
            }));
            out.from = name;
        }
        let name = format!("slot{k}_valid");
        desc.components.push(ComponentDesc::Reg(RegDesc {
            name: name.clone(),
            d: valid,
            en: None,
            reset: 0.0,
            format: None,
        }));
        desc.out_valid = name;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_name_equals_pipeline() {
        let s: InstanceSwap = "cosn=fig2_onepct".parse().unwrap();
        assert_eq!(s.instance, "cosn");
        assert_eq!(s.pipeline, "fig2_onepct");
        assert!("cosn".parse::<InstanceSwap>().is_err());
        assert!("=x".parse::<InstanceSwap>().is_err());
    }

    #[test]
    fn widening_is_lossless_only() {
        let f = |t: &str| t.parse::<Format>().unwrap();
        assert!(holds_exactly(f("u1.16"), f("u1.15")));
        assert!(holds_exactly(f("s3.15"), f("u1.15")));
        assert!(!holds_exactly(f("u1.14"), f("u1.15")));
        assert!(!holds_exactly(f("u2.15"), f("s2.15")));
    }
}
