//! Timing in blocks of interleaved repeats: each block times every item
//! once, so load that comes and goes on a shared machine falls on all
//! items of a block alike; each time is the median over blocks, and its
//! interval is taken over blocks too, so it includes the run-to-run noise.

use super::budget::Budget;
use super::clock::{Stopwatch, Work};
use super::report::Interval;

/// The fewest blocks that give a 95% interval for a median: with n
/// blocks, `[min, max]` covers the median with probability `1 − 2^(1−n)`,
/// which is 96.9% at n = 6 and 93.8% at n = 5.
pub(super) const MIN_BLOCKS: usize = 6;

/// The most blocks run, however large the budget.
pub(super) const MAX_BLOCKS: usize = 15;

/// The rank j, from each end, of the distribution-free 95% interval
/// `[x₍ⱼ₎, x₍ₙ₊₁₋ⱼ₎]` for the median of n values: the largest j with
/// `2·P(Bin(n, ½) ≤ j − 1) ≤ 0.05`, or 1 when even `[min, max]` falls
/// short (n < 6).
fn rank(n: usize) -> usize {
    let total = 2f64.powi(n as i32);
    let mut below = 0.0; // P(Bin(n, ½) ≤ j − 1) · 2ⁿ
    let mut choose = 1.0; // C(n, j − 1)
    let mut j = 1;
    while j < n.div_ceil(2) {
        below += choose;
        choose *= (n - (j - 1)) as f64 / j as f64;
        if 2.0 * (below + choose) / total > 0.05 {
            break;
        }
        j += 1;
    }
    j
}

/// The median of `values` with its distribution-free 95% interval over
/// them (see [`rank`]).
pub(super) fn median_interval(values: &[f64]) -> Interval {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = (sorted[(n - 1) / 2] + sorted[n / 2]) / 2.0;
    let j = rank(n);
    Interval {
        value: median,
        low: sorted[j - 1],
        high: sorted[n - j],
    }
}

/// Seconds per unit of each item in each block: `times[item][block]`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Blocks {
    times: Vec<Vec<f64>>,
}

impl Blocks {
    /// The number of blocks run.
    pub(super) fn count(&self) -> usize {
        self.times.first().map_or(0, Vec::len)
    }

    /// An item's seconds per unit: the median over blocks.
    pub(super) fn seconds(&self, item: usize) -> Interval {
        median_interval(&self.times[item])
    }

    /// `t_a / t_b` block by block, its median and interval over blocks:
    /// the two were timed side by side in each block, so load common to
    /// a block cancels and load that differs is in the spread.
    pub(super) fn ratio(&self, a: usize, b: usize) -> Interval {
        self.paired(a, b, |x, y| x / y)
    }

    /// `f(t_a, t_b)` block by block, its median and interval over blocks.
    pub(super) fn paired(&self, a: usize, b: usize, f: impl Fn(f64, f64) -> f64) -> Interval {
        let values: Vec<f64> = self.times[a]
            .iter()
            .zip(&self.times[b])
            .map(|(&x, &y)| f(x, y))
            .collect();
        median_interval(&values)
    }
}

/// Times `counts[i]` units of every item i per block, by `run(i, count)`,
/// in up to `planned` blocks, each starting one item further on so that
/// no item is always first; a block runs only if the last block's time
/// (at first `predicted`) fits in the budget's `left()`, less `keep` once
/// [`MIN_BLOCKS`] have run (the fewest may spend what is kept back).
pub(super) fn run_blocks<S: Stopwatch>(
    budget: &mut Budget<'_, S>,
    counts: &[u64],
    (planned, predicted, keep): (usize, f64, f64),
    mut run: impl FnMut(usize, u64) -> Work,
) -> Blocks {
    let items = counts.len();
    let mut times = vec![Vec::with_capacity(planned); items];
    let mut last = predicted;
    for block in 0..planned {
        let kept = if block < MIN_BLOCKS { 0.0 } else { keep };
        if last > budget.left() - kept {
            break;
        }
        let before = budget.spent();
        for step in 0..items {
            let item = (block + step) % items;
            let seconds = budget.time(|| run(item, counts[item]));
            times[item].push(seconds / counts[item] as f64);
        }
        last = budget.spent() - before;
    }
    Blocks { times }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_give_at_least_95_percent() {
        // n = 6: [min, max], 1 − 2/64 = 96.9%; n = 9: ranks 2 and 8,
        // 1 − 2·10/512 = 96.1%; n = 15: ranks 4 and 12, 1 − 2·576/32768
        // = 96.5%.
        assert_eq!([2, 5, 6, 8, 9, 15].map(rank), [1, 1, 1, 1, 2, 4]);
    }

    #[test]
    fn median_and_its_interval() {
        let i = median_interval(&[5.0, 1.0, 4.0, 2.0, 3.0, 9.0, 6.0, 8.0, 7.0]);
        assert_eq!((i.value, i.low, i.high), (5.0, 2.0, 8.0));
        let i = median_interval(&[4.0, 1.0, 3.0, 2.0]);
        assert_eq!((i.value, i.low, i.high), (2.5, 1.0, 4.0));
    }

    #[test]
    fn ratios_pair_the_blocks() {
        // Block 2 runs twice as slow for both items: the ratio is 1/2 in
        // every block.
        let blocks = Blocks {
            times: vec![vec![1.0, 2.0, 1.0], vec![2.0, 4.0, 2.0]],
        };
        let r = blocks.ratio(0, 1);
        assert_eq!((r.value, r.low, r.high), (0.5, 0.5, 0.5));
        assert_eq!(blocks.seconds(1).value, 2.0);
        assert_eq!(blocks.count(), 3);
    }
}
