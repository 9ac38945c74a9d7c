//! From RON text to a validated [`Netlist`]: load the file and every pipeline it instantiates,
//! flatten the hierarchy, resolve names to signals, infer and check formats, and levelise the
//! combinational logic. Every error names its file, line and column, and the component and port.

use super::describe::{parse, PipelineDesc};
use super::locate::Locator;
use super::swap::{self, InstanceSwap, Widening};
use super::{Alias, Driver, Netlist, Node, NodeId, Origin, Port, Signal, SignalId};
use crate::builtin;
use crate::component::{ComponentDesc, Env, Fault, InstanceDesc, Primitive};
use crate::error::{printable, Error, Pos, Result};
use crate::format::Format;
use crate::reference::Reference;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// Deepest nesting of instances.
const MAX_DEPTH: usize = 16;
/// Most components a flattened netlist may have.
const MAX_NODES: usize = 1 << 20;
/// Names a pipeline may not use for its own things.
const RESERVED: &[&str] = &["in_valid", "out_valid", "clk"];

/// Where a pipeline's text comes from.
#[derive(Clone, Debug)]
pub enum PipelineSource {
    /// A file on disk.
    File(PathBuf),
    /// A built-in pipeline.
    Builtin(&'static builtin::Builtin),
    /// Text held in memory, under a name for errors; its instances resolve to built-ins.
    Text(String),
}

impl PipelineSource {
    /// A path if it exists, else a built-in of that name.
    pub fn find(spec: &str) -> Result<PipelineSource> {
        let path = Path::new(spec);
        if path.is_file() {
            Ok(PipelineSource::File(path.to_path_buf()))
        } else if let Some(b) = builtin::find(spec) {
            Ok(PipelineSource::Builtin(b))
        } else {
            Err(Error::new(format!(
                "no such file, and no built-in pipeline of that name (built-ins: {})",
                builtin::names()
            ))
            .in_file(spec))
        }
    }

    /// The file name errors use.
    pub fn display(&self) -> String {
        match self {
            PipelineSource::File(p) => p.display().to_string(),
            PipelineSource::Builtin(b) => builtin::display_name(b),
            PipelineSource::Text(name) => name.clone(),
        }
    }

    fn identity(&self) -> String {
        match self {
            PipelineSource::File(p) => std::fs::canonicalize(p)
                .unwrap_or(p.clone())
                .display()
                .to_string(),
            PipelineSource::Builtin(b) => format!("builtin:{}", b.name),
            PipelineSource::Text(name) => format!("text:{name}"),
        }
    }

    fn text(&self) -> Result<String> {
        match self {
            PipelineSource::File(p) => {
                std::fs::read_to_string(p).map_err(|e| Error::io(p, "read the pipeline", e))
            }
            PipelineSource::Builtin(b) => Ok(b.text.to_string()),
            PipelineSource::Text(name) => {
                Err(Error::new("in-memory text cannot be instantiated").in_file(name.clone()))
            }
        }
    }

    fn dir(&self) -> Option<PathBuf> {
        match self {
            PipelineSource::File(p) => Some(
                p.parent()
                    .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
            ),
            PipelineSource::Builtin(_) | PipelineSource::Text(_) => None,
        }
    }
}

/// Loads and elaborates a pipeline given as a path or a built-in name.
pub fn load(spec: &str) -> Result<Netlist> {
    load_edited(spec, &mut |_, _| {})
}

/// Changes a parsed description before it is elaborated: called once for each file in the
/// instance hierarchy, with the instance prefix of its components (`""` for the top, `exp2.`
/// for an instance `exp2`) and its description.
pub type Edit<'a> = dyn FnMut(&str, &mut PipelineDesc) + 'a;

/// Loads a pipeline like [`load`], letting `edit` change each file's description first (e.g. a
/// component's format, to see what a narrower one does). Positions in errors are those of the
/// unedited text.
pub fn load_edited(spec: &str, edit: &mut Edit) -> Result<Netlist> {
    load_swapped_edited(spec, &[], edit)
}

/// Loads a pipeline like [`load`] with instances swapped for other pipelines
/// (`--instance NAME=PIPELINE`, see [`swap`]).
pub fn load_swapped(spec: &str, swaps: &[InstanceSwap]) -> Result<Netlist> {
    load_swapped_edited(spec, swaps, &mut |_, _| {})
}

/// [`load_swapped`] and [`load_edited`] at once.
pub fn load_swapped_edited(spec: &str, swaps: &[InstanceSwap], edit: &mut Edit) -> Result<Netlist> {
    let source = PipelineSource::find(spec)?;
    let text = source.text()?;
    Elaborator::new(&text, &source, edit, swaps)?.finish()
}

/// Elaborates pipeline text; `file` names it in errors and `source` says where instances and
/// hex files are found.
pub fn load_source(text: &str, source: &PipelineSource) -> Result<Netlist> {
    Elaborator::new(text, source, &mut |_, _| {}, &[])?.finish()
}

/// Cycles from `in_valid` to `out_valid` when `out_valid` is a chain of registers from
/// `in_valid` (as in every pipeline glint ships).
pub fn valid_latency(net: &Netlist) -> Option<u32> {
    let mut signal = net.out_valid;
    let mut cycles = 0;
    loop {
        match net.signals[signal as usize].driver {
            Driver::InValid => return Some(cycles),
            Driver::Node(n) if net.nodes[n].kind.is_register() => {
                cycles += 1;
                signal = net.nodes[n].inputs[0];
            }
            _ => return None,
        }
    }
}

/// A name in a pipeline's namespace.
#[derive(Clone, Copy, Debug)]
enum Entity {
    Input(usize),
    Component(usize),
}

/// One pipeline file in the instance hierarchy.
struct Unit {
    desc: PipelineDesc,
    locator: Locator,
    file: String,
    dir: Option<PathBuf>,
    prefix: String,
    /// Parent unit and the index of the instance component there.
    parent: Option<(usize, usize)>,
    names: HashMap<String, Entity>,
    /// Child unit of each instance component.
    children: HashMap<usize, usize>,
    /// Node of each primitive component.
    nodes: HashMap<usize, NodeId>,
}

impl Unit {
    fn err(&self, pos: Option<Pos>, subject: Option<String>, message: impl Into<String>) -> Error {
        let mut e = Error::new(message).in_file(self.file.clone()).at(pos);
        if let Some(s) = subject {
            e = e.about(s);
        }
        e
    }

    fn component_subject(&self, name: &str, port: Option<&str>) -> String {
        match port {
            Some(p) => format!("component `{}{name}` port `{p}`", self.prefix),
            None => format!("component `{}{name}`", self.prefix),
        }
    }
}

/// An instance input a reference passed through: the format the instantiated pipeline declares
/// for it must be the format of the signal bound to it.
#[derive(Clone, Debug)]
struct Hop {
    /// The unit the binding is written in.
    unit: usize,
    declared: Format,
    bound_to: String,
    pipeline: String,
    site: Site,
}

/// Where a reference is written, for its errors.
#[derive(Clone, Debug, Default)]
struct Site {
    pos: Option<Pos>,
    subject: Option<String>,
}

fn output_site(unit: &Unit, output: &str) -> Site {
    Site {
        pos: unit.locator.field_pos(output, "from"),
        subject: Some(format!("output `{output}`")),
    }
}

/// Where a unit sits in the hierarchy: its components' name prefix, its parent unit and
/// instance component, and the registers that pad it to its instance's latency slot.
struct Place {
    prefix: String,
    parent: Option<(usize, usize)>,
    pad: u32,
}

struct Elaborator {
    units: Vec<Unit>,
    signals: Vec<Signal>,
    nodes: Vec<Node>,
    /// (unit, component index) of each node.
    node_home: Vec<(usize, usize)>,
    /// Instance inputs each node's inputs pass through, with the signal they end at.
    node_hops: Vec<Vec<(SignalId, Hop)>>,
    /// `--instance` swaps, and whether each has found its instance.
    swaps: Vec<(InstanceSwap, bool)>,
}

fn valid_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl Elaborator {
    fn new(
        text: &str,
        source: &PipelineSource,
        edit: &mut Edit,
        swaps: &[InstanceSwap],
    ) -> Result<Elaborator> {
        let mut el = Elaborator {
            units: Vec::new(),
            signals: Vec::new(),
            nodes: Vec::new(),
            node_home: Vec::new(),
            node_hops: Vec::new(),
            swaps: swaps.iter().map(|s| (s.clone(), false)).collect(),
        };
        let mut stack = vec![(source.identity(), source.display())];
        el.load_unit(
            text,
            source,
            Place {
                prefix: String::new(),
                parent: None,
                pad: 0,
            },
            &mut stack,
            edit,
        )?;
        if let Some((unused, _)) = el.swaps.iter().find(|(_, used)| !used) {
            let instances: Vec<String> = el
                .units
                .iter()
                .skip(1)
                .map(|u| u.prefix.trim_end_matches('.').to_string())
                .collect();
            return Err(Error::new(format!(
                "--instance {unused}: `{}` has no instance `{}` (its instances: {})",
                el.units[0].desc.name,
                unused.instance,
                if instances.is_empty() {
                    "none".into()
                } else {
                    instances.join(", ")
                }
            ))
            .in_file(source.display()));
        }
        Ok(el)
    }

    /// Feeds the widened inputs of a swapped block through lossless conversions written into
    /// unit `u`, and names the new pipeline in its instance component `ci`.
    fn widen(&mut self, u: usize, ci: usize, pipeline: &str, widenings: &[Widening]) -> Result<()> {
        let unit = &mut self.units[u];
        let ComponentDesc::Instance(inst) = &mut unit.desc.components[ci] else {
            unreachable!("an instance")
        };
        inst.pipeline = pipeline.to_string();
        let inst_name = inst.name.clone();
        let mut added = Vec::new();
        for w in widenings {
            let name = format!("{inst_name}_{}_widened", w.port);
            let Some(binding) = inst.inputs.0.iter_mut().find(|(port, _)| *port == w.port) else {
                continue; // reported as not driven when the bindings are checked
            };
            added.push(swap::widening_component(&name, &binding.1, w.format));
            binding.1 = name;
        }
        for comp in added {
            let name = comp.name().to_string();
            if unit.names.contains_key(&name) {
                return Err(unit.err(
                    None,
                    Some(unit.component_subject(&inst_name, None)),
                    format!("--instance: the widened input `{name}` clashes with a name in the pipeline"),
                ));
            }
            unit.names
                .insert(name, Entity::Component(unit.desc.components.len()));
            unit.desc.components.push(comp);
        }
        Ok(())
    }

    /// Parses one file, checks its names and loads its instances, depth first.
    fn load_unit(
        &mut self,
        text: &str,
        source: &PipelineSource,
        place: Place,
        stack: &mut Vec<(String, String)>,
        edit: &mut Edit,
    ) -> Result<usize> {
        let Place {
            prefix,
            parent,
            pad,
        } = place;
        let file = source.display();
        let (mut desc, locator) = parse(text, &file)?;
        edit(&prefix, &mut desc);
        swap::pad(&mut desc, pad);
        let mut unit = Unit {
            desc,
            locator,
            file,
            dir: source.dir(),
            prefix,
            parent,
            names: HashMap::new(),
            children: HashMap::new(),
            nodes: HashMap::new(),
        };
        check_names(&mut unit)?;
        let index = self.units.len();
        self.units.push(unit);
        let instances: Vec<(usize, InstanceDesc)> = self.units[index]
            .desc
            .components
            .iter()
            .enumerate()
            .filter_map(|(i, c)| {
                let ComponentDesc::Instance(inst) = c else {
                    return None;
                };
                Some((i, inst.clone()))
            })
            .collect();
        for (ci, inst) in instances {
            let unit = &self.units[index];
            let at = unit.locator.field_pos(&inst.name, "pipeline");
            let subject = Some(unit.component_subject(&inst.name, None));
            if stack.len() > MAX_DEPTH {
                return Err(unit.err(
                    at,
                    subject,
                    format!("instances nest deeper than {MAX_DEPTH} levels"),
                ));
            }
            let mut child_source = resolve_pipeline(&inst.pipeline, unit.dir.as_deref())
                .map_err(|m| unit.err(at, subject.clone(), m))?;
            let full_name = format!("{}{}", unit.prefix, inst.name);
            let mut swapped = None;
            if let Some(k) = self.swaps.iter().position(|(s, _)| s.instance == full_name) {
                self.swaps[k].1 = true;
                let swap = self.swaps[k].0.clone();
                let new_source = PipelineSource::find(&swap.pipeline)?;
                let (old, _) = parse(&child_source.text()?, &child_source.display())?;
                let (new, _) = parse(&new_source.text()?, &new_source.display())?;
                let widenings = swap::widenings(&swap, &old, &old.name, &new, &new.name)?;
                self.widen(index, ci, &swap.pipeline, &widenings)?;
                swapped = Some((swap, old.name));
                child_source = new_source;
            }
            let unit = &self.units[index];
            let identity = child_source.identity();
            if stack.iter().any(|(id, _)| *id == identity) {
                let chain: Vec<&str> = stack.iter().map(|(_, shown)| shown.as_str()).collect();
                return Err(unit.err(
                    at,
                    subject,
                    format!(
                        "`{}` instantiates itself: {} → {}",
                        inst.pipeline,
                        chain.join(" → "),
                        child_source.display()
                    ),
                ));
            }
            let child_text = child_source.text()?;
            let pad = match inst.latency {
                None => 0,
                Some(slot) => {
                    let alone = Elaborator::new(&child_text, &child_source, &mut |_, _| {}, &[])?
                        .finish()?;
                    let at = unit.locator.field_pos(&inst.name, "latency");
                    let Some(cycles) = valid_latency(&alone) else {
                        return Err(unit.err(
                            at,
                            subject,
                            format!(
                                "`{}` cannot be padded to `latency: {slot}`: its out_valid is not a chain of registers from in_valid",
                                alone.name
                            ),
                        ));
                    };
                    if cycles > slot {
                        let swapped_in = swapped
                            .as_ref()
                            .map(|(s, old)| format!(" (swapped in for `{old}` by --instance {s})"))
                            .unwrap_or_default();
                        return Err(unit.err(
                            at,
                            subject,
                            format!(
                                "`{}`{swapped_in} takes {cycles} cycles, more than the instance's slot, `latency: {slot}`",
                                alone.name
                            ),
                        ));
                    }
                    slot - cycles
                }
            };
            let prefix = format!("{}{}.", unit.prefix, inst.name);
            stack.push((identity, child_source.display()));
            let child = self.load_unit(
                &child_text,
                &child_source,
                Place {
                    prefix,
                    parent: Some((index, ci)),
                    pad,
                },
                stack,
                edit,
            )?;
            stack.pop();
            self.units[index].children.insert(ci, child);
        }
        Ok(index)
    }

    fn finish(mut self) -> Result<Netlist> {
        self.make_signals()?;
        self.check_bindings()?;
        let outputs = self.resolve_outputs()?;
        self.connect_nodes()?;
        self.elaborate_nodes()?;
        self.check_port_formats(&outputs)?;
        let (comb_order, levels) = self.levelise()?;
        let top = &self.units[0];
        let mut ports = Vec::new();
        let range = |what: &str, name: &str, format: Format, min: Option<f64>, max: Option<f64>| {
            let at = top.locator.item_pos(name);
            let min = min.unwrap_or(format.min_real());
            let max = max.unwrap_or(format.max_real());
            let inside = format.min_real()..=format.max_real();
            if !inside.contains(&min) || !inside.contains(&max) || min > max {
                return Err(top.err(
                    at,
                    Some(format!("{what} `{name}`")),
                    format!(
                        "range [{min}, {max}] must be ordered and inside the format's [{}, {}]",
                        format.min_real(),
                        format.max_real()
                    ),
                ));
            }
            Ok((min, max))
        };
        for (i, input) in top.desc.inputs.iter().enumerate() {
            let (min, max) = range("input", &input.name, input.format, input.min, input.max)?;
            ports.push(Port {
                name: input.name.clone(),
                format: input.format,
                signal: 1 + i as SignalId,
                min,
                max,
                saturate: input.saturate,
                doc: input.doc.clone(),
            });
        }
        let mut out_ports = Vec::new();
        for (o, &signal) in top.desc.outputs.iter().zip(&outputs[0].0) {
            let (min, max) = range("output", &o.name, o.format, o.min, o.max)?;
            out_ports.push(Port {
                name: o.name.clone(),
                format: o.format,
                signal,
                min,
                max,
                saturate: false,
                doc: o.doc.clone(),
            });
        }
        let reference = self.bind_reference(&ports, &out_ports)?;
        let aliases = self.aliases();
        let registers = (0..self.nodes.len())
            .filter(|&n| self.nodes[n].kind.is_register())
            .collect();
        let top = &self.units[0];
        Ok(Netlist {
            name: top.desc.name.clone(),
            doc: top.desc.doc.clone(),
            file: top.file.clone(),
            inputs: ports,
            outputs: out_ports,
            in_valid: 0,
            out_valid: outputs[0].1,
            signals: self.signals,
            nodes: self.nodes,
            comb_order,
            levels,
            registers,
            aliases,
            reference,
        })
    }

    /// Signals: `in_valid`, the top's inputs, then one per primitive component, unit by unit.
    fn make_signals(&mut self) -> Result<()> {
        self.signals.push(Signal {
            name: "in_valid".into(),
            format: Format::BIT,
            driver: Driver::InValid,
        });
        for (i, input) in self.units[0].desc.inputs.iter().enumerate() {
            self.signals.push(Signal {
                name: input.name.clone(),
                format: input.format,
                driver: Driver::Input(i),
            });
        }
        for u in 0..self.units.len() {
            for (ci, comp) in self.units[u].desc.components.iter().enumerate() {
                if comp.primitive().is_none() {
                    continue;
                }
                if self.nodes.len() >= MAX_NODES {
                    let unit = &self.units[u];
                    return Err(unit.err(
                        unit.locator.item_pos(comp.name()),
                        None,
                        format!("the flattened pipeline has more than {MAX_NODES} components"),
                    ));
                }
                let node = self.nodes.len();
                let signal = self.signals.len() as SignalId;
                let unit = &self.units[u];
                let name = format!("{}{}", unit.prefix, comp.name());
                self.signals.push(Signal {
                    name: name.clone(),
                    format: Format::BIT, // set when elaborated
                    driver: Driver::Node(node),
                });
                self.nodes.push(Node {
                    name,
                    kind: Primitive::Const(crate::component::Const {
                        format: Format::BIT,
                        code: 0,
                    }),
                    inputs: Vec::new(),
                    input_ports: Vec::new(),
                    output: signal,
                    origin: Origin {
                        file: unit.file.clone(),
                        pos: unit.locator.item_pos(comp.name()),
                    },
                });
                self.node_home.push((u, ci));
            }
        }
        for (node, &(u, ci)) in self.node_home.iter().enumerate() {
            self.units[u].nodes.insert(ci, node);
        }
        Ok(())
    }

    /// Every instance binds each input of its pipeline (and `in_valid`) exactly once, and
    /// nothing else.
    fn check_bindings(&self) -> Result<()> {
        for unit in &self.units {
            for (&ci, &child) in &unit.children {
                let ComponentDesc::Instance(inst) = &unit.desc.components[ci] else {
                    unreachable!()
                };
                let child = &self.units[child];
                let mut wanted: Vec<&str> = vec!["in_valid"];
                wanted.extend(child.desc.inputs.iter().map(|i| i.name.as_str()));
                let mut seen: HashMap<&str, usize> = HashMap::new();
                for (port, _) in &inst.inputs.0 {
                    let nth = seen.entry(port.as_str()).or_insert(0);
                    let at = unit.locator.key_pos(&inst.name, "inputs", port, *nth);
                    *nth += 1;
                    let subject = Some(unit.component_subject(&inst.name, Some(port)));
                    if !wanted.contains(&port.as_str()) {
                        return Err(unit.err(
                            at,
                            subject,
                            format!(
                                "unknown port: `{}` has inputs {}",
                                child.desc.name,
                                wanted.join(", ")
                            ),
                        ));
                    }
                    if *nth == 2 {
                        return Err(unit.err(at, subject, "input driven twice"));
                    }
                }
                if let Some(missing) = wanted.iter().find(|w| !seen.contains_key(*w)) {
                    return Err(unit.err(
                        unit.locator.field_pos(&inst.name, "inputs"),
                        Some(unit.component_subject(&inst.name, Some(missing))),
                        "input not driven: bind it in `inputs`",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Resolves a signal reference written in unit `u` at `site`: `name`, `name.port` or
    /// `in_valid`. References through instance ports are followed hop by hop, each hop's error
    /// reported where that hop is written.
    fn resolve(&self, u: usize, reference: &str, site: Site, depth: usize) -> Result<SignalId> {
        self.resolve_through(u, reference, site, depth, &mut Vec::new())
    }

    /// [`Self::resolve`], recording the instance inputs passed through in `hops`.
    fn resolve_through(
        &self,
        u: usize,
        reference: &str,
        site: Site,
        depth: usize,
        hops: &mut Vec<Hop>,
    ) -> Result<SignalId> {
        let unit = &self.units[u];
        let fail = |m: String| Err(unit.err(site.pos, site.subject.clone(), m));
        if depth > 4 * MAX_DEPTH {
            return fail(format!("`{reference}` loops through instance ports"));
        }
        let (head, port) = match reference.split_once('.') {
            Some((h, p)) => (h, Some(p)),
            None => (reference, None),
        };
        let is_input = head == "in_valid" || matches!(unit.names.get(head), Some(Entity::Input(_)));
        if is_input {
            if let Some(p) = port {
                return fail(format!(
                    "unknown port: `{head}` is an input and has no port `{p}`"
                ));
            }
            return match unit.parent {
                None => Ok(match unit.names.get(head) {
                    Some(Entity::Input(i)) => 1 + *i as SignalId,
                    _ => 0,
                }),
                Some((p, ci)) => {
                    let parent = &self.units[p];
                    let ComponentDesc::Instance(inst) = &parent.desc.components[ci] else {
                        unreachable!()
                    };
                    let (_, signal) = inst
                        .inputs
                        .0
                        .iter()
                        .find(|(k, _)| k == head)
                        .expect("bindings checked");
                    let site = Site {
                        pos: parent.locator.key_pos(&inst.name, "inputs", head, 0),
                        subject: Some(parent.component_subject(&inst.name, Some(head))),
                    };
                    let declared = match unit.names.get(head) {
                        Some(Entity::Input(i)) => unit.desc.inputs[*i].format,
                        _ => Format::BIT,
                    };
                    hops.push(Hop {
                        unit: p,
                        declared,
                        bound_to: signal.clone(),
                        pipeline: inst.pipeline.clone(),
                        site: site.clone(),
                    });
                    self.resolve_through(p, signal, site, depth + 1, hops)
                }
            };
        }
        if reference.is_empty() {
            return fail("the signal reference is empty".into());
        }
        let Some(&Entity::Component(ci)) = unit.names.get(head) else {
            return fail(match closest(head, unit.names.keys().map(String::as_str)) {
                Some(near) => format!("unknown signal `{reference}`: no input or component `{head}` (did you mean `{near}`?)"),
                None => format!("unknown signal `{reference}`: no input or component `{head}`"),
            });
        };
        let comp = &unit.desc.components[ci];
        let ComponentDesc::Instance(inst) = comp else {
            let out = if matches!(comp, ComponentDesc::Reg(_)) {
                "q"
            } else {
                "y"
            };
            return match port {
                Some(p) if p != out => fail(format!(
                    "unknown port: `{head}` has one output, `{head}.{out}`, not `{p}`"
                )),
                _ => Ok(self.nodes[unit.nodes[&ci]].output),
            };
        };
        let c = unit.children[&ci];
        let child = &self.units[c];
        let outputs: Vec<&str> = child.desc.outputs.iter().map(|o| o.name.as_str()).collect();
        let (from, site) = match port {
            Some("out_valid") => (
                &child.desc.out_valid,
                Site {
                    pos: child.locator.root_field_pos("out_valid"),
                    subject: Some("out_valid".into()),
                },
            ),
            Some(p) => match child.desc.outputs.iter().find(|o| o.name == p) {
                Some(o) => (&o.from, output_site(child, &o.name)),
                None => {
                    return fail(format!(
                        "unknown port: instance `{head}` of `{}` has outputs {}, out_valid",
                        inst.pipeline,
                        outputs.join(", ")
                    ))
                }
            },
            None if outputs.len() == 1 => {
                (&child.desc.outputs[0].from, output_site(child, outputs[0]))
            }
            None => {
                return fail(format!(
                    "instance `{head}` has several outputs; name one: {}",
                    outputs
                        .iter()
                        .map(|o| format!("{head}.{o}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }
        };
        self.resolve_through(c, from, site, depth + 1, hops)
    }

    /// Resolves every unit's outputs and `out_valid`; children are checked before parents so
    /// that an error is reported in the file that has it.
    fn resolve_outputs(&self) -> Result<Vec<(Vec<SignalId>, SignalId)>> {
        let mut result = vec![(Vec::new(), 0); self.units.len()];
        for u in (0..self.units.len()).rev() {
            let unit = &self.units[u];
            let mut signals = Vec::new();
            for out in &unit.desc.outputs {
                signals.push(self.resolve(u, &out.from, output_site(unit, &out.name), 0)?);
            }
            let site = Site {
                pos: unit.locator.root_field_pos("out_valid"),
                subject: Some("out_valid".into()),
            };
            let out_valid = self.resolve(u, &unit.desc.out_valid, site, 0)?;
            result[u] = (signals, out_valid);
        }
        Ok(result)
    }

    /// Fills each node's input signals from its description.
    fn connect_nodes(&mut self) -> Result<()> {
        for n in 0..self.nodes.len() {
            let (u, ci) = self.node_home[n];
            let unit = &self.units[u];
            let desc = unit.desc.components[ci].primitive().expect("primitive");
            let mut inputs = Vec::new();
            let mut ports = Vec::new();
            let mut hops = Vec::new();
            for source in desc.sources() {
                let pos = match source.index {
                    Some(i) => unit.locator.element_pos(desc.name(), source.field, i),
                    None => unit.locator.field_pos(desc.name(), source.field),
                };
                let site = Site {
                    pos,
                    subject: Some(unit.component_subject(desc.name(), Some(&source.port))),
                };
                let mut through = Vec::new();
                let signal = self.resolve_through(u, source.signal, site, 0, &mut through)?;
                inputs.push(signal);
                ports.push(source.port);
                hops.extend(through.into_iter().map(|h| (signal, h)));
            }
            self.nodes[n].inputs = inputs;
            self.nodes[n].input_ports = ports;
            self.node_hops.push(hops);
        }
        Ok(())
    }

    fn fault_error(&self, n: NodeId, fault: Fault) -> Error {
        let (u, ci) = self.node_home[n];
        let unit = &self.units[u];
        let name = unit.desc.components[ci].name();
        let at = match (fault.field, fault.index) {
            (Some(f), Some(i)) => unit.locator.element_pos(name, f, i),
            (Some(f), None) => unit.locator.field_pos(name, f),
            _ => None,
        }
        .or_else(|| unit.locator.item_pos(name));
        unit.err(
            at,
            Some(unit.component_subject(name, fault.port.as_deref())),
            fault.message,
        )
    }

    /// Infers formats (a fixpoint: a node is elaborated once every input's format is known)
    /// and elaborates every node.
    fn elaborate_nodes(&mut self) -> Result<()> {
        let count = self.nodes.len();
        let mut known: Vec<Option<Format>> = self.signals.iter().map(|_| None).collect();
        known[0] = Some(Format::BIT);
        for (i, input) in self.units[0].desc.inputs.iter().enumerate() {
            known[1 + i] = Some(input.format);
        }
        for n in 0..count {
            let (u, ci) = self.node_home[n];
            known[self.nodes[n].output as usize] = self.units[u].desc.components[ci]
                .primitive()
                .expect("primitive")
                .declared_format();
        }
        let mut done = vec![false; count];
        loop {
            let mut progress = false;
            for n in 0..count {
                if done[n] {
                    continue;
                }
                let formats: Option<Vec<Format>> = self.nodes[n]
                    .inputs
                    .iter()
                    .map(|&s| known[s as usize])
                    .collect();
                let Some(formats) = formats else { continue };
                for (signal, hop) in &self.node_hops[n] {
                    self.check_hop(hop, known[*signal as usize].expect("inputs known"))?;
                }
                let (u, ci) = self.node_home[n];
                let unit = &self.units[u];
                let desc = unit.desc.components[ci].primitive().expect("primitive");
                let env = Env {
                    dir: unit.dir.as_deref(),
                };
                let kind = desc
                    .elaborate(&formats, &env)
                    .map_err(|f| self.fault_error(n, f))?;
                known[self.nodes[n].output as usize] = Some(kind.format());
                self.signals[self.nodes[n].output as usize].format = kind.format();
                self.nodes[n].kind = kind;
                done[n] = true;
                progress = true;
            }
            if !progress {
                break;
            }
        }
        if let Some(n) = (0..count).find(|&n| !done[n]) {
            return Err(self.fault_error(
                n,
                Fault {
                    port: None,
                    field: None,
                    index: None,
                    message: "its format cannot be inferred: it depends on itself through a loop; give a register in the loop a `format`".into(),
                },
            ));
        }
        Ok(())
    }

    /// A signal bound to an instance input must have the format the instance declares for it.
    fn check_hop(&self, hop: &Hop, got: Format) -> Result<()> {
        if got == hop.declared {
            return Ok(());
        }
        Err(self.units[hop.unit].err(
            hop.site.pos,
            hop.site.subject.clone(),
            format!(
                "format mismatch: `{}` is {got}, `{}` declares {}",
                hop.bound_to, hop.pipeline, hop.declared
            ),
        ))
    }

    /// Output ports, `out_valid` and instance inputs carry the formats their pipelines declare.
    fn check_port_formats(&self, outputs: &[(Vec<SignalId>, SignalId)]) -> Result<()> {
        for (u, unit) in self.units.iter().enumerate() {
            for (out, &signal) in unit.desc.outputs.iter().zip(&outputs[u].0) {
                let got = self.signals[signal as usize].format;
                if got != out.format {
                    return Err(unit.err(
                        unit.locator.field_pos(&out.name, "from"),
                        Some(format!("output `{}`", out.name)),
                        format!(
                            "format mismatch: `{}` is {got}, the output is declared {}",
                            out.from, out.format
                        ),
                    ));
                }
            }
            let got = self.signals[outputs[u].1 as usize].format;
            if got != Format::BIT {
                return Err(unit.err(
                    unit.locator.root_field_pos("out_valid"),
                    Some("out_valid".into()),
                    format!(
                        "width mismatch: `{}` is {got}, out_valid must be a 1-bit flag (u1.0)",
                        unit.desc.out_valid
                    ),
                ));
            }
        }
        // Instance inputs must match the formats the instantiated pipeline declares, also
        // where nothing inside reads them.
        for (c, child) in self.units.iter().enumerate().skip(1) {
            let mut names: Vec<&str> = vec!["in_valid"];
            names.extend(child.desc.inputs.iter().map(|i| i.name.as_str()));
            for name in names {
                let mut hops = Vec::new();
                let signal = self.resolve_through(c, name, Site::default(), 0, &mut hops)?;
                for hop in &hops {
                    self.check_hop(hop, self.signals[signal as usize].format)?;
                }
            }
        }
        Ok(())
    }

    /// Orders the combinational nodes so that each comes after every node it reads (registers
    /// break paths), and finds each node's depth. A cycle is a combinational loop.
    fn levelise(&self) -> Result<(Vec<NodeId>, Vec<u32>)> {
        let count = self.nodes.len();
        let comb_driver = |s: SignalId| match self.signals[s as usize].driver {
            Driver::Node(m) if !self.nodes[m].kind.is_register() => Some(m),
            _ => None,
        };
        let mut indegree = vec![0usize; count];
        let mut readers: Vec<Vec<NodeId>> = vec![Vec::new(); count];
        for (n, node) in self.nodes.iter().enumerate() {
            if node.kind.is_register() {
                continue;
            }
            for &s in &node.inputs {
                if let Some(m) = comb_driver(s) {
                    indegree[n] += 1;
                    readers[m].push(n);
                }
            }
        }
        let mut levels = vec![0u32; count];
        let mut ready: BTreeSet<NodeId> = (0..count)
            .filter(|&n| !self.nodes[n].kind.is_register() && indegree[n] == 0)
            .collect();
        let mut order = Vec::new();
        while let Some(n) = ready.pop_first() {
            order.push(n);
            levels[n] = 1 + self.nodes[n]
                .inputs
                .iter()
                .filter_map(|&s| comb_driver(s))
                .map(|m| levels[m])
                .max()
                .unwrap_or(0);
            for &r in &readers[n] {
                indegree[r] -= 1;
                if indegree[r] == 0 {
                    ready.insert(r);
                }
            }
        }
        let comb_count = (0..count)
            .filter(|&n| !self.nodes[n].kind.is_register())
            .count();
        if order.len() < comb_count {
            let stuck: Vec<NodeId> = (0..count)
                .filter(|&n| !self.nodes[n].kind.is_register() && indegree[n] > 0)
                .collect();
            // Walk back along stuck inputs until a node repeats: that is a loop.
            let mut path = vec![stuck[0]];
            loop {
                let last = *path.last().unwrap();
                let next = self.nodes[last]
                    .inputs
                    .iter()
                    .filter_map(|&s| comb_driver(s))
                    .find(|m| indegree[*m] > 0)
                    .expect("a stuck node reads a stuck node");
                if let Some(start) = path.iter().position(|&p| p == next) {
                    let mut cycle: Vec<&str> = path[start..]
                        .iter()
                        .rev()
                        .map(|&p| self.nodes[p].name.as_str())
                        .collect();
                    // `path` runs against the data flow, so reversed it reads in flow order.
                    cycle.push(cycle[0]);
                    let first = path[start..].iter().copied().min().unwrap();
                    let (u, ci) = self.node_home[first];
                    let unit = &self.units[u];
                    let name = unit.desc.components[ci].name();
                    return Err(unit.err(
                        unit.locator.item_pos(name),
                        Some(unit.component_subject(name, None)),
                        format!(
                            "combinational loop: {} (put a register in the loop)",
                            cycle.join(" → ")
                        ),
                    ));
                }
                path.push(next);
            }
        }
        Ok((order, levels))
    }

    fn bind_reference(&self, inputs: &[Port], outputs: &[Port]) -> Result<Option<Reference>> {
        let top = &self.units[0];
        let Some(desc) = &top.desc.reference else {
            return Ok(None);
        };
        let (function, args, out) = desc.parts();
        let at = top.locator.root_field_pos("reference");
        let err = |m: String| top.err(at, Some("reference".into()), m);
        let args = args
            .iter()
            .map(|a| {
                inputs
                    .iter()
                    .position(|p| p.name == *a)
                    .ok_or_else(|| err(format!("no input port `{a}`")))
            })
            .collect::<Result<Vec<_>>>()?;
        let outs = out
            .iter()
            .map(|o| {
                outputs
                    .iter()
                    .position(|p| p.name == *o)
                    .ok_or_else(|| err(format!("no output port `{o}`")))
            })
            .collect::<Result<Vec<_>>>()?;
        let targets = desc.targets();
        let max_levels = desc.max_levels();
        if max_levels.is_some_and(|v| !(v.is_finite() && v >= 0.0)) {
            return Err(err(
                "`max_levels` must be a finite number of levels ≥ 0".into()
            ));
        }
        for (name, value) in [
            ("max_rel_highlight", targets.max_rel_highlight),
            ("max_rel_visible", targets.max_rel_visible),
        ] {
            if value.is_some_and(|v| !(v.is_finite() && v >= 0.0)) {
                return Err(err(format!("`{name}` must be a finite relative error ≥ 0")));
            }
        }
        Ok(Some(Reference {
            function,
            args,
            out: outs[0],
            outs,
            targets,
            max_levels,
        }))
    }

    /// Instance ports as names of the signals they carry, for waveforms.
    fn aliases(&self) -> Vec<Alias> {
        let mut aliases = Vec::new();
        for (u, unit) in self.units.iter().enumerate().skip(1) {
            let mut names: Vec<&str> = vec!["in_valid"];
            names.extend(unit.desc.inputs.iter().map(|i| i.name.as_str()));
            for name in names {
                let signal = self
                    .resolve(u, name, Site::default(), 0)
                    .expect("resolved before");
                aliases.push(Alias {
                    name: format!("{}{name}", unit.prefix),
                    signal,
                });
            }
            for out in &unit.desc.outputs {
                aliases.push(Alias {
                    name: format!("{}{}", unit.prefix, out.name),
                    signal: self
                        .resolve(u, &out.from, Site::default(), 0)
                        .expect("resolved before"),
                });
            }
            aliases.push(Alias {
                name: format!("{}out_valid", unit.prefix),
                signal: self
                    .resolve(u, &unit.desc.out_valid, Site::default(), 0)
                    .expect("resolved before"),
            });
        }
        aliases
    }
}

/// Checks that names are identifiers, unique in the file and not reserved, and records them.
fn check_names(unit: &mut Unit) -> Result<()> {
    let mut names: Vec<(String, &'static str)> = Vec::new();
    names.extend(unit.desc.inputs.iter().map(|i| (i.name.clone(), "input")));
    names.extend(unit.desc.outputs.iter().map(|o| (o.name.clone(), "output")));
    names.extend(
        unit.desc
            .components
            .iter()
            .map(|c| (c.name().to_string(), "component")),
    );
    let mut seen: HashMap<String, usize> = HashMap::new();
    for (i, (name, what)) in names.iter().enumerate() {
        let subject = Some(format!("{what} `{}`", printable(name)));
        if !valid_identifier(name) {
            let at = unit.locator.item_pos(name);
            return Err(unit.err(
                at,
                subject,
                "a name must be an identifier: ASCII letters, digits and `_`, not starting with a digit",
            ));
        }
        if RESERVED.contains(&name.as_str()) {
            return Err(unit.err(
                unit.locator.item_pos(name),
                subject,
                format!("`{name}` is reserved"),
            ));
        }
        if let Some(&first) = seen.get(name) {
            return Err(unit.err(
                unit.locator
                    .item_pos_nth(name, 1)
                    .or_else(|| unit.locator.item_pos(name)),
                subject,
                format!(
                    "`{name}` is defined twice (first as {} `{name}`)",
                    names[first].1
                ),
            ));
        }
        seen.insert(name.clone(), i);
    }
    for (i, input) in unit.desc.inputs.iter().enumerate() {
        unit.names.insert(input.name.clone(), Entity::Input(i));
    }
    for (i, comp) in unit.desc.components.iter().enumerate() {
        unit.names
            .insert(comp.name().to_string(), Entity::Component(i));
    }
    Ok(())
}

/// An instance's pipeline: a file next to the including one, or a built-in.
fn resolve_pipeline(spec: &str, dir: Option<&Path>) -> std::result::Result<PipelineSource, String> {
    if let Some(dir) = dir {
        let path = dir.join(spec);
        if path.is_file() {
            return Ok(PipelineSource::File(path));
        }
    }
    builtin::find(spec)
        .map(PipelineSource::Builtin)
        .ok_or_else(|| {
            format!(
                "pipeline `{spec}` not found{} and not a built-in ({})",
                dir.map(|d| format!(" in {}", d.display()))
                    .unwrap_or_default(),
                builtin::names()
            )
        })
}

/// The candidate closest to `name` by edit distance, if reasonably close.
fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .map(|c| (edit_distance(name, c), c))
        .filter(|&(d, c)| d <= 2.max(c.len() / 3))
        .min()
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let cur = row[j + 1];
            row[j + 1] = (prev + (ca != b[j]) as usize).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}
