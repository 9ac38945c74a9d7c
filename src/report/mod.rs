//! Area, latency and timing of an elaborated netlist, from the cost model in [`cost`]: what
//! `glint report` prints. Everything here reads the netlist and nothing else.
//!
//! - Area: each component's NAND2 equivalents and ROM bits, and their totals.
//! - Latency: the registers on the shortest path from `in_valid` to `out_valid`, which is the
//!   number of cycles after which the simulator sees each result.
//! - Timing: each register's arrival time (the longest combinational path into its D and
//!   enable inputs, in gate delays, components' delays added along the levelised logic);
//!   registers are grouped into stages by their distance in registers from the inputs; the
//!   slowest stage is the critical path, and the clock period is its depth plus the register
//!   overhead, times the gate delay.

pub mod table2d;
pub mod yosys;

use crate::component::Primitive;
use crate::cost::{self, Cost, Operand};
use crate::format::Format;
use crate::netlist::{Netlist, NodeId, SignalId};
use std::collections::VecDeque;

/// Default delay of one gate level: about one fan-out-of-4 gate delay in a 90–130 nm CMOS
/// process (FO4 ≈ 0.5 ns per µm of feature size).
pub const DEFAULT_GATE_DELAY_PS: f64 = 50.0;

/// One component's line of the report.
#[derive(Clone, Debug)]
pub struct ComponentReport {
    /// The node.
    pub node: NodeId,
    /// Hierarchical name.
    pub name: String,
    /// Kind as written in RON.
    pub kind: &'static str,
    /// Its formats, e.g. `u10.0 * s4.16 -> s4.12`.
    pub formats: String,
    /// What the cost model says.
    pub cost: Cost,
    /// Gate delays from the start of its stage to its output.
    pub arrival: u32,
}

/// A register stage: the logic that feeds the registers a given number of registers away from
/// the inputs (or, for the last, the outputs after the last registers).
#[derive(Clone, Debug)]
pub struct Stage {
    /// What the stage ends in: `registers at rank k` or `outputs`.
    pub label: String,
    /// Registers the stage ends in.
    pub registers: Vec<String>,
    /// Its depth in gate delays (longest path into an endpoint).
    pub depth: u32,
    /// That path: the start (an input, a register or a constant), the components, the end.
    pub path: Vec<String>,
}

/// Everything `glint report` says about one pipeline.
#[derive(Clone, Debug)]
pub struct Report {
    /// Pipeline name.
    pub pipeline: String,
    /// Where it came from.
    pub file: String,
    /// One line per component, in netlist order.
    pub components: Vec<ComponentReport>,
    /// Total area in NAND2 equivalents, ROM storage excluded.
    pub gates: f64,
    /// Of which ROM address decoding.
    pub rom_decode_gates: f64,
    /// Of which flip-flops (and their enables).
    pub register_gates: f64,
    /// ROM storage in bits.
    pub rom_bits: u64,
    /// Register bits.
    pub flip_flops: u64,
    /// Register components.
    pub registers: usize,
    /// Registers on the shortest path from `in_valid` to `out_valid`, if there is one.
    pub latency: Option<u32>,
    /// Registers on the shortest path from any input port to each output port.
    pub data_latency: Vec<(String, Option<u32>)>,
    /// The stages, in order.
    pub stages: Vec<Stage>,
    /// Index in `stages` of the slowest, if any stage has logic.
    pub critical: Option<usize>,
    /// Delay of one gate level, in picoseconds.
    pub gate_delay_ps: f64,
}

impl Report {
    /// The slowest stage's depth in gate delays.
    pub fn critical_path_gates(&self) -> u32 {
        self.critical.map_or(0, |i| self.stages[i].depth)
    }

    /// Clock period: the critical path plus the register overhead, in picoseconds.
    pub fn clock_period_ps(&self) -> f64 {
        (self.critical_path_gates() + cost::REGISTER_OVERHEAD) as f64 * self.gate_delay_ps
    }

    /// The clock rate that follows, in MHz.
    pub fn clock_mhz(&self) -> f64 {
        1e6 / self.clock_period_ps()
    }

    /// Gates outside ROMs: what is compared with Yosys, which gets the ROMs as modules of
    /// their own.
    pub fn logic_gates(&self) -> f64 {
        self.gates - self.rom_decode_gates
    }
}

/// Formats of a component, for the report.
fn formats(net: &Netlist, n: NodeId) -> String {
    let node = &net.nodes[n];
    let inputs: Vec<Format> = node
        .inputs
        .iter()
        .map(|&s| net.signals[s as usize].format)
        .collect();
    node.kind.component().summary(&inputs)
}

/// Shortest distance in registers from `sources` to every signal (`None`: unreachable).
fn register_distance(net: &Netlist, sources: &[SignalId]) -> Vec<Option<u32>> {
    let mut readers: Vec<Vec<NodeId>> = vec![Vec::new(); net.signals.len()];
    for (n, node) in net.nodes.iter().enumerate() {
        for &s in &node.inputs {
            readers[s as usize].push(n);
        }
    }
    let mut dist: Vec<Option<u32>> = vec![None; net.signals.len()];
    let mut queue = VecDeque::new();
    for &s in sources {
        dist[s as usize] = Some(0);
        queue.push_back(s);
    }
    // 0-1 breadth-first search: combinational edges cost 0, registers 1.
    while let Some(s) = queue.pop_front() {
        let d = dist[s as usize].expect("queued signals have a distance");
        for &n in &readers[s as usize] {
            let node = &net.nodes[n];
            let step = u32::from(node.kind.is_register());
            let out = node.output as usize;
            if dist[out].is_none_or(|old| d + step < old) {
                dist[out] = Some(d + step);
                if step == 0 {
                    queue.push_front(node.output);
                } else {
                    queue.push_back(node.output);
                }
            }
        }
    }
    dist
}

/// The cost of one node of `net`.
pub fn node_cost(net: &Netlist, n: NodeId) -> Cost {
    let node = &net.nodes[n];
    let ins: Vec<Operand> = node
        .inputs
        .iter()
        .map(|&signal| Operand {
            signal,
            format: net.signals[signal as usize].format,
            constant: match net.driver_node(signal).map(|n| &n.kind) {
                Some(Primitive::Const(c)) => Some(c.code),
                _ => None,
            },
        })
        .collect();
    node.kind.component().cost(&ins)
}

/// The report of `net` with gates of `gate_delay_ps` picoseconds.
pub fn report(net: &Netlist, gate_delay_ps: f64) -> Report {
    let costs: Vec<Cost> = (0..net.nodes.len()).map(|n| node_cost(net, n)).collect();
    // Arrival time of every signal; registers, inputs and constants start paths at 0.
    let mut arrival = vec![0u32; net.signals.len()];
    let mut from: Vec<Option<SignalId>> = vec![None; net.signals.len()];
    for &n in &net.comb_order {
        let node = &net.nodes[n];
        let latest = node
            .inputs
            .iter()
            .copied()
            .max_by_key(|&s| (arrival[s as usize], std::cmp::Reverse(s)));
        let start = latest.map_or(0, |s| arrival[s as usize]);
        arrival[node.output as usize] = start + costs[n].delay;
        from[node.output as usize] = latest;
    }
    let path_to = |end: SignalId| -> Vec<String> {
        let mut path = vec![net.signals[end as usize].name.clone()];
        let mut at = end;
        while let Some(prev) = from[at as usize] {
            path.push(net.signals[prev as usize].name.clone());
            at = prev;
        }
        path.reverse();
        path
    };
    // A register's stage is its distance in registers from the inputs (constants start
    // nothing: a multiplexer of constants belongs to the stage of its select).
    let mut sources: Vec<SignalId> = vec![net.in_valid];
    sources.extend(net.inputs.iter().map(|p| p.signal));
    let rank = register_distance(net, &sources);
    // Each register: its stage (rank of its output) and the path into it.
    let mut stages: Vec<Stage> = Vec::new();
    let mut by_rank: std::collections::BTreeMap<u32, (Vec<String>, u32, Vec<String>)> =
        std::collections::BTreeMap::new();
    let mut unranked: (Vec<String>, u32, Vec<String>) = (Vec::new(), 0, Vec::new());
    for &r in &net.registers {
        let node = &net.nodes[r];
        let Primitive::Reg(reg) = &node.kind else {
            unreachable!("registers are Reg nodes")
        };
        let mut ends = vec![(
            arrival[node.inputs[0] as usize]
                + if reg.has_enable {
                    cost::ENABLE_DELAY
                } else {
                    0
                },
            node.inputs[0],
        )];
        if reg.has_enable {
            ends.push((
                arrival[node.inputs[1] as usize] + cost::ENABLE_DELAY,
                node.inputs[1],
            ));
        }
        let &(depth, via) = ends
            .iter()
            .max_by_key(|(d, s)| (*d, std::cmp::Reverse(*s)))
            .expect("a D input");
        let entry = match rank[node.output as usize] {
            Some(k) => by_rank.entry(k).or_default(),
            None => &mut unranked,
        };
        entry.0.push(node.name.clone());
        if depth > entry.1 || entry.2.is_empty() {
            entry.1 = depth;
            let mut path = path_to(via);
            path.push(node.name.clone());
            entry.2 = path;
        }
    }
    for (k, (registers, depth, path)) in by_rank {
        stages.push(Stage {
            label: format!("stage {k}"),
            registers,
            depth,
            path,
        });
    }
    if !unranked.0.is_empty() {
        stages.push(Stage {
            label: "registers not fed from the inputs".into(),
            registers: unranked.0,
            depth: unranked.1,
            path: unranked.2,
        });
    }
    let mut outputs: Vec<SignalId> = net.outputs.iter().map(|p| p.signal).collect();
    outputs.push(net.out_valid);
    if let Some(&end) = outputs
        .iter()
        .max_by_key(|&&s| (arrival[s as usize], std::cmp::Reverse(s)))
    {
        if arrival[end as usize] > 0 || net.registers.is_empty() {
            stages.push(Stage {
                label: "outputs".into(),
                registers: Vec::new(),
                depth: arrival[end as usize],
                path: path_to(end),
            });
        }
    }
    let critical = stages
        .iter()
        .enumerate()
        .max_by_key(|(i, s)| (s.depth, std::cmp::Reverse(*i)))
        .map(|(i, _)| i);
    let from_valid = register_distance(net, &[net.in_valid]);
    let from_inputs = register_distance(
        net,
        &net.inputs.iter().map(|p| p.signal).collect::<Vec<_>>(),
    );
    let components: Vec<ComponentReport> = net
        .nodes
        .iter()
        .enumerate()
        .map(|(n, node)| ComponentReport {
            node: n,
            name: node.name.clone(),
            kind: node.kind.name(),
            formats: formats(net, n),
            cost: costs[n].clone(),
            arrival: if node.kind.is_register() {
                0
            } else {
                arrival[node.output as usize]
            },
        })
        .collect();
    let sum = |pick: &dyn Fn(&ComponentReport) -> bool| -> f64 {
        components
            .iter()
            .filter(|c| pick(c))
            .fold(0.0, |total, c| total + c.cost.gates)
    };
    Report {
        pipeline: net.name.clone(),
        file: net.file.clone(),
        gates: sum(&|_| true),
        rom_decode_gates: sum(&|c| c.kind == "Rom"),
        register_gates: sum(&|c| c.kind == "Reg"),
        components,
        rom_bits: net.rom_bits(),
        flip_flops: net.flip_flops(),
        registers: net.registers.len(),
        latency: from_valid[net.out_valid as usize],
        data_latency: net
            .outputs
            .iter()
            .map(|p| (p.name.clone(), from_inputs[p.signal as usize]))
            .collect(),
        stages,
        critical,
        gate_delay_ps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cost of the one component `y` of a pipeline with these inputs and components.
    fn cost_of(inputs: &[(&str, &str)], components: &str) -> Cost {
        // A folder of its own a call (the tests run in parallel), removed once loaded.
        static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("glint-cost-{}-{call}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let inputs: Vec<String> = inputs
            .iter()
            .map(|(n, f)| format!("(name: \"{n}\", format: \"{f}\")"))
            .collect();
        let text = format!(
            "Pipeline(name: \"t\", inputs: [{}], outputs: [], out_valid: \"in_valid\", components: [{components}])",
            inputs.join(", ")
        );
        let file = dir.join("t.ron");
        std::fs::write(&file, text).unwrap();
        let net = crate::netlist::load(file.to_str().unwrap()).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let n = net.nodes.iter().position(|n| n.name == "y").unwrap();
        node_cost(&net, n)
    }

    #[test]
    fn formulas_give_their_numbers() {
        let u8s = [("a", "u8.0"), ("b", "u8.0")];
        // Ripple carry: 7 full adders and a half adder; 2 levels per bit.
        let add = cost_of(
            &u8s,
            r#"Add(name: "y", a: "a", b: "b", format: "u8.0", round: Truncate, overflow: Wrap)"#,
        );
        assert_eq!((add.gates, add.delay), (7.0 * 9.0 + 4.5, 16));
        // 8×8 array: 64 partial products, 15 columns: 64 × 1.5 + (64 − 7.5) × 9.
        let mul = cost_of(
            &u8s,
            r#"Mul(name: "y", a: "a", b: "b", format: "u16.0", round: Truncate, overflow: Wrap)"#,
        );
        assert_eq!((mul.gates, mul.delay), (604.5, 28));
        // A signed factor adds a correction subtraction as wide as the other factor.
        let mixed = cost_of(
            &[("a", "u8.0"), ("b", "s8.0")],
            r#"Mul(name: "y", a: "a", b: "b", format: "s17.0", round: Truncate, overflow: Wrap)"#,
        );
        assert_eq!(mixed.gates, 604.5 + 8.0 * 10.5);
        let reg = cost_of(
            &[("a", "u16.0")],
            r#"Reg(name: "y", d: "a", en: "in_valid")"#,
        );
        assert_eq!(reg.gates, 16.0 * 7.0);
        let plain = cost_of(&[("a", "u16.0")], r#"Reg(name: "y", d: "a")"#);
        assert_eq!(plain.gates, 16.0 * 4.0);
        let cmp = cost_of(
            &[("a", "s16.0"), ("b", "s16.0")],
            r#"Cmp(name: "y", op: Gt, a: "a", b: "b")"#,
        );
        assert_eq!(cmp.gates, 16.0 * 6.5);
        // x > -0.5 is x >= -0.5 + 2^-12: every bit matters.
        let k = cost_of(
            &[("a", "s4.12")],
            r#"Const(name: "k", format: "s4.12", value: -0.5), Cmp(name: "y", op: Gt, a: "a", b: "k")"#,
        );
        assert_eq!(k.gates, 16.0 * 1.25);
        // x >= -4 is decided by the top 3 bits.
        let k = cost_of(
            &[("a", "s4.12")],
            r#"Const(name: "k", format: "s4.12", value: -4.0), Cmp(name: "y", op: Ge, a: "a", b: "k")"#,
        );
        assert_eq!(k.gates, 2.0 * 1.25);
        let pri = cost_of(
            &[("r", "u5.0")],
            r#"Slice(name: "r0", a: "r", hi: 0, lo: 0), Priority(name: "y", inputs: ["r0", "r0", "r0", "r0", "r0"])"#,
        );
        assert_eq!((pri.gates, pri.delay), (12.0, 5));
        // Saturating s32 to s16: 17 high bits compared both ways, 16 bits clamped.
        let sat = cost_of(
            &[("a", "s32.0")],
            r#"Sat(name: "y", a: "a", format: "s16.0")"#,
        );
        assert_eq!(sat.gates, 2.0 * 1.5 * 17.0 + 1.5 * 16.0);
        // A narrowing that cannot overflow is wiring.
        let wide = cost_of(
            &[("a", "s8.0")],
            r#"Sat(name: "y", a: "a", format: "s16.0")"#,
        );
        assert_eq!(wide.gates, 0.0);
        let rom = cost_of(
            &[("a", "u9.0")],
            r#"Rom(name: "y", addr: "a", format: "s4.12", contents: Values([0.5, 0.25, 0.125]))"#,
        );
        // 3 words from 2 address bits (7 more gate every word line): 1.5 · (3 + 4 + 7) + 0.5 · 2.
        assert_eq!((rom.gates, rom.rom_bits), (1.5 * 14.0 + 1.0, 48));
        let barrel = cost_of(
            &[("a", "u16.0"), ("k", "u3.0")],
            r#"Shift(name: "y", a: "a", dir: Left, amount: "k", format: "u16.0")"#,
        );
        assert_eq!((barrel.gates, barrel.delay), (2.9 * 16.0 * 3.0, 4));
    }
}
