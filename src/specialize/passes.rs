//! One pass of the rewrite over a draft of an elaborated netlist, its decisions taken from that
//! netlist's interval analysis under the ports' declared ranges.

use super::draft::{Draft, DraftNode, Src};
use super::{csd, Notes};
use crate::component::{
    add::AddOp, cmp::CmpOp, priority::bits_for, Add, Const, Ins, Primitive, Priority, Rom, Sat,
    Slice,
};
use crate::component::{Cmp, Mux};
use crate::format::{Format, Overflow, Round};
use crate::netlist::ranges::{decide, port_ranges, signal_ranges_refined, Refinements};
use crate::netlist::{Driver, Netlist};
use crate::range::Interval;

/// Rewrites `draft` (a draft of `net`, node for node) once; `narrow` also narrows registers.
pub fn run(net: &Netlist, draft: &mut Draft, narrow: bool, notes: &mut Notes) {
    // A register that only the valid chain enables holds its reset only until the first valid
    // row loads it, and no valid result reads it before: its reset is not one of its values.
    let loaded: Vec<bool> = (0..draft.nodes.len())
        .map(|n| match &draft.nodes[n].kind {
            Primitive::Reg(r) => r.has_enable && valid_chain(draft, draft.nodes[n].inputs[1]),
            _ => false,
        })
        .collect();
    let refine = Refinements {
        loaded: &loaded,
        overrides: &[],
    };
    let ranges = signal_ranges_refined(net, &port_ranges(net), &refine);
    let range_of = |node: usize| ranges[net.nodes[node].output as usize];
    let input_range = |node: usize, i: usize| ranges[net.nodes[node].inputs[i] as usize];
    let original = draft.nodes.len();

    // Nodes whose output the analysis pins to one value, and comparators it decides.
    for n in 0..original {
        let node = &draft.nodes[n];
        let value = match &node.kind {
            Primitive::Const(_) => None,
            Primitive::Cmp(c) => decide(
                c.op,
                input_range(n, 0),
                c.a.frac,
                input_range(n, 1),
                c.b.frac,
            )
            .map(|b| b as i128),
            _ => {
                let (lo, hi) = range_of(n);
                (lo == hi).then_some(lo)
            }
        };
        if let Some(int) = value {
            let format = node.kind.format();
            fold(
                draft,
                n,
                format.code_of(int),
                "always this value over the ranges",
                notes,
            );
        }
    }
    fold_constants(draft, notes);

    // Selects: multiplexers of a constant select become wires; priority encoders stop at their
    // first input that is always 1; multiplexers lose the inputs their select cannot reach.
    for n in 0..original {
        if !matches!(draft.nodes[n].kind, Primitive::Mux(_)) {
            continue;
        }
        if let Some(sel) = draft.constant(draft.nodes[n].inputs[0]) {
            let name = draft.nodes[n].name.clone();
            let by = match draft.nodes[n].inputs.get(sel as usize + 1) {
                Some(&s) => s,
                None => {
                    let f = draft.nodes[n].kind.format();
                    draft.add_const(&format!("{name}_zero"), f, 0)
                }
            };
            notes
                .selects
                .push(format!("`{name}`: its select is always {sel}, a wire"));
            draft.redirect(n, by);
            continue;
        }
        let (_, hi) = input_range(n, 0);
        let count = draft.nodes[n].inputs.len() - 1;
        if hi >= 0 && (hi as usize) + 1 < count {
            let keep = hi as usize + 1;
            truncate_mux(draft, n, keep);
            notes.selects.push(format!(
                "`{}`: its select reaches 0..={hi}, {count} inputs cut to {keep}",
                draft.nodes[n].name
            ));
        }
    }
    for n in 0..original {
        shrink_priority(draft, n, notes);
    }

    // ROMs: only the entries the address reaches; past the first entry whose every use is
    // absorbed (saturated away), the address is clamped to it.
    for n in 0..original {
        if matches!(draft.nodes[n].kind, Primitive::Rom(_)) {
            prune_rom(draft, n, input_range(n, 0), notes);
            if matches!(draft.nodes[n].kind, Primitive::Rom(_))
                && draft.nodes[n].inputs[0] == src_of(net, net.nodes[n].inputs[0])
            {
                clamp_rom(net, draft, n, &ranges, &loaded, notes);
            }
        }
    }

    // Multipliers by a constant.
    for n in 0..draft.nodes.len() {
        if !matches!(draft.nodes[n].kind, Primitive::Mul(_)) {
            continue;
        }
        let name = draft.nodes[n].name.clone();
        let before = draft.nodes[n].kind.clone();
        if let Some(r) = csd::rewrite(draft, n) {
            let digits: Vec<String> = r
                .digits
                .iter()
                .rev()
                .map(|&(e, d)| format!("{}2^{e}", if d > 0 { "+" } else { "-" }))
                .collect();
            let Primitive::Mul(m) = before else {
                unreachable!()
            };
            notes.multipliers.push(format!(
                "`{name}` ({} × {} → {}, {:?}, {:?}): by the constant {} = {}, {} adder(s)",
                m.a,
                m.b,
                m.out,
                m.round,
                m.overflow,
                r.constant,
                if digits.is_empty() {
                    "0".to_string()
                } else {
                    digits.join(" ")
                },
                r.adders
            ));
        }
    }

    if narrow {
        for n in 0..original {
            if matches!(draft.nodes[n].kind, Primitive::Reg(_)) {
                narrow_register(draft, n, range_of(n), notes);
            }
        }
    }
    notes.removed.extend(draft.remove_dead());
}

/// Replaces node `n` by a constant of its format holding `code`.
fn fold(draft: &mut Draft, n: usize, code: u64, why: &str, notes: &mut Notes) {
    let node = &mut draft.nodes[n];
    let format = node.kind.format();
    notes.folded.push(format!(
        "`{}` ({}) = {} ({why})",
        node.name,
        node.kind.name(),
        format.decimal_of(code)
    ));
    node.kind = Primitive::Const(Const { format, code });
    node.inputs.clear();
}

/// True for `in_valid` and the plain registers that delay it.
fn valid_chain(draft: &Draft, src: Src) -> bool {
    match src {
        Src::InValid => true,
        Src::Input(_) => false,
        Src::Node(n) => {
            let Primitive::Reg(r) = &draft.nodes[n].kind else {
                return false;
            };
            !r.has_enable && valid_chain(draft, draft.nodes[n].inputs[0])
        }
    }
}

/// Folds every node whose inputs are all constants, through the kind's own `eval`, until none
/// is left. A register of a constant `d` is that constant when its reset is the same value, or
/// when the valid chain enables it (every result it takes part in was loaded by a valid row).
fn fold_constants(draft: &mut Draft, notes: &mut Notes) {
    loop {
        let mut changed = false;
        for n in 0..draft.nodes.len() {
            let node = &draft.nodes[n];
            if matches!(node.kind, Primitive::Const(_)) {
                continue;
            }
            let codes: Option<Vec<u64>> = node.inputs.iter().map(|&s| draft.constant(s)).collect();
            match &node.kind {
                Primitive::Reg(r) => {
                    let Some(d) = draft.constant(node.inputs[0]) else {
                        continue;
                    };
                    if d == r.reset {
                        fold(draft, n, d, "a register of a constant, reset to it", notes);
                        changed = true;
                    } else if r.has_enable && valid_chain(draft, node.inputs[1]) {
                        fold(
                            draft,
                            n,
                            d,
                            "a register of a constant, enabled by the valid chain",
                            notes,
                        );
                        changed = true;
                    }
                }
                kind => {
                    let Some(codes) = codes else { continue };
                    let ids: Vec<u32> = (0..codes.len() as u32).collect();
                    let (code, _) = kind.eval(Ins::new(&codes, &ids));
                    fold(draft, n, code, "its inputs are constants", notes);
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
}

/// Keeps the first `keep` inputs of multiplexer `n`.
fn truncate_mux(draft: &mut Draft, n: usize, keep: usize) {
    let node = &mut draft.nodes[n];
    node.inputs.truncate(keep + 1);
    if let Primitive::Mux(m) = &mut node.kind {
        m.count = keep;
    }
}

/// A priority encoder drops the requests that are always 0 and those after the first that is
/// always 1 (at `j`; it then reports the rank of `j` when none of the others is 1), and the
/// multiplexers it selects drop the inputs of the requests dropped, so that each still reads
/// what it read before. Only where multiplexer selects are all the encoder drives.
fn shrink_priority(draft: &mut Draft, n: usize, notes: &mut Notes) {
    let Primitive::Priority(p) = &draft.nodes[n].kind else {
        return;
    };
    let count = p.count;
    let requests = draft.nodes[n].inputs.clone();
    let j = requests
        .iter()
        .position(|&s| draft.constant(s) == Some(1))
        .unwrap_or(count);
    let kept: Vec<usize> = (0..j)
        .filter(|&i| draft.constant(requests[i]) != Some(0))
        .collect();
    if kept.len() == count {
        return;
    }
    let me = Src::Node(n);
    let readers: Vec<usize> = (0..draft.nodes.len())
        .filter(|&m| draft.nodes[m].inputs.contains(&me))
        .collect();
    let only_selects = readers.iter().all(|&m| {
        matches!(draft.nodes[m].kind, Primitive::Mux(_))
            && draft.nodes[m].inputs[0] == me
            && !draft.nodes[m].inputs[1..].contains(&me)
    }) && !draft.outputs.iter().any(|(_, s)| *s == me)
        && draft.out_valid != me;
    let name = draft.nodes[n].name.clone();
    if kept.is_empty() {
        fold(
            draft,
            n,
            j as u64,
            "no request before its first constant 1 can be 1",
            notes,
        );
        return;
    }
    if !only_selects {
        return;
    }
    draft.nodes[n].inputs = kept.iter().map(|&i| requests[i]).collect();
    draft.nodes[n].kind = Primitive::Priority(Priority {
        count: kept.len(),
        format: Format::uint(bits_for(kept.len())),
    });
    notes.selects.push(format!(
        "`{name}`: {count} requests cut to {} (requests {kept:?} kept{})",
        kept.len(),
        if j < count {
            format!("; request {j} is always 1")
        } else {
            String::new()
        }
    ));
    for m in readers {
        let data = draft.nodes[m].inputs[1..].to_vec();
        let mut new: Vec<Src> = kept
            .iter()
            .take_while(|&&k| k < data.len())
            .map(|&k| data[k])
            .collect();
        if new.len() == kept.len() && j < data.len() {
            new.push(data[j]);
        }
        let mname = draft.nodes[m].name.clone();
        notes.selects.push(format!(
            "`{mname}`: selected by `{name}`, {} inputs cut to {}",
            data.len(),
            new.len()
        ));
        if new.is_empty() {
            fold(draft, m, 0, "it selects only inputs past its last", notes);
            continue;
        }
        draft.nodes[m].inputs = std::iter::once(me).chain(new.iter().copied()).collect();
        if let Primitive::Mux(mx) = &mut draft.nodes[m].kind {
            mx.count = new.len();
        }
    }
}

/// Cuts ROM `n` to the entries its address range `lo..=hi` reaches: from entry `lo` on, read
/// through a subtractor `addr − lo` (counted in the netlist) when `lo > 0`, and with the address
/// narrowed to the bits the range needs.
fn prune_rom(draft: &mut Draft, n: usize, (lo, hi): (i128, i128), notes: &mut Notes) {
    let Primitive::Rom(rom) = draft.nodes[n].kind.clone() else {
        return;
    };
    let len = rom.words.len() as i128;
    let (lo, hi) = (lo.max(0), hi.min((1i128 << rom.addr_width) - 1));
    let last = hi.min(len - 1);
    let name = draft.nodes[n].name.clone();
    if lo > last {
        // Only unmapped entries are addressed: the ROM always reads 0.
        fold(
            draft,
            n,
            0,
            "every address it is given is past its last entry",
            notes,
        );
        return;
    }
    let span = (hi - lo) as u64;
    let width = if span == 0 {
        1
    } else {
        64 - span.leading_zeros()
    };
    let entries = (last - lo + 1) as usize;
    if entries == rom.words.len() && width >= rom.addr_width {
        return;
    }
    let addr = draft.nodes[n].inputs[0];
    let addr_format = draft.format(addr);
    let narrowed = Format::uint(width);
    let new_addr = if lo > 0 {
        let base = draft.add_const(
            &format!("{name}_base"),
            Format::uint(64 - (lo as u64).leading_zeros()),
            lo as u64,
        );
        let base_format = draft.format(base);
        draft.add(
            &format!("{name}_addr"),
            Primitive::Add(Add {
                op: AddOp::Sub,
                a: addr_format,
                b: base_format,
                out: narrowed,
                round: Round::Truncate,
                overflow: Overflow::Wrap,
            }),
            vec![addr, base],
        )
    } else if width < rom.addr_width {
        draft.add(
            &format!("{name}_addr"),
            Primitive::Slice(Slice {
                lo: 0,
                format: narrowed,
            }),
            vec![addr],
        )
    } else {
        addr
    };
    let words = rom.words[lo as usize..=last as usize].to_vec();
    notes.roms.push(format!(
        "`{name}`: address in {lo}..={hi}, {} entries kept of {} ({} bits of {}){}",
        words.len(),
        rom.words.len(),
        words.len() as u64 * rom.format.width as u64,
        rom.bits(),
        if lo > 0 {
            format!(", read at `{name}_addr` = address − {lo} ({width}-bit subtractor)")
        } else if width < rom.addr_width {
            format!(", address cut from {} to {width} bits", rom.addr_width)
        } else {
            String::new()
        }
    ));
    draft.nodes[n] = DraftNode {
        name,
        kind: Primitive::Rom(Rom {
            format: rom.format,
            addr_width: draft.format(new_addr).width,
            words,
        }),
        inputs: vec![new_addr],
    };
}

/// Narrows register `n` to the bits its value range `lo..=hi` uses: the low bits of `d` go in
/// (a slice), the value comes out widened back to the register's format (sign or zero
/// extension), so every reader sees the same codes.
fn narrow_register(draft: &mut Draft, n: usize, (lo, hi): (i128, i128), notes: &mut Notes) {
    let Primitive::Reg(reg) = draft.nodes[n].kind.clone() else {
        return;
    };
    let f = reg.format;
    // The narrowed register still holds its reset.
    let (lo, hi) = (lo.min(f.int_of(reg.reset)), hi.max(f.int_of(reg.reset)));
    let Some(width) = (1..f.width).find(|&w| {
        if f.signed {
            lo >= -(1i128 << (w - 1)) && hi < 1i128 << (w - 1)
        } else {
            lo >= 0 && hi < 1i128 << w
        }
    }) else {
        return;
    };
    let Ok(narrow) = Format::new(f.signed, width, f.frac) else {
        return;
    };
    let name = draft.nodes[n].name.clone();
    let d = draft.nodes[n].inputs[0];
    let slice = draft.add(
        &format!("{name}_d"),
        Primitive::Slice(Slice {
            lo: 0,
            format: narrow,
        }),
        vec![d],
    );
    let widen = draft.add(
        &format!("{name}_q"),
        Primitive::Sat(Sat {
            a: narrow,
            out: f,
            round: Round::Truncate,
            min: f.min_int(),
            max: f.max_int(),
        }),
        vec![Src::Node(n)],
    );
    draft.redirect(n, widen);
    let Src::Node(w) = widen else { unreachable!() };
    draft.nodes[w].inputs[0] = Src::Node(n);
    draft.nodes[n].inputs[0] = slice;
    draft.nodes[n].kind = Primitive::Reg(crate::component::Reg {
        format: narrow,
        reset: narrow.code_of(f.int_of(reg.reset)),
        has_enable: reg.has_enable,
    });
    notes.narrowed.push(format!(
        "`{name}`: {f} → {narrow} (values in [{}, {}])",
        f.decimal_of(f.code_of(lo)),
        f.decimal_of(f.code_of(hi))
    ));
}

/// The draft source of signal `s` of `net` (the draft is `net`'s, node for node).
fn src_of(net: &Netlist, s: u32) -> Src {
    match net.signals[s as usize].driver {
        Driver::Node(n) => Src::Node(n),
        Driver::Input(i) => Src::Input(i),
        Driver::InValid => Src::InValid,
    }
}

/// Whether, with signal `src` held to `over` (and every other signal to its interval), every
/// path from ROM `rom`'s output to an output port or `out_valid` passes a node whose interval
/// is one value: what the ROM gives for those addresses cannot matter beyond that node. The
/// signals derived from `src` must each be so at one register depth (one row's values meet).
fn absorbed(net: &Netlist, loaded: &[bool], src: usize, over: Interval, rom: usize) -> bool {
    let refine = Refinements {
        loaded,
        overrides: &[(src, over)],
    };
    let ranges = signal_ranges_refined(net, &port_ranges(net), &refine);
    let mut readers: Vec<Vec<usize>> = vec![Vec::new(); net.signals.len()];
    for (n, node) in net.nodes.iter().enumerate() {
        for &i in &node.inputs {
            readers[i as usize].push(n);
        }
    }
    let point = |s: usize| ranges[s].0 == ranges[s].1;
    // Depth (registers passed) of each signal derived from `src`, up to the points.
    let mut depth: Vec<Option<u32>> = vec![None; net.signals.len()];
    depth[src] = Some(0);
    let mut stack = vec![src];
    while let Some(s) = stack.pop() {
        if point(s) {
            continue;
        }
        let d = depth[s].expect("set when pushed");
        for &n in &readers[s] {
            let out = net.nodes[n].output as usize;
            let nd = d + matches!(net.nodes[n].kind, Primitive::Reg(_)) as u32;
            match depth[out] {
                Some(old) if old != nd => return false,
                Some(_) => {}
                None => {
                    depth[out] = Some(nd);
                    stack.push(out);
                }
            }
        }
    }
    // What the ROM's word reaches, up to the points.
    let mut seen = vec![false; net.signals.len()];
    let first = net.nodes[rom].output as usize;
    seen[first] = true;
    let mut stack = vec![first];
    while let Some(s) = stack.pop() {
        if point(s) {
            continue;
        }
        if s == net.out_valid as usize || net.outputs.iter().any(|p| p.signal as usize == s) {
            return false;
        }
        for &n in &readers[s] {
            let out = net.nodes[n].output as usize;
            if !seen[out] {
                seen[out] = true;
                stack.push(out);
            }
        }
    }
    true
}

/// Clamps ROM `n`'s address at the first entry `k` such that, for every address from `k` on,
/// what the ROM gives is absorbed ([`absorbed`]) before any output: the address becomes
/// `min(address, k)` (a comparator and a multiplexer, counted) and the entries past `k` go. The address must be its source's bits `lo..=hi` (a slice, or the signal
/// itself), the source unsigned, and no source value above bit `hi` may give an address `≥ k`.
fn clamp_rom(
    net: &Netlist,
    draft: &mut Draft,
    n: usize,
    ranges: &[(i128, i128)],
    loaded: &[bool],
    notes: &mut Notes,
) {
    let Primitive::Rom(rom) = &net.nodes[n].kind else {
        return;
    };
    let addr = net.nodes[n].inputs[0] as usize;
    let (alo, ahi) = ranges[addr];
    let ahi = ahi.min(rom.words.len() as i128 - 1);
    if ahi - alo < 3 {
        return;
    }
    let (src, lo_bit, hi_bit) = match net.signals[addr].driver {
        Driver::Node(s) => match &net.nodes[s].kind {
            Primitive::Slice(sl) => (
                net.nodes[s].inputs[0] as usize,
                sl.lo,
                sl.lo + sl.format.width - 1,
            ),
            _ => (addr, 0, net.signals[addr].format.width - 1),
        },
        _ => (addr, 0, net.signals[addr].format.width - 1),
    };
    if net.signals[src].format.signed || hi_bit >= 100 {
        return;
    }
    let (slo, shi) = ranges[src];
    let top = 1i128 << (hi_bit + 1);
    // Entry `k` itself must be addressed (some value of S gives it), so that the word the
    // clamp gives is among those the analysis held S's readers to.
    let holds = |k: i128| {
        let from = k << lo_bit;
        if shi >= top + from || from > top || from < slo {
            return false;
        }
        let over = Interval {
            lo: slo.max(from),
            hi: shi.min(top - 1),
        };
        over.lo <= over.hi && absorbed(net, loaded, src, over, n)
    };
    if !holds(ahi - 1) {
        return;
    }
    let first = (slo + (1 << lo_bit) - 1) >> lo_bit;
    let (mut lo, mut hi) = ((alo + 1).max(first), ahi - 1);
    if lo > hi {
        return;
    }
    while lo < hi {
        let mid = (lo + hi) / 2;
        if holds(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    let k = lo;
    let name = draft.nodes[n].name.clone();
    let a = draft.nodes[n].inputs[0];
    let f = draft.format(a);
    let limit = draft.add_const(&format!("{name}_last"), f, f.code_of(k));
    let past = draft.add(
        &format!("{name}_past"),
        Primitive::Cmp(Cmp {
            op: CmpOp::Gt,
            a: f,
            b: f,
        }),
        vec![a, limit],
    );
    let clamped = draft.add(
        &format!("{name}_clamp"),
        Primitive::Mux(Mux {
            format: f,
            count: 2,
        }),
        vec![past, a, limit],
    );
    draft.nodes[n].inputs[0] = clamped;
    let Primitive::Rom(rom) = &mut draft.nodes[n].kind else {
        unreachable!("node {n} is a ROM");
    };
    let before = rom.words.len();
    rom.words.truncate(k as usize + 1);
    notes.roms.push(format!(
        "`{name}`: every word from entry {k} to {ahi} is absorbed before any output (held to one value downstream), so the address is clamped to {k} (`{name}_clamp`: a {}-bit comparator and multiplexer) and {} entries kept of {before} ({} bits)",
        f.width,
        rom.words.len(),
        rom.bits()
    ));
}
