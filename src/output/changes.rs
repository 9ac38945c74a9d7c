//! Which traced signals changed since the last cycle, for the waveform writers: the values are
//! compared with the last cycle's a block of 64 signals at a time, into a bit mask, rather than
//! one branch per signal (with random data a branch per signal is mispredicted about as often
//! as a signal changes).

use crate::component::Primitive;
use crate::netlist::{Driver, Netlist};

/// Signals compared in one block: one bit of a mask each.
pub(super) const BLOCK: usize = 64;

/// The last cycle's values of the signals a waveform watches, and which those are.
#[derive(Clone)]
pub(super) struct Changes {
    /// One bit per signal, set for those watched (traced, and not constant).
    watched: Vec<u64>,
    /// Every signal's value at the last cycle scanned, padded to whole blocks.
    previous: Vec<u64>,
    signals: usize,
    compare: Compare,
}

impl Changes {
    /// Watches those of `netlist`'s signals `traced` that are not constants (a constant is
    /// written once, with the first cycle).
    pub(super) fn of_traced(netlist: &Netlist, traced: impl IntoIterator<Item = usize>) -> Changes {
        let constant = |s: usize| matches!(netlist.signals[s].driver, Driver::Node(n) if matches!(netlist.nodes[n].kind, Primitive::Const(_)));
        let watched = traced.into_iter().filter(|&s| !constant(s));
        Changes::new(netlist.signals.len(), watched)
    }

    /// Watches `watched` (signal indices below `signals`).
    pub(super) fn new(signals: usize, watched: impl IntoIterator<Item = usize>) -> Changes {
        let blocks = signals.div_ceil(BLOCK);
        let mut bits = vec![0u64; blocks];
        for s in watched {
            assert!(s < signals, "a watched signal is a signal");
            bits[s / BLOCK] |= 1 << (s % BLOCK);
        }
        Changes {
            watched: bits,
            previous: vec![0; blocks * BLOCK],
            signals,
            compare: Compare::detect(),
        }
    }

    /// Takes `values` (every signal's, in signal order) as the last cycle's.
    pub(super) fn reset(&mut self, values: &[u64]) {
        self.previous[..self.signals].copy_from_slice(&values[..self.signals]);
    }

    /// Whether the blocks are compared with AVX2 (the processor has it).
    pub(super) fn has_avx2(&self) -> bool {
        match self.compare {
            Compare::Plain => false,
            #[cfg(target_arch = "x86_64")]
            Compare::Avx2 => true,
        }
    }

    /// Calls `changed` for every watched signal whose value differs from the last cycle's,
    /// in signal order (each below the `signals` it was made for), then takes `values` as
    /// the last cycle's. `changed(state, signal, value)` returns the state the next call is
    /// given (a writer's position, kept in a register rather than written back on every
    /// change); the last is returned.
    #[inline]
    pub(super) fn scan<S>(
        &mut self,
        values: &[u64],
        state: S,
        changed: impl FnMut(S, usize, u64) -> S,
    ) -> S {
        self.scan_blocks(values, state, |_, _| {}, changed)
    }

    /// [`Changes::scan`], also setting the bits of the signals that changed in `marks` (bit
    /// `s % BLOCK` of `marks[s / BLOCK]` for signal `s`).
    #[inline]
    pub(super) fn scan_marking<S>(
        &mut self,
        values: &[u64],
        marks: &mut [u64],
        state: S,
        changed: impl FnMut(S, usize, u64) -> S,
    ) -> S {
        self.scan_blocks(values, state, |b, mask| marks[b] |= mask, changed)
    }

    /// [`Changes::scan`], giving `block(b, mask)` each block's mask of changed signals.
    #[inline(always)]
    fn scan_blocks<S>(
        &mut self,
        values: &[u64],
        mut state: S,
        mut block: impl FnMut(usize, u64),
        mut changed: impl FnMut(S, usize, u64) -> S,
    ) -> S {
        let values = &values[..self.signals];
        let blocks = values
            .chunks(BLOCK)
            .zip(self.previous.chunks_exact_mut(BLOCK));
        for (b, ((now, before), &watched)) in blocks.zip(&self.watched).enumerate() {
            let mut mask = self.compare.exchange(now, before) & watched;
            block(b, mask);
            while mask != 0 {
                let k = mask.trailing_zeros() as usize;
                debug_assert!(k < now.len());
                // SAFETY: a block's mask has bits only below its length (see
                // `Compare::exchange`).
                let value = unsafe { *now.get_unchecked(k) };
                state = changed(state, b * BLOCK + k, value);
                mask &= mask - 1;
            }
        }
        state
    }
}

/// How blocks are compared: with AVX2 where the processor has it (four signals an
/// instruction), or word by word.
#[derive(Clone, Copy)]
enum Compare {
    Plain,
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Compare {
    fn detect() -> Compare {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Compare::Avx2;
        }
        Compare::Plain
    }

    /// A mask of the positions where `now` (at most 64 values) differs from `before`, whose
    /// first `now.len()` words then become `now`'s.
    #[inline]
    fn exchange(self, now: &[u64], before: &mut [u64]) -> u64 {
        match self {
            Compare::Plain => exchange_words(now, before, 0),
            // SAFETY: the processor has AVX2 (detected at run time).
            #[cfg(target_arch = "x86_64")]
            Compare::Avx2 => unsafe { exchange_avx2(now, before) },
        }
    }
}

/// [`Compare::exchange`] a word at a time, from word `from` on.
#[inline(always)]
fn exchange_words(now: &[u64], before: &mut [u64], from: usize) -> u64 {
    let mut mask = 0u64;
    for k in from..now.len() {
        mask |= u64::from(now[k] != before[k]) << k;
        before[k] = now[k];
    }
    mask
}

/// [`Compare::exchange`] by AVX2: four words compared and kept at once, the rest a word at a
/// time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn exchange_avx2(now: &[u64], before: &mut [u64]) -> u64 {
    use std::arch::x86_64::{
        __m256i, _mm256_castsi256_pd, _mm256_cmpeq_epi64, _mm256_loadu_si256, _mm256_movemask_pd,
        _mm256_storeu_si256,
    };
    assert!(now.len() <= before.len().min(64));
    let quads = now.len() / 4;
    let mut same = 0u64;
    for q in 0..quads {
        // SAFETY: words 4·q to 4·q + 3 are in both slices (asserted above), read and written
        // unaligned.
        let equal = unsafe {
            let new = now.as_ptr().add(4 * q).cast::<__m256i>();
            let old = before.as_mut_ptr().add(4 * q).cast::<__m256i>();
            let (a, b) = (_mm256_loadu_si256(new), _mm256_loadu_si256(old));
            _mm256_storeu_si256(old, a);
            _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpeq_epi64(a, b)))
        };
        same |= (equal as u64) << (4 * q);
    }
    // The quads' differing bits (none without a quad: a shift by 64 would overflow).
    let quads_differ = match quads {
        0 => 0,
        _ => !same & (u64::MAX >> (64 - 4 * quads)),
    };
    quads_differ | exchange_words(now, before, 4 * quads)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_watched_signals_that_changed_are_reported_in_order() {
        // Word by word, and as this processor compares (AVX2 where it has it).
        for compare in [Compare::Plain, Compare::detect()] {
            // 150 signals: three blocks, the last one short.
            let signals = 150;
            let watched: Vec<usize> = (0..signals).filter(|s| s % 3 != 1).collect();
            let mut changes = Changes::new(signals, watched.iter().copied());
            changes.compare = compare;
            let first: Vec<u64> = (0..signals as u64).map(|s| s * 7).collect();
            changes.reset(&first);
            let mut seed = 0x9E37_79B9_7F4A_7C15u64;
            let mut last = first;
            for _ in 0..200 {
                let now: Vec<u64> = last
                    .iter()
                    .map(|&v| {
                        seed ^= seed << 13;
                        seed ^= seed >> 7;
                        seed ^= seed << 17;
                        if seed.is_multiple_of(5) {
                            seed >> 11
                        } else {
                            v
                        }
                    })
                    .collect();
                let want: Vec<(usize, u64)> = watched
                    .iter()
                    .filter(|&&s| now[s] != last[s])
                    .map(|&s| (s, now[s]))
                    .collect();
                let mut got = Vec::new();
                let mut marks = vec![1u64 << 63; signals.div_ceil(BLOCK)];
                if seed.is_multiple_of(2) {
                    changes.scan(&now, (), |(), s, v| got.push((s, v)));
                    marks = want.iter().fold(marks, |mut m, &(s, _)| {
                        m[s / BLOCK] |= 1 << (s % BLOCK);
                        m
                    });
                } else {
                    changes.scan_marking(&now, &mut marks, (), |(), s, v| got.push((s, v)));
                }
                assert_eq!(got, want);
                // The marks are those already set and the changed signals'.
                for (b, &m) in marks.iter().enumerate() {
                    let changed = want.iter().filter(|&&(s, _)| s / BLOCK == b);
                    let want_marks = changed.fold(1 << 63, |m, &(s, _)| m | 1 << (s % BLOCK));
                    assert_eq!(m, want_marks, "block {b}");
                }
                assert!((0..signals).all(|s| changes.previous[s] == now[s]));
                last = now;
            }
        }
    }
}
