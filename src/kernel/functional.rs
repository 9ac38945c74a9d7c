//! The functional evaluator: the kernel's straight-line ops for one input row with every
//! register turned into a wire, so only the logic that reaches the outputs runs, once per row.
//! It computes the bits a feed-forward pipeline delivers for each valid input, without
//! simulating cycles: the speed ceiling the cycle kernel is measured against.

use super::op::{self, MisfitCounters, Op, Word};
use super::word::Elem;
use super::Isa;
use crate::component::Primitive;
use crate::netlist::{Driver, Netlist};

/// Rows evaluated together (one lane each).
pub const LANES: usize = 64;

/// A netlist's outputs as a function of its inputs.
#[derive(Clone, Debug)]
pub struct Functional {
    signals: usize,
    inputs: Vec<(u32, u64)>,
    in_valid: u32,
    outputs: Vec<u32>,
    consts: Vec<(u32, u64)>,
    ops: Vec<Op>,
    /// `ops` are compiled for `u32` lane words.
    narrow: bool,
    args: Vec<u32>,
}

impl Functional {
    /// The function, or `None` when registers feed back into themselves (the outputs then
    /// depend on history, not only on the row).
    pub fn new(net: &Netlist) -> Option<Functional> {
        // A register is a wire from d to q: follow chains of registers to the driving logic.
        let resolve = |mut s: u32| -> Option<u32> {
            for _ in 0..=net.registers.len() {
                match net.signals[s as usize].driver {
                    Driver::Node(n) if net.nodes[n].kind.is_register() => {
                        s = net.nodes[n].inputs[0]
                    }
                    _ => return Some(s),
                }
            }
            None
        };
        let outputs: Vec<u32> = net
            .outputs
            .iter()
            .map(|p| resolve(p.signal))
            .collect::<Option<_>>()?;
        // Depth-first from the outputs; a node met again while open is a loop.
        let mut state = vec![0u8; net.nodes.len()]; // 0 new, 1 open, 2 done
        let mut order = Vec::new();
        let mut stack: Vec<(usize, bool)> = Vec::new();
        for &o in &outputs {
            if let Driver::Node(n) = net.signals[o as usize].driver {
                stack.push((n, false));
            }
        }
        while let Some((n, expanded)) = stack.pop() {
            if expanded {
                state[n] = 2;
                order.push(n);
                continue;
            }
            match state[n] {
                2 => continue,
                1 => return None,
                _ => {}
            }
            state[n] = 1;
            stack.push((n, true));
            for &s in &net.nodes[n].inputs {
                if let Driver::Node(m) = net.signals[resolve(s)? as usize].driver {
                    match state[m] {
                        0 => stack.push((m, false)),
                        1 => return None,
                        _ => {}
                    }
                }
            }
        }
        let mut consts = Vec::new();
        let mut constants = vec![None; net.signals.len()];
        for node in &net.nodes {
            if let Primitive::Const(c) = &node.kind {
                constants[node.output as usize] = Some(c.code);
            }
        }
        let misfits = crate::netlist::ranges::can_misfit(net);
        let formats: Vec<crate::format::Format> = net.signals.iter().map(|s| s.format).collect();
        let compile_all = |bits: u32| {
            let mut ops = Vec::new();
            let mut args = Vec::new();
            for &n in &order {
                let node = &net.nodes[n];
                if matches!(node.kind, Primitive::Const(_)) {
                    continue;
                }
                let inputs: Vec<u32> = node
                    .inputs
                    .iter()
                    .map(|&s| resolve(s).expect("resolved above"))
                    .collect();
                let c = op::Compile {
                    y: node.output,
                    counter: None,
                    may_misfit: misfits[n],
                    constants: &constants,
                    formats: &formats,
                    bits,
                };
                ops.push(op::compile(&node.kind, &inputs, c, &mut args));
            }
            (ops, args)
        };
        for &n in &order {
            if let Primitive::Const(c) = &net.nodes[n].kind {
                consts.push((net.nodes[n].output, c.code));
            }
        }
        let (wide_ops, wide_args) = compile_all(64);
        let (ops, args, narrow) = if formats.iter().all(|f| f.width <= 32) {
            let (narrow_ops, narrow_args) = compile_all(32);
            let same = narrow_ops
                .iter()
                .zip(&wide_ops)
                .all(|(n, w)| n.is_wide() == w.is_wide());
            if same {
                (narrow_ops, narrow_args, true)
            } else {
                (wide_ops, wide_args, false)
            }
        } else {
            (wide_ops, wide_args, false)
        };
        Some(Functional {
            signals: net.signals.len(),
            inputs: net
                .inputs
                .iter()
                .map(|p| (p.signal, p.format.mask()))
                .collect(),
            in_valid: net.in_valid,
            outputs,
            consts,
            ops,
            narrow,
            args,
        })
    }

    /// Number of ops evaluated per row.
    pub fn ops(&self) -> usize {
        self.ops.len()
    }

    /// The output codes of every row of `codes` (`rows × inputs`, row-major), appended to
    /// `out` (`rows × outputs`), with the widest vector instructions this CPU has.
    pub fn eval_rows(&self, codes: &[u64], out: &mut Vec<u64>) {
        #[cfg(target_arch = "x86_64")]
        match Isa::Auto.resolve() {
            // SAFETY: `resolve` picks only instruction sets this CPU has.
            Isa::Avx512 => return unsafe { self.eval_rows_avx512(codes, out) },
            // SAFETY: as above.
            Isa::Avx2 => return unsafe { self.eval_rows_avx2(codes, out) },
            _ => {}
        }
        self.eval_rows_body(codes, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw,avx2,bmi1,bmi2,popcnt,lzcnt")]
    fn eval_rows_avx512(&self, codes: &[u64], out: &mut Vec<u64>) {
        self.eval_rows_body(codes, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,popcnt,lzcnt")]
    fn eval_rows_avx2(&self, codes: &[u64], out: &mut Vec<u64>) {
        self.eval_rows_body(codes, out)
    }

    #[inline(always)]
    fn eval_rows_body(&self, codes: &[u64], out: &mut Vec<u64>) {
        if self.narrow {
            self.eval_rows_in::<u32>(codes, out)
        } else {
            self.eval_rows_in::<u64>(codes, out)
        }
    }

    #[inline(always)]
    fn eval_rows_in<E: Elem>(&self, codes: &[u64], out: &mut Vec<u64>) {
        let width = self.inputs.len();
        let mut values: Vec<Word<E, LANES>> = vec![[E::ZERO; LANES]; self.signals];
        for &(signal, code) in &self.consts {
            values[signal as usize] = [E::of(code); LANES];
        }
        values[self.in_valid as usize] = [E::of(1); LANES];
        let mut no_counters: [Word<E, LANES>; 0] = [];
        let mut no_totals: [[u64; LANES]; 0] = [];
        let rows = codes.len().checked_div(width).unwrap_or(0);
        for start in (0..rows).step_by(LANES) {
            let lanes = (rows - start).min(LANES);
            for l in 0..lanes {
                let row = &codes[(start + l) * width..(start + l + 1) * width];
                for (&(signal, mask), &code) in self.inputs.iter().zip(row) {
                    values[signal as usize][l] = E::of(code & mask);
                }
            }
            let mut misfits = MisfitCounters {
                held: &mut no_counters,
                total: &mut no_totals,
                dt: 0,
            };
            for op in &self.ops {
                op.eval(&mut values, &self.args, &mut misfits);
            }
            let values = &values;
            out.extend((0..lanes).flat_map(|lane| {
                self.outputs
                    .iter()
                    .map(move |&o| values[o as usize][lane].get())
            }));
        }
    }
}
