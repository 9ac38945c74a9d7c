//! What a render skips, and the naive raster scan it is measured against.
//!
//! - Background: the front end hands over covered pixels only; a background pixel is no cycle.
//! - Reuse: where [`crate::netlist::pure_latency`] proves the pipeline a pure function of its
//!   inputs delayed by its latency, each distinct input row is simulated once and its result
//!   given to every pixel with that row ([`Cache`] says how rows are matched).
//! - The kernel's own skipping: a segment whose sources did not change is not evaluated, and
//!   stretches of bubbles into a resting pipeline are counted, not stepped.
//!
//! [`Mode::NoSkip`] turns all of it off: one cycle per pixel of the image in raster order,
//! background pixels as bubbles (codes 0), every op evaluated every cycle, no reuse. Both give
//! the same output codes for every covered pixel (tested on every shipped scene).

use super::{simulate_streams, stream_rows, Rows, Simulated};
use crate::error::Result;
use crate::kernel::{Options, Program, Stream, LANES};
use crate::scene::Frame;
use std::collections::HashMap;

/// How a render runs the pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Covered pixels only, identical rows reused (with this cache) where that is proven, and
    /// the kernel's skipping on.
    Skip(Cache),
    /// The naive raster scan: every pixel a cycle, every op every cycle, no reuse.
    NoSkip,
}

/// How identical input rows are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Cache {
    /// No reuse: every covered pixel is a row.
    Off,
    /// A row equal to the row just before it (in raster order) reuses its result.
    Runs,
    /// Every row equal to any earlier row reuses its result (a hash map over the rows' codes).
    Map,
}

/// The distinct rows of a stream and, for each original row, the distinct row it is.
#[derive(Clone, Debug, PartialEq)]
pub struct Distinct {
    /// The distinct rows' codes, `distinct × inputs`.
    pub codes: Vec<u64>,
    /// For each original row, the index of its distinct row.
    pub of_row: Vec<u32>,
}

impl Distinct {
    /// The rows of `rows` matched by `cache`.
    pub fn new(rows: &Rows, cache: Cache) -> Distinct {
        let k = rows.inputs.max(1);
        let mut codes = Vec::new();
        let mut of_row = Vec::with_capacity(rows.len());
        match cache {
            Cache::Off => {
                codes.extend_from_slice(&rows.codes);
                of_row.extend(0..rows.len() as u32);
            }
            Cache::Runs => {
                let mut last: Option<&[u64]> = None;
                for row in rows.codes.chunks(k) {
                    if last != Some(row) {
                        codes.extend_from_slice(row);
                        last = Some(row);
                    }
                    of_row.push((codes.len() / k) as u32 - 1);
                }
            }
            Cache::Map => {
                let mut seen: HashMap<&[u64], u32> = HashMap::with_capacity(rows.len());
                for row in rows.codes.chunks(k) {
                    let next = (codes.len() / k) as u32;
                    let index = *seen.entry(row).or_insert(next);
                    if index == next {
                        codes.extend_from_slice(row);
                    }
                    of_row.push(index);
                }
            }
        }
        Distinct { codes, of_row }
    }

    /// Number of distinct rows.
    pub fn len(&self, inputs: usize) -> usize {
        self.codes.len() / inputs.max(1)
    }
}

/// A render's simulation and what it skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct Shaded {
    /// Every covered pixel's output codes, in raster order, and the cycles and ops of the run.
    pub sim: Simulated,
    /// Covered pixels given another pixel's result instead of being simulated.
    pub pixels_reused: usize,
    /// What [`Mode::NoSkip`] would have evaluated minus what was (0 with `NoSkip`).
    pub ops_skipped: u64,
}

/// Simulates a frame's covered pixels (`rows`, from [`super::quantise`]) in `mode`; `pure` is
/// [`crate::netlist::pure_latency`]'s verdict (reuse needs `Ok`). `tick(n)` is called as rows
/// complete.
pub fn shade(
    program: &Program,
    pure: &std::result::Result<u32, String>,
    frame: &Frame,
    rows: &Rows,
    mode: Mode,
    tick: &mut dyn FnMut(u64),
) -> Result<Shaded> {
    let plan = Plan::new(pure, frame, rows, mode);
    let part = plan.simulate(program, 0..plan.units(), tick)?;
    Ok(plan.finish(program, frame, rows, vec![part]))
}

/// The streams a render in one [`Mode`] hands the kernel, cut into units of `LANES` streams
/// (a lockstep group of the lane engine) that a shard (`--shard K/N`) takes a range of.
pub struct Plan {
    streams: Vec<Stream>,
    options: Options,
    /// The distinct rows behind the streams (`None`: the raster scan of [`Mode::NoSkip`]).
    distinct: Option<Distinct>,
}

/// The results of a range of a [`Plan`]'s units.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Part {
    /// The range's valid rows' outputs, the ops it evaluated and the cycles its signals held.
    pub sim: Simulated,
    /// Cycles after the range's last row entered until its last result (`None`: no stream).
    pub drain: Option<u64>,
}

impl Plan {
    /// The streams `mode` simulates.
    pub fn new(
        pure: &std::result::Result<u32, String>,
        frame: &Frame,
        rows: &Rows,
        mode: Mode,
    ) -> Plan {
        match mode {
            Mode::NoSkip => Plan {
                streams: raster(frame, rows),
                options: Options {
                    skip_stages: false,
                    skip_stretches: false,
                    ..Options::default()
                },
                distinct: None,
            },
            Mode::Skip(cache) => {
                let cache = if pure.is_ok() { cache } else { Cache::Off };
                let distinct = Distinct::new(rows, cache);
                let n = distinct.len(rows.inputs);
                Plan {
                    streams: streams_of(&distinct.codes, rows.inputs, n),
                    options: Options::default(),
                    distinct: Some(distinct),
                }
            }
        }
    }

    /// Number of units.
    pub fn units(&self) -> usize {
        self.streams.len().div_ceil(LANES)
    }

    /// Simulates the streams of `units`.
    pub fn simulate(
        &self,
        program: &Program,
        units: std::ops::Range<usize>,
        tick: &mut dyn FnMut(u64),
    ) -> Result<Part> {
        let from = (units.start * LANES).min(self.streams.len());
        let to = (units.end * LANES).min(self.streams.len());
        let streams = &self.streams[from..to];
        let sim = simulate_streams(program, streams, self.options, tick)?;
        let rows: u64 = streams.iter().map(|s| s.rows() as u64).sum();
        let drain = (!streams.is_empty()).then(|| sim.cycles - rows);
        Ok(Part { sim, drain })
    }

    /// Every covered pixel's results from the parts of consecutive ranges covering every unit,
    /// first range first.
    pub fn finish(
        &self,
        program: &Program,
        frame: &Frame,
        rows: &Rows,
        parts: Vec<Part>,
    ) -> Shaded {
        let drain = parts.iter().rev().find_map(|p| p.drain).unwrap_or(0);
        let entered: u64 = self.streams.iter().map(|s| s.rows() as u64).sum();
        let mut once = Simulated {
            cycles: entered + drain,
            ..Simulated::default()
        };
        for part in parts {
            once.width = once.width.max(part.sim.width);
            once.outputs.extend(part.sim.outputs);
            once.ops_evaluated += part.sim.ops_evaluated;
            once.held
                .resize(once.held.len().max(part.sim.held.len()), 0);
            for (total, count) in once.held.iter_mut().zip(&part.sim.held) {
                *total += count;
            }
        }
        let Some(distinct) = &self.distinct else {
            return Shaded {
                sim: once,
                pixels_reused: 0,
                ops_skipped: 0,
            };
        };
        let n = distinct.len(rows.inputs);
        let width = once.width;
        let mut outputs = Vec::with_capacity(rows.len() * width);
        for &d in &distinct.of_row {
            let d = d as usize;
            outputs.extend_from_slice(&once.outputs[d * width..(d + 1) * width]);
        }
        // The pipeline's latency shows as the drain of a stream of valid rows.
        let naive = naive_ops(
            program,
            frame,
            drain,
            program.batch_group(Options::default()),
        );
        Shaded {
            pixels_reused: rows.len() - n,
            ops_skipped: naive.saturating_sub(once.ops_evaluated),
            sim: Simulated { outputs, ..once },
        }
    }
}

/// Valid rows `codes` (`rows × inputs`) cut into streams.
pub(super) fn streams_of(codes: &[u64], inputs: usize, rows: usize) -> Vec<Stream> {
    let per = stream_rows(rows) * inputs.max(1);
    codes
        .chunks(per)
        .map(|codes| Stream {
            codes: codes.to_vec(),
            valid: vec![true; codes.len() / inputs.max(1)],
        })
        .collect()
}

/// The image's pixel indices `y × width + x` of each stream of the raster scan.
fn raster_streams(frame: &Frame) -> impl Iterator<Item = std::ops::Range<usize>> {
    let pixels = frame.width * frame.height;
    let per = stream_rows(pixels);
    (0..pixels.div_ceil(per)).map(move |s| s * per..((s + 1) * per).min(pixels))
}

/// The naive raster scan's streams: every pixel of the image a row, background as bubbles
/// with codes 0.
fn raster(frame: &Frame, rows: &Rows) -> Vec<Stream> {
    let k = rows.inputs;
    let mut covered = frame.samples.iter().enumerate().peekable();
    raster_streams(frame)
        .map(|range| {
            let mut stream = Stream {
                codes: vec![0; range.len() * k],
                valid: vec![false; range.len()],
            };
            while let Some((r, s)) = covered
                .next_if(|(_, s)| range.contains(&(s.y as usize * frame.width + s.x as usize)))
            {
                let at = s.y as usize * frame.width + s.x as usize - range.start;
                stream.codes[at * k..(at + 1) * k].copy_from_slice(&rows.codes[r * k..(r + 1) * k]);
                stream.valid[at] = true;
            }
            stream
        })
        .collect()
}

/// The ops [`Mode::NoSkip`] evaluates on `frame`, given the pipeline's latency: per lockstep
/// group of raster streams, every op at power-on and in every cycle until its last stream ends
/// (at its last row, or `latency + 1` cycles after its last valid row).
fn naive_ops(program: &Program, frame: &Frame, latency: u64, lockstep: usize) -> u64 {
    let mut covered = vec![false; frame.width * frame.height];
    for s in &frame.samples {
        covered[s.y as usize * frame.width + s.x as usize] = true;
    }
    let ends: Vec<u64> = raster_streams(frame)
        .map(|range| {
            let rows = range.len() as u64;
            match covered[range.clone()].iter().rposition(|&c| c) {
                Some(r) => rows.max(r as u64 + latency + 1),
                None => rows,
            }
        })
        .collect();
    ends.chunks(lockstep)
        .map(|group| program.ops() as u64 * (group.iter().max().expect("a group") + 1))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::{Cache, Distinct};
    use crate::render::Rows;

    #[test]
    fn each_cache_finds_the_rows_it_promises() {
        // Rows of two inputs: a, a, b, a, b, b.
        let (a, b) = ([1, 2], [3, 4]);
        let rows = Rows {
            inputs: 2,
            reals: Vec::new(),
            codes: [a, a, b, a, b, b].concat(),
        };
        let off = Distinct::new(&rows, Cache::Off);
        assert_eq!(
            (off.codes, off.of_row),
            (rows.codes.clone(), vec![0, 1, 2, 3, 4, 5])
        );
        let runs = Distinct::new(&rows, Cache::Runs);
        assert_eq!(runs.codes, [a, b, a, b].concat());
        assert_eq!(runs.of_row, [0, 0, 1, 2, 3, 3]);
        let map = Distinct::new(&rows, Cache::Map);
        assert_eq!(map.codes, [a, b].concat());
        assert_eq!(map.of_row, [0, 0, 1, 0, 1, 1]);
        assert_eq!(map.len(2), 2);
        let none = Distinct::new(&Rows::default(), Cache::Map);
        assert!(none.codes.is_empty() && none.of_row.is_empty());
    }
}
