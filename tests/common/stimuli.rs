//! The tests' one random-stimulus helper, [`Stimuli`] ([`random_stimulus`] for its default),
//! and the edge codes it draws from.

use glint::format::Format;
use glint::netlist::Netlist;
use glint::stimulus::{self, SplitMix64, Stimulus};

/// Codes of port format `f` worth testing inside [min, max]: the ends and their neighbours,
/// zero, and the codes at and around every constant of the netlist, its negation and its
/// complement to 1, and every power of two and its complement to 1 and negation.
pub fn edge_codes(net: &Netlist, f: Format, min: f64, max: f64) -> Vec<u64> {
    let mut reals = vec![min, max, 0.0, (min + max) / 2.0];
    for node in &net.nodes {
        if let glint::component::Primitive::Const(c) = &node.kind {
            let v = c.format.real_of(c.code);
            reals.extend([v, -v, 1.0 - v]);
        }
    }
    for k in -f.frac - 1..=f.int_bits() + 1 {
        let p = glint::format::pow2(k);
        reals.extend([p, -p, 1.0 - p]);
    }
    let mut codes = Vec::new();
    for r in reals {
        if !(min..=max).contains(&r) {
            continue;
        }
        let Ok(code) = f.code_of_real(r, true) else {
            continue;
        };
        let int = f.int_of(code);
        for d in -2i128..=2 {
            let i = int + d;
            if i < f.min_int() || i > f.max_int() {
                continue;
            }
            let real = i as f64 * f.lsb();
            if (min..=max).contains(&real) {
                codes.push(f.code_of(i));
            }
        }
    }
    codes.sort_unstable();
    codes.dedup();
    codes
}

/// The random stimulus every randomised test uses: [`Stimuli::new`] with its defaults.
pub fn random_stimulus(net: &Netlist, rows: usize, seed: u64) -> Stimulus {
    Stimuli::new(rows, seed).build(net)
}

/// What a random stimulus holds. By default: `rows` rows in runs of valid rows, single bubbles
/// and stretches of bubbles (some repeating the row before, which the kernel may skip); a
/// quarter of the codes are edge codes of their input ([`edge_codes`]), the rest uniform over
/// the code space (in range of the port's declared bounds or not).
pub struct Stimuli {
    rows: usize,
    seed: u64,
    in_range: bool,
    edges_first: bool,
    valid: Option<Box<dyn Fn(usize) -> bool>>,
}

impl Stimuli {
    /// At least `rows` rows drawn from `seed`, with the defaults above.
    pub fn new(rows: usize, seed: u64) -> Stimuli {
        Stimuli {
            rows,
            seed,
            in_range: false,
            edges_first: false,
            valid: None,
        }
    }

    /// The random rows are those of `glint sim --random` (`glint::stimulus::random`: every
    /// value inside its port's declared range), all valid unless [`Stimuli::valid`] says.
    pub fn in_range(mut self) -> Stimuli {
        self.in_range = true;
        self
    }

    /// Rows sweeping every edge code of every input first (the other inputs from random rows),
    /// then, for two to four inputs, every edge code of each input against the ends of each
    /// other one; about one of these rows in ten is a bubble. The random rows follow, up to
    /// the number asked for; there may be more rows than that.
    pub fn edges_first(mut self) -> Stimuli {
        self.edges_first = true;
        self
    }

    /// Row `i` is valid when `valid(i)`, whatever the default would make it.
    pub fn valid(mut self, valid: impl Fn(usize) -> bool + 'static) -> Stimuli {
        self.valid = Some(Box::new(valid));
        self
    }

    /// The stimulus for `net`.
    pub fn build(&self, net: &Netlist) -> Stimulus {
        let edges: Vec<Vec<u64>> = net
            .inputs
            .iter()
            .map(|p| edge_codes(net, p.format, p.min, p.max))
            .collect();
        let random = if self.in_range {
            stimulus::random(net, self.rows, self.seed)
        } else {
            runs(net, &edges, self.rows, self.seed)
        };
        let mut s = if self.edges_first && self.rows > 0 {
            let mut s = edge_sweep(net, &edges, &random, self.seed);
            let more = self.rows.saturating_sub(s.rows.len());
            s.rows.extend(random.rows.into_iter().take(more));
            s
        } else {
            random
        };
        if let Some(valid) = &self.valid {
            for (i, row) in s.rows.iter_mut().enumerate() {
                row.valid = valid(i);
            }
        }
        s
    }
}

/// The default random rows: runs of valid rows, bubbles and stretches of bubbles.
fn runs(net: &Netlist, edges: &[Vec<u64>], rows: usize, seed: u64) -> Stimulus {
    let mut rng = SplitMix64::new(seed);
    let mut codes: Vec<Vec<u64>> = Vec::with_capacity(rows);
    let mut valid = Vec::with_capacity(rows);
    while codes.len() < rows {
        let kind = rng.next_u64() % 8;
        let run = match kind {
            0 => 1 + rng.next_u64() % 40, // a stretch of bubbles
            1 => 1,                       // one bubble
            _ => 1 + rng.next_u64() % 12, // valid rows
        } as usize;
        let repeat = rng.next_u64().is_multiple_of(2);
        for _ in 0..run.min(rows - codes.len()) {
            let row = match (repeat && kind == 0, codes.last()) {
                (true, Some(last)) => last.clone(),
                _ => net
                    .inputs
                    .iter()
                    .zip(edges)
                    .map(|(p, e)| {
                        if rng.next_u64().is_multiple_of(4) && !e.is_empty() {
                            e[rng.next_u64() as usize % e.len()]
                        } else {
                            rng.next_u64() & p.format.mask()
                        }
                    })
                    .collect(),
            };
            codes.push(row);
            valid.push(kind > 1);
        }
    }
    let mut s = stimulus::from_codes(net, codes);
    for (row, v) in s.rows.iter_mut().zip(valid) {
        row.valid = v;
    }
    s
}

/// The rows of [`Stimuli::edges_first`], the inputs not swept taken from `random`'s rows.
fn edge_sweep(net: &Netlist, edges: &[Vec<u64>], random: &Stimulus, seed: u64) -> Stimulus {
    let rows = random.rows.len();
    let mut rng = SplitMix64::new(seed ^ 0x5eed);
    let mut codes: Vec<Vec<u64>> = Vec::new();
    for (p, list) in edges.iter().enumerate() {
        for &e in list {
            let mut row = random.rows[rng.next_u64() as usize % rows].codes.clone();
            row[p] = e;
            codes.push(row);
        }
    }
    // Pairs of edges for a few inputs; a pipeline with many (a shading pipeline's 25) would
    // make tens of thousands of rows, so it gets each input's edges on their own.
    if (2..=4).contains(&net.inputs.len()) {
        for (p, list) in edges.iter().enumerate() {
            for (q, other) in edges.iter().enumerate() {
                if q == p || other.is_empty() {
                    continue;
                }
                let ends = [other[0], *other.last().unwrap()];
                for &e in list {
                    for &end in &ends {
                        let mut row = random.rows[rng.next_u64() as usize % rows].codes.clone();
                        row[p] = e;
                        row[q] = end;
                        codes.push(row);
                    }
                }
            }
        }
    }
    let mut s = stimulus::from_codes(net, codes);
    for row in s.rows.iter_mut() {
        row.valid = !rng.next_u64().is_multiple_of(10);
    }
    s
}
