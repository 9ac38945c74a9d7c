//! The smallest widths at which a pipeline still meets its declared accuracy: each adjustable
//! format (the `format` a Const, Rom, Mul, Add, Sat, Shift or Reg declares, and the input
//! formats of instantiated pipelines) is narrowed on its own, one fraction bit at a time and
//! then one integer bit at a time, the description re-elaborated ([`netlist::load_edited`]) and
//! stressed on a sample, until the narrowed design misses a declared accuracy figure or has more
//! range, fixed-point, monotonicity or overflow violations than the original on that sample.
//!
//! Formats that must stay equal change together: the data inputs of one multiplexer, and an
//! instance's input with the format that drives it (through registers and multiplexers that
//! inherit it). A format tied to the pipeline's own inputs or outputs is the interface and is
//! not searched, nor is a constant read only by comparators (a threshold: its format sets its
//! value, not a width) or an integer constant (exact in any format that holds it); a
//! narrowing that does not elaborate (e.g. a constant that no longer fits) counts as missing
//! the target, and its reason is reported.
//!
//! When the original misses its target, each format is widened instead (up to 4 fraction bits
//! and 2 integer bits) to show which bits are missing.
//!
//! The sample: for a two-input pipeline, every inner code at the outer axis's edges, the
//! original's worst slices and a geometric spread of outer values; for one input, every code.

use super::{check, Options, Report};
use crate::accuracy::Backend;
use crate::component::{ComponentDesc, Kind};
use crate::error::Result;
use crate::format::Format;
use crate::netlist::InstanceSwap;
use crate::netlist::{self, describe::PipelineDesc, Driver, Netlist};
use serde::Serialize;

/// Most fraction bits tried beyond the declared ones when the original misses its target.
const MORE_FRAC: i32 = 4;
/// Most integer bits tried beyond the declared ones.
const MORE_INT: i32 = 2;
/// Worst slices of the original put in the sample.
const WORST_SAMPLED: usize = 8;

/// One member of an adjustable format: a component's or an instance input's declaration.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Member {
    /// Instance prefix of the file it is in (`""` for the top, `exp2.`).
    prefix: String,
    /// Component or input name there.
    name: String,
    /// True for an input port of an instantiated pipeline.
    input: bool,
}

impl Member {
    fn label(&self) -> String {
        if self.input {
            format!("{}{} (input)", self.prefix, self.name)
        } else {
            format!("{}{}", self.prefix, self.name)
        }
    }
}

/// What the search found for one adjustable format.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Knob {
    /// The declarations that change together.
    pub members: Vec<String>,
    /// The declared format (of the first member).
    pub format: String,
    /// Declared fraction bits.
    pub frac: i32,
    /// Declared integer bits (`I` of `uI.F`, counting the sign).
    pub int: i32,
    /// Fewest fraction bits that still meet the target, integer bits as declared (declared
    /// when none can go).
    pub min_frac: i32,
    /// That format.
    pub narrowest_frac: String,
    /// Fewest integer bits that still meet it, fraction bits as declared.
    pub min_int: i32,
    /// That format.
    pub narrowest_int: String,
    /// Bits that can go: declared width minus the narrowest found (each direction alone).
    pub wasted_bits: i32,
    /// When the original misses its target: the fraction bits (beyond the declared) with which
    /// it meets it, if up to 4 do.
    pub missing_frac: Option<i32>,
    /// The same for integer bits (up to 2).
    pub missing_int: Option<i32>,
    /// Why the first narrowing failed, when it did not elaborate.
    pub note: Option<String>,
}

/// The width search.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Search {
    /// The sample every narrowed design is stressed on.
    pub sample: String,
    /// Outer values (n) in the sample, if the pipeline has an outer input.
    pub outer: Vec<f64>,
    /// Whether the original meets its declared accuracy on the sample.
    pub original_holds: bool,
    /// Narrowed (or widened) designs elaborated and stressed.
    pub designs: u64,
    /// One per adjustable format, in file order (top first).
    pub knobs: Vec<Knob>,
    /// Every format at its narrowest at once, when any can go.
    pub together: Option<Together>,
}

/// The design with every format at its narrowest at once.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Together {
    /// Whether it still meets the target with no more violations than the original.
    pub holds: bool,
    /// Each declared figure it measures (or why it did not elaborate, with NaN).
    pub accuracy: Vec<(String, f64)>,
    /// Its range, fixed-point, monotonicity and overflow violations on the sample.
    pub violations: u64,
}

/// The format field a component declares, if it declares one that sets a width and rounds to
/// it (slices and concatenations only reinterpret bits, so they are not searched).
fn declared_format(c: &mut ComponentDesc) -> Option<&mut Format> {
    match c {
        ComponentDesc::Const(d) => Some(&mut d.format),
        ComponentDesc::Rom(d) => Some(&mut d.format),
        ComponentDesc::Mul(d) => Some(&mut d.format),
        ComponentDesc::Add(d) => Some(&mut d.format),
        ComponentDesc::Sat(d) => Some(&mut d.format),
        ComponentDesc::Reg(d) => d.format.as_mut(),
        ComponentDesc::Shift(d) => d.format.as_mut(),
        _ => None,
    }
}

/// The format a member declares in its file's description.
fn member_format<'d>(desc: &'d mut PipelineDesc, m: &Member) -> Option<&'d mut Format> {
    if m.input {
        desc.inputs
            .iter_mut()
            .find(|i| i.name == m.name)
            .map(|i| &mut i.format)
    } else {
        desc.components
            .iter_mut()
            .find(|c| c.name() == m.name)
            .and_then(declared_format)
    }
}

/// A format with `frac` fewer fraction bits and `int` fewer integer bits (negative: more).
fn narrowed(f: Format, frac: i32, int: i32) -> Option<Format> {
    let width = f.width as i64 - frac as i64 - int as i64;
    let width = u32::try_from(width).ok()?;
    Format::new(f.signed, width, f.frac - frac).ok()
}

/// A hierarchical name split into its instance prefix (`exp2.`) and its own name.
fn split_name(name: &str) -> (&str, &str) {
    match name.rfind('.') {
        Some(dot) => (&name[..=dot], &name[dot + 1..]),
        None => ("", name),
    }
}

/// The adjustable formats of `spec`, grouped.
fn knobs(spec: &str, swaps: &[InstanceSwap], net: &Netlist) -> Result<Vec<Vec<Member>>> {
    let mut units: Vec<(String, PipelineDesc)> = Vec::new();
    netlist::load_swapped_edited(spec, swaps, &mut |prefix, desc| {
        units.push((prefix.to_string(), desc.clone()))
    })?;
    let mut members: Vec<Member> = Vec::new();
    for (prefix, desc) in &mut units {
        if !prefix.is_empty() {
            for input in &desc.inputs {
                members.push(Member {
                    prefix: prefix.clone(),
                    name: input.name.clone(),
                    input: true,
                });
            }
        }
        for c in desc.components.iter_mut() {
            let name = c.name().to_string();
            if declared_format(c).is_some() {
                members.push(Member {
                    prefix: prefix.clone(),
                    name,
                    input: false,
                });
            }
        }
    }
    let find = |prefix: &str, name: &str, input: bool| {
        members
            .iter()
            .position(|m| m.prefix == prefix && m.name == name && m.input == input)
    };
    let mut group: Vec<usize> = (0..members.len()).collect();
    fn root(group: &mut [usize], mut i: usize) -> usize {
        while group[i] != i {
            group[i] = group[group[i]];
            i = group[i];
        }
        i
    }
    let union = |group: &mut Vec<usize>, a: usize, b: usize| {
        let (ra, rb) = (root(group, a), root(group, b));
        group[ra.max(rb)] = ra.min(rb);
    };
    // The data inputs of a multiplexer share one format.
    for (prefix, desc) in &units {
        for c in &desc.components {
            if let ComponentDesc::Mux(m) = c {
                let tied: Vec<usize> = m
                    .inputs
                    .iter()
                    .filter_map(|s| find(prefix, s.split('.').next().unwrap_or(s), false))
                    .collect();
                for w in tied.windows(2) {
                    union(&mut group, w[0], w[1]);
                }
            }
        }
    }
    // The declared formats a signal's format comes from, through registers and multiplexers
    // that inherit it; `None` when it comes from a pipeline input.
    let sources = |signal: u32| -> Option<Vec<usize>> {
        let mut found = Vec::new();
        let mut todo = vec![signal];
        let mut seen = std::collections::HashSet::new();
        while let Some(s) = todo.pop() {
            if !seen.insert(s) {
                continue;
            }
            match net.signals[s as usize].driver {
                Driver::Input(_) | Driver::InValid => return None,
                Driver::Node(n) => {
                    let node = &net.nodes[n];
                    let (prefix, name) = split_name(&node.name);
                    if let Some(j) = find(prefix, name, false) {
                        found.push(j);
                    } else if node.kind.is_register() {
                        todo.push(node.inputs[0]);
                    } else if matches!(node.kind, Kind::Mux(_)) {
                        todo.extend(&node.inputs[1..]);
                    }
                }
            }
        }
        Some(found)
    };
    // An instance input has the format of what drives it.
    // Members not searched: the interface and thresholds.
    let mut interface = vec![false; members.len()];
    for (i, m) in members.iter().enumerate().filter(|(_, m)| m.input) {
        let alias = format!("{}{}", m.prefix, m.name);
        let Some(a) = net.aliases.iter().find(|a| a.name == alias) else {
            continue;
        };
        match sources(a.signal) {
            None => interface[i] = true,
            Some(found) => {
                for j in found {
                    union(&mut group, i, j);
                }
            }
        }
    }
    // What drives a pipeline output has the output's declared format: the interface.
    for port in &net.outputs {
        for j in sources(port.signal).unwrap_or_default() {
            interface[j] = true;
        }
    }
    // A constant read only by comparators is a threshold: comparators compare exact values,
    // so its format sets which value it holds, not the width of any hardware. An integer
    // constant (an offset, 0, 1) is exact in any format that holds it: no precision to search.
    for node in &net.nodes {
        let Kind::Const(c) = &node.kind else {
            continue;
        };
        let readers: Vec<&Kind> = net
            .nodes
            .iter()
            .filter(|n| n.inputs.contains(&node.output))
            .map(|n| &n.kind)
            .collect();
        let threshold = !readers.is_empty() && readers.iter().all(|k| matches!(k, Kind::Cmp(_)));
        if threshold || c.format.real_of(c.code).fract() == 0.0 {
            let (prefix, name) = split_name(&node.name);
            if let Some(j) = find(prefix, name, false) {
                interface[j] = true;
            }
        }
    }
    let mut groups: Vec<Vec<Member>> = Vec::new();
    let mut roots: Vec<usize> = Vec::new();
    for (i, member) in members.iter().enumerate() {
        let r = root(&mut group, i);
        match roots.iter().position(|&x| x == r) {
            Some(g) => groups[g].push(member.clone()),
            None => {
                roots.push(r);
                groups.push(vec![member.clone()]);
            }
        }
    }
    let tied_to_interface: Vec<bool> = roots
        .iter()
        .map(|&r| (0..members.len()).any(|i| interface[i] && root(&mut group, i) == r))
        .collect();
    Ok(groups
        .into_iter()
        .zip(tied_to_interface)
        .filter(|(_, tied)| !tied)
        .map(|(g, _)| g)
        .collect())
}

/// What one design stressed on the sample gave.
enum Trial {
    /// It elaborated and was stressed.
    Ran(Box<Report>),
    /// It did not elaborate, or a format left glint's limits.
    Invalid(String),
}

/// The search's fixed parts.
struct Searcher<'a> {
    spec: &'a str,
    backend: &'a dyn Backend,
    options: Options,
    designs: u64,
}

impl Searcher<'_> {
    /// The design with every member of `knob` narrowed by (`frac`, `int`) bits, stressed.
    fn trial(&mut self, knob: &[Member], frac: i32, int: i32) -> Result<Trial> {
        self.trial_all(&[(knob, frac, int)])
    }

    /// The design with several knobs narrowed at once, stressed.
    fn trial_all(&mut self, edits: &[(&[Member], i32, i32)]) -> Result<Trial> {
        crate::interrupt::check()?;
        let mut invalid: Option<String> = None;
        let loaded =
            netlist::load_swapped_edited(self.spec, &self.options.swaps, &mut |prefix, desc| {
                for &(knob, frac, int) in edits {
                    for m in knob.iter().filter(|m| m.prefix == prefix) {
                        let Some(f) = member_format(desc, m) else {
                            continue;
                        };
                        match narrowed(*f, frac, int) {
                            Some(n) => *f = n,
                            None => {
                                invalid = Some(format!(
                                    "{} ({f}) has no {} bit to spare",
                                    m.label(),
                                    if frac > 0 { "fraction" } else { "integer" }
                                ))
                            }
                        }
                    }
                }
            });
        if let Some(why) = invalid {
            return Ok(Trial::Invalid(why));
        }
        let net = match loaded {
            Ok(net) => net,
            Err(e) => return Ok(Trial::Invalid(e.to_string())),
        };
        self.designs += 1;
        match check(&net, self.backend, &self.options, None) {
            Ok(report) => Ok(Trial::Ran(Box::new(report))),
            Err(e) if crate::interrupt::requested() => Err(e),
            Err(e) => Ok(Trial::Invalid(e.to_string())),
        }
    }
}

/// Whether a trial meets the target with no more violations than the original.
fn meets(trial: &Trial, original: &Report) -> bool {
    match trial {
        Trial::Ran(r) => {
            r.accuracy.iter().all(|a| a.holds)
                && r.counts()
                    .iter()
                    .zip(original.counts())
                    .all(|(&a, b)| a <= b)
        }
        Trial::Invalid(_) => false,
    }
}

/// The sample's outer values: edges, the original's worst slices, a geometric spread.
fn sample_outer(net: &Netlist, report: &Report) -> Option<Vec<f64>> {
    let reference = net.reference.as_ref()?;
    let port = &net.inputs[*reference.args.get(1)?];
    let lsb = port.format.lsb();
    let lo = (port.min / lsb).ceil() as i64;
    let hi = (port.max / lsb).floor() as i64;
    let mut ints = vec![lo, (lo + 1).min(hi), hi];
    let span = (hi - lo) as f64;
    for k in 0..=12 {
        ints.push(lo + span.powf(k as f64 / 12.0).round() as i64);
    }
    ints.extend(
        report
            .worst_outer
            .iter()
            .take(WORST_SAMPLED)
            .map(|&v| (v / lsb).round() as i64),
    );
    ints.retain(|&i| (lo..=hi).contains(&i));
    ints.sort_unstable();
    ints.dedup();
    Some(ints.into_iter().map(|i| i as f64 * lsb).collect())
}

/// Searches the smallest widths of `spec` (elaborated as `net`, stressed as `original`).
pub fn search(
    spec: &str,
    net: &Netlist,
    backend: &dyn Backend,
    original: &Report,
    options: &Options,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Search> {
    let outer = options
        .widths_outer
        .clone()
        .or_else(|| sample_outer(net, original));
    let mut searcher = Searcher {
        spec,
        backend,
        options: Options {
            outer: outer.clone(),
            widths: false,
            ..options.clone()
        },
        designs: 0,
    };
    let groups = knobs(spec, &options.swaps, net)?;
    let base = match searcher.trial(&[], 0, 0)? {
        Trial::Ran(r) => r,
        Trial::Invalid(why) => return Err(crate::error::Error::new(why)),
    };
    let original_holds = base.accuracy.iter().all(|a| a.holds);
    let mut found = Vec::new();
    for group in &groups {
        let label: Vec<String> = group.iter().map(Member::label).collect();
        if let Some(bar) = progress {
            bar.set_message(label.join(", "));
            bar.inc(1);
        }
        let declared = {
            let mut f = None;
            let _ = netlist::load_swapped_edited(spec, &options.swaps, &mut |prefix, desc| {
                if let Some(m) = group.iter().find(|m| m.prefix == prefix) {
                    if f.is_none() {
                        f = member_format(desc, m).map(|f| *f);
                    }
                }
            });
            f.expect("a member declares its format")
        };
        let mut knob = Knob {
            members: label,
            format: declared.to_string(),
            frac: declared.frac,
            int: declared.int_bits(),
            min_frac: declared.frac,
            narrowest_frac: declared.to_string(),
            min_int: declared.int_bits(),
            narrowest_int: declared.to_string(),
            wasted_bits: 0,
            missing_frac: None,
            missing_int: None,
            note: None,
        };
        if original_holds {
            for direction in [(1, 0), (0, 1)] {
                let mut k = 1;
                loop {
                    let (frac, int) = (direction.0 * k, direction.1 * k);
                    let trial = searcher.trial(group, frac, int)?;
                    if !meets(&trial, &base) {
                        if let (Trial::Invalid(why), 1, None) = (&trial, k, &knob.note) {
                            knob.note = Some(why.clone());
                        }
                        break;
                    }
                    let narrow = narrowed(declared, frac, int).expect("it elaborated");
                    if frac > 0 {
                        knob.min_frac = narrow.frac;
                        knob.narrowest_frac = narrow.to_string();
                    } else {
                        knob.min_int = narrow.int_bits();
                        knob.narrowest_int = narrow.to_string();
                    }
                    k += 1;
                }
            }
            knob.wasted_bits = (knob.frac - knob.min_frac) + (knob.int - knob.min_int);
        } else {
            for k in 1..=MORE_FRAC {
                if meets(&searcher.trial(group, -k, 0)?, &base) {
                    knob.missing_frac = Some(k);
                    break;
                }
            }
            for k in 1..=MORE_INT {
                if meets(&searcher.trial(group, 0, -k)?, &base) {
                    knob.missing_int = Some(k);
                    break;
                }
            }
        }
        found.push(knob);
    }
    // Every narrowing at once: the savings need not add up.
    let together = if original_holds && found.iter().any(|k| k.wasted_bits > 0) {
        let edits: Vec<(&[Member], i32, i32)> = groups
            .iter()
            .zip(&found)
            .map(|(g, k)| {
                let frac = k.frac - k.min_frac;
                // Each direction alone may leave one bit; both at once no fewer than one.
                let width = k.frac + k.int;
                let int = (k.int - k.min_int).min(width - frac - 1).max(0);
                (g.as_slice(), frac, int)
            })
            .collect();
        Some(match searcher.trial_all(&edits)? {
            Trial::Ran(r) => Together {
                holds: meets(&Trial::Ran(r.clone()), &base),
                accuracy: r
                    .accuracy
                    .iter()
                    .map(|a| (a.figure.clone(), a.measured))
                    .collect(),
                violations: r.counts().iter().sum(),
            },
            Trial::Invalid(why) => Together {
                holds: false,
                accuracy: vec![(why, f64::NAN)],
                violations: 0,
            },
        })
    } else {
        None
    };
    Ok(Search {
        sample: base.plan.clone(),
        outer: outer.unwrap_or_default(),
        original_holds,
        designs: searcher.designs,
        knobs: found,
        together,
    })
}

/// Number of adjustable formats of `spec` (for a progress bar).
pub fn count(spec: &str, swaps: &[InstanceSwap], net: &Netlist) -> Result<u64> {
    Ok(knobs(spec, swaps, net)?.len() as u64)
}
