//! Whether a pipeline is a pure function of its inputs delayed by its latency: the proof that
//! lets a caller compute each distinct input row once and reuse the result.
//!
//! The proof is structural. `out_valid` must be a chain of plain registers from `in_valid`
//! (`v1 … vk`, no enable: the valid-tagged chain, latency `k`). Every signal then gets a
//! *stage*: the inputs and `in_valid` stage 0, `vi` stage `i`, a combinational node the one
//! stage all its non-constant inputs share, a register one more than its `d`. A register must
//! load every clock or be enabled by exactly the valid bit of its `d`'s stage (`in_valid` for a
//! stage-0 `d`; for stage `i`, `in_valid` delayed by `i` plain registers: `vi`, or an
//! instance's own copy), and every output must be a stage-`k` value. Then when
//! `out_valid` is 1, every register a result reads loaded that row's values at each stage on
//! its way, so the outputs are a function of the codes that entered `k` cycles earlier and of
//! nothing else. A loop through registers (feedback), a node mixing two stages, a register
//! enabled by anything else (a data-dependent hold, whose stale value a result might read) or
//! an output from another stage is not proven, and the reason names it.

use super::{Driver, Netlist, SignalId};
use crate::component::Primitive;

/// The stage of a signal: a fixed value (a constant, or a register loading one it was reset
/// to), or the values of the row that entered this many cycles before.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    Fixed,
    At(u32),
}

/// Flags (each named by its root signal, see [`pure_latency`]) that must be 1 for a value to
/// be the current row's: sorted, without repeats.
type Guard = Vec<SignalId>;

fn union(a: &[SignalId], b: &[SignalId]) -> Guard {
    let mut u: Guard = a.iter().chain(b).copied().collect();
    u.sort_unstable();
    u.dedup();
    u
}

/// The latency `k` when `net`'s outputs, while `out_valid` is 1, are a function of the input
/// codes of `k` cycles before alone; otherwise why that is not proven (naming the component).
///
/// Gated registers are followed: an enable `Mux(sel: f, inputs: [0, e])`, with `e` a valid bit
/// (itself possibly gated) and `f` a one-bit flag of the same stage, loads at least the rows
/// whose flag is 1, so a value read from such a register is the current row's only *under the
/// guard* `f`. A guard is carried through logic and registers (a register's copy of a flag is
/// the same flag, its *root*), and discharged by a `Mux(sel: f', inputs: [a, b])`: `b` is taken
/// only when `f'` is 1, and so when its root is 1 and every flag `f'` implies (a
/// `Mux(sel: s, inputs: [0 or s, b])` is 1 only where `s` and `b` are). An output must be under
/// no guard.
pub fn pure_latency(net: &Netlist) -> Result<u32, String> {
    let latency = valid_chain(net)?;
    let n = net.signals.len();
    let mut stage: Vec<Option<Stage>> = vec![None; n];
    let mut guard: Vec<Guard> = vec![Vec::new(); n];
    let mut root: Vec<SignalId> = (0..n as SignalId).collect();
    // The flags (roots) that are 1 wherever a one-bit signal is 1.
    let mut implies: Vec<Guard> = (0..n as SignalId).map(|s| vec![s]).collect();
    // The valid bits: `(i, flags)` where a signal is 1 at least in every cycle a valid row is
    // at stage `i` with those flags 1 (`in_valid` delayed, and-ed with flags).
    let mut valid_of: Vec<Option<(u32, Guard)>> = vec![None; n];
    stage[net.in_valid as usize] = Some(Stage::At(0));
    valid_of[net.in_valid as usize] = Some((0, Vec::new()));
    for p in &net.inputs {
        stage[p.signal as usize] = Some(Stage::At(0));
    }
    // Each round settles the logic in order, then the registers whose `d` is known; a round
    // that learns nothing ends it, and a register still unknown is on or behind a loop.
    loop {
        let mut learnt = false;
        for &node_id in &net.comb_order {
            let node = &net.nodes[node_id];
            let y = node.output as usize;
            if stage[y].is_some() {
                continue;
            }
            if let Primitive::Const(_) = node.kind {
                stage[y] = Some(Stage::Fixed);
                learnt = true;
                continue;
            }
            if node.inputs.iter().any(|&s| stage[s as usize].is_none()) {
                continue;
            }
            let mut at = Stage::Fixed;
            for &s in &node.inputs {
                if let Some(Stage::At(i)) = stage[s as usize] {
                    match at {
                        Stage::At(j) if j != i => {
                            return Err(format!(
                                "`{}` reads values of stages {j} and {i} (the row that entered \
                                 {j} and {i} cycles before)",
                                node.name
                            ))
                        }
                        _ => at = Stage::At(i),
                    }
                }
            }
            stage[y] = Some(at);
            learnt = true;
            let (mut g, ins) = (Vec::new(), &node.inputs);
            if let (Primitive::Mux(_), &[sel, a, b]) = (&node.kind, &ins[..]) {
                let zero_or_sel = fixed_code(net, a) == Some(0) || a == sel;
                let (sel, a, b) = (sel as usize, a as usize, b as usize);
                // `b` is taken only when the select is 1, and so every flag it implies.
                let b_guard: Guard = guard[b]
                    .iter()
                    .copied()
                    .filter(|f| !implies[sel].contains(f))
                    .collect();
                g = union(&union(&guard[sel], &guard[a]), &b_guard);
                if zero_or_sel {
                    implies[y] = union(&union(&implies[sel], &implies[b]), &[y as SignalId]);
                }
                if fixed_code(net, a as SignalId) == Some(0) {
                    // `sel ? b : 0` is `sel` and `b`: a valid bit and-ed with a flag, whichever
                    // side the valid bit is on.
                    if let Some((i, on)) = &valid_of[b] {
                        let on = union(&union(on, &guard[sel]), &[root[sel]]);
                        valid_of[y] = Some((*i, on));
                    } else if let Some((i, on)) = &valid_of[sel] {
                        let on = union(&union(on, &guard[b]), &[root[b]]);
                        valid_of[y] = Some((*i, on));
                    }
                }
            } else {
                for &s in ins {
                    g = union(&g, &guard[s as usize]);
                }
            }
            guard[y] = g;
        }
        for &r in &net.registers {
            let node = &net.nodes[r];
            let (q, d) = (node.output as usize, node.inputs[0] as usize);
            if stage[q].is_some() {
                continue;
            }
            let Some(d_stage) = stage[d] else {
                continue;
            };
            let Primitive::Reg(reg) = &node.kind else {
                unreachable!("net.registers holds registers")
            };
            // An enable's valid bit is known once its own stage is.
            if reg.has_enable && stage[node.inputs[1] as usize].is_none() {
                continue;
            }
            stage[q] = Some(match d_stage {
                Stage::Fixed => {
                    if fixed_code(net, d as SignalId) != Some(reg.reset) {
                        return Err(format!(
                            "register `{}` loads a constant other than its power-on value",
                            node.name
                        ));
                    }
                    Stage::Fixed
                }
                Stage::At(i) => {
                    if !reg.has_enable {
                        guard[q] = guard[d].clone();
                        if let Some((j, on)) = &valid_of[d] {
                            valid_of[q] = Some((j + 1, on.clone()));
                        }
                    } else {
                        let en = node.inputs[1];
                        match &valid_of[en as usize] {
                            Some((j, on)) if *j == i => guard[q] = union(&guard[d], on),
                            _ => {
                                return Err(format!(
                                    "register `{}` is enabled by `{}`, not by the valid bit of \
                                     its stage (`{}` delayed {i} cycles, or that and-ed with a \
                                     flag by a multiplexer): it may hold a value of another row",
                                    node.name,
                                    net.signals[en as usize].name,
                                    net.signals[net.in_valid as usize].name
                                ))
                            }
                        }
                    }
                    Stage::At(i + 1)
                }
            });
            root[q] = root[d];
            implies[q] = implies[d].clone();
            learnt = true;
        }
        if !learnt {
            break;
        }
    }
    if let Some(&r) = net
        .registers
        .iter()
        .find(|&&r| stage[net.nodes[r].output as usize].is_none())
    {
        return Err(format!(
            "register `{}` is on or behind a loop of registers (feedback)",
            net.nodes[r].name
        ));
    }
    for p in &net.outputs {
        match stage[p.signal as usize] {
            Some(Stage::At(i)) if i != latency => {
                return Err(format!(
                    "output `{}` is a stage-{i} value but `out_valid` is stage {latency}",
                    p.name
                ))
            }
            _ => {}
        }
        if let Some(&flag) = guard[p.signal as usize].first() {
            return Err(format!(
                "output `{}` may show a value held from another row (where `{}` is 0)",
                p.name, net.signals[flag as usize].name
            ));
        }
    }
    Ok(latency)
}

/// The length `k` of the valid-tagged chain `in_valid, v1, …, vk = out_valid` (plain
/// registers, no enable).
fn valid_chain(net: &Netlist) -> Result<u32, String> {
    let mut k = 0u32;
    let mut signal = net.out_valid;
    loop {
        match net.signals[signal as usize].driver {
            Driver::InValid => break,
            Driver::Node(n) => {
                let node = &net.nodes[n];
                match &node.kind {
                    Primitive::Reg(reg) if !reg.has_enable => {
                        signal = node.inputs[0];
                        k += 1;
                        if k as usize > net.registers.len() {
                            return Err("`out_valid` is a loop of registers".into());
                        }
                    }
                    _ => {
                        return Err(format!(
                            "`out_valid` is not a chain of plain registers from `in_valid` \
                             (`{}` is a {})",
                            node.name,
                            node.kind.name()
                        ))
                    }
                }
            }
            Driver::Input(i) => {
                return Err(format!("`out_valid` is the input `{}`", net.inputs[i].name))
            }
        }
    }
    Ok(k)
}

/// The code of a signal a constant drives.
fn fixed_code(net: &Netlist, signal: SignalId) -> Option<u64> {
    match &net.driver_node(signal)?.kind {
        Primitive::Const(c) => Some(c.code),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::pure_latency;
    use crate::netlist::{load, load_source, PipelineSource};

    fn net(components: &str, out: &str, out_valid: &str) -> crate::netlist::Netlist {
        let text = format!(
            r#"Pipeline(
                name: "t",
                inputs: [(name: "x", format: "s2.4"), (name: "y", format: "s2.4")],
                outputs: [(name: "o", format: "s2.4", from: "{out}")],
                out_valid: "{out_valid}",
                components: [{components}],
            )"#
        );
        load_source(&text, &PipelineSource::Text("t.ron".into())).unwrap()
    }

    const SUM: &str =
        r#"Add(name: "s", a: "x", b: "y", format: "s2.4", round: Truncate, overflow: Saturate),"#;

    #[test]
    fn a_valid_tagged_pipeline_is_pure_with_its_latency() {
        let two = format!(
            r#"{SUM}
            Reg(name: "r1", d: "s", en: "in_valid"),
            Reg(name: "v1", d: "in_valid"),
            Reg(name: "r2", d: "r1"),
            Reg(name: "v2", d: "v1"),"#
        );
        assert_eq!(pure_latency(&net(&two, "r2", "v2")), Ok(2));
        assert_eq!(pure_latency(&net(SUM, "s", "in_valid")), Ok(0));
        for builtin in [
            "fig2_cosn",
            "fig5_exp2",
            "shade_blinn",
            "shade_phong",
            "fig2_cosn_gated",
            "shade_blinn_gated",
            "shade_phong_gated",
        ] {
            let n = load(builtin).unwrap();
            assert_eq!(
                pure_latency(&n),
                Ok(crate::netlist::valid_latency(&n).unwrap()),
                "{builtin}"
            );
        }
    }

    #[test]
    fn what_is_not_proven_is_named() {
        let feedback = r#"Add(name: "next", a: "acc", b: "x", format: "s2.4", round: Truncate, overflow: Saturate),
            Reg(name: "acc", d: "next", en: "in_valid"),
            Reg(name: "v", d: "in_valid"),"#;
        assert_eq!(
            pure_latency(&net(feedback, "acc", "v")),
            Err("register `acc` is on or behind a loop of registers (feedback)".into())
        );
        let held = format!(
            r#"{SUM}
            Cmp(name: "pos", a: "x", b: "y", op: Gt),
            Reg(name: "r1", d: "s", en: "pos"),
            Reg(name: "v1", d: "in_valid"),"#
        );
        assert_eq!(
            pure_latency(&net(&held, "r1", "v1")),
            Err(
                "register `r1` is enabled by `pos`, not by the valid bit of its stage \
                 (`in_valid` delayed 0 cycles, or that and-ed with a flag by a multiplexer): it \
                 may hold a value of another row"
                    .into()
            )
        );
        let mixed = r#"Reg(name: "r1", d: "x", en: "in_valid"),
            Add(name: "m", a: "r1", b: "y", format: "s2.4", round: Truncate, overflow: Saturate),
            Reg(name: "v1", d: "in_valid"),"#;
        assert_eq!(
            pure_latency(&net(mixed, "m", "v1")),
            Err(
                "`m` reads values of stages 1 and 0 (the row that entered 1 and 0 cycles before)"
                    .into()
            )
        );
        let early = r#"Reg(name: "r1", d: "x", en: "in_valid"),
            Reg(name: "v1", d: "in_valid"),
            Reg(name: "v2", d: "v1"),"#;
        assert_eq!(
            pure_latency(&net(early, "r1", "v2")),
            Err("output `o` is a stage-1 value but `out_valid` is stage 2".into())
        );
        let gated_valid = r#"Reg(name: "r1", d: "x", en: "in_valid"),
            Reg(name: "v1", d: "in_valid", en: "in_valid"),"#;
        assert_eq!(
            pure_latency(&net(gated_valid, "r1", "v1")),
            Err(
                "`out_valid` is not a chain of plain registers from `in_valid` (`v1` is a Reg)"
                    .into()
            )
        );
    }
}
