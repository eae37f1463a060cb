//! The random primitives of the multi-draw reservoir: per-slot coins,
//! uniform slot indices and the root of a shared threshold, each exact on
//! the grid of 2⁻⁵³.

use rand::Rng;

use crate::float::product_exceeds;
use crate::math;
use crate::uniform::open_closed;

/// 2⁻⁵³, the spacing of the uniforms of [`open_closed`].
pub(super) const UNIT: f64 = 1.0 / (1u64 << 53) as f64;

/// The K up to which the root of a threshold is the largest of K uniforms
/// (exact, ⌈K/4⌉ + 1 random words) rather than `exp(ln U / K)` (one word,
/// and about 13.5 ns of the pure-Rust `ln` and `exp`, rounded). Chosen by
/// measurement: at K = 16 the lanes made `multi` by push 0.91–0.93× as
/// long at M = 128 and 1024 (two alternating runs of `ris compare`), where
/// 8 had been chosen against the platform's faster `ln` and `exp`.
const MAX_OF_UNIFORMS: usize = 16;

/// Per-slot coins for a candidate of weight `w` at running sum `x`
/// (`0 ≤ w ≤ x`, `x > 0`): slot `i` of `n ≤ 64` takes it when its uniform
/// `u = (j + 1)·2⁻⁵³` (`j` 53 uniform bits, as in [`open_closed`]) has
/// `u · x ≤ w` exactly, so with probability `⌊2⁵³ w/x⌋ / 2⁵³`,
/// independently. Returns the mask of takers.
///
/// `k = ⌊fl(w/x)·2⁵³⌋` is within one of `⌊2⁵³ w/x⌋` (a relative error of
/// 2⁻⁵³ on a value at most 2⁵³), so `j < k − 1` takes and `j > k` does not;
/// only `j ∈ {k − 1, k}` needs the exact product. The bits of `j` are drawn
/// lazily: its top 15 bits come four to a random word, in the low 15 bits
/// of each 16-bit lane, and decide unless they are those of `k − 1` or `k`
/// (probability about 2⁻¹⁴); then its low 38 bits are drawn from a word of
/// their own. The four lanes of a word are compared at once: with the
/// lanes' top bits set, subtracting a lane value at most 2¹⁵ borrows from
/// no other lane, and leaves a lane's top bit clear exactly when the lane
/// was below it.
#[inline(always)]
pub(super) fn coin_mask<R: Rng + ?Sized>(n: usize, w: f64, x: f64, rng: &mut R) -> u64 {
    debug_assert!(n <= 64 && w <= x && x > 0.0);
    const SCALE: f64 = (1u64 << 53) as f64;
    // The low 15 bits of each lane, the top bit of each lane, one per lane.
    const LANES: u64 = 0x7fff_7fff_7fff_7fff;
    const TOPS: u64 = 0x8000_8000_8000_8000;
    const ONES: u64 = 0x0001_0001_0001_0001;
    // Gathers the top bits of the lanes, bits 0, 16, 32 and 48 after a
    // shift by 15, into bits 45 to 48 of the product (no two partial
    // products share a bit, so nothing carries).
    const GATHER: u64 = 1 | 1 << 15 | 1 << 30 | 1 << 45;
    let k = ((w / x) * SCALE).min(SCALE) as u64;
    let sure = k.saturating_sub(1);
    // A lane holds at most 0x7fff, so a `k` of 2⁵³ may be clamped there.
    let (high, top_of_k) = (sure >> 38, (k >> 38).min(0x7fff));
    let (high_lanes, top_lanes) = (high * ONES, top_of_k * ONES);
    let mut words = [0u64; 16];
    let (mut mask, mut close) = (0u64, 0u64);
    for (group, word) in words[..n.div_ceil(4)].iter_mut().enumerate() {
        *word = rng.next_u64() & LANES;
        // A lane's top bit: set when the lane is at least `high`, and when
        // it is at most `top_of_k`.
        let at_least_high = ((*word | TOPS) - high_lanes) & TOPS;
        let at_most_top = ((top_lanes | TOPS) - *word) & TOPS;
        let takers = (!at_least_high & TOPS) >> 15;
        mask |= ((takers.wrapping_mul(GATHER) >> 45) & 0xf) << (4 * group);
        close |= at_least_high & at_most_top;
    }
    // The lanes past n of the last word are dropped.
    let used = u64::MAX >> (64 - n);
    let mut mask = mask & used;
    if close != 0 {
        for i in 0..n {
            let top = (words[i / 4] >> (16 * (i % 4))) & 0x7fff;
            if (high..=top_of_k).contains(&top) {
                let j = (top << 38) | (rng.next_u64() >> 26);
                mask |= u64::from(j < sure || (j <= k && takes(j, w, x))) << i;
            }
        }
    }
    mask
}

/// One slot's coin for weight `w` at running sum `x`: a uniform `u` of
/// [`open_closed`] takes it when `u · x ≤ w` exactly, with probability
/// `⌊2⁵³ w/x⌋ / 2⁵³`, as a lane of [`coin_mask`] would. One random word.
#[inline]
pub(super) fn coin<R: Rng + ?Sized>(w: f64, x: f64, rng: &mut R) -> bool {
    !product_exceeds(open_closed(rng), x, w)
}

/// Whether the uniform `(j + 1)·2⁻⁵³` has `u · x ≤ w`, exactly: rounding is
/// monotone, so `fl(u·x)` above (below) `w` means `u·x` is above (below)
/// `w`; only a tie needs the exact product.
#[cold]
fn takes(j: u64, w: f64, x: f64) -> bool {
    let u = (j + 1) as f64 * UNIT;
    let product = u * x;
    product < w || (product == w && !product_exceeds(u, x, w))
}

/// A uniform integer in `0..n`, `n ≥ 1`, exactly (Lemire 2019: a widening
/// multiply, rejecting the low products that would bias it).
#[inline]
pub(super) fn below<R: Rng + ?Sized>(n: usize, rng: &mut R) -> usize {
    let n = n as u64;
    let mut product = u128::from(rng.next_u64()) * u128::from(n);
    if (product as u64) < n {
        let threshold = n.wrapping_neg() % n;
        while (product as u64) < threshold {
            product = u128::from(rng.next_u64()) * u128::from(n);
        }
    }
    (product >> 64) as usize
}

/// `V` distributed as the largest of K uniforms of [`open_closed`],
/// `P(V ≤ v) = v^K` on the grid of 2⁻⁵³.
///
/// For K = 1 it is one uniform of [`open_closed`]. For K ≤
/// [`MAX_OF_UNIFORMS`] it is that largest uniform, exactly, with its
/// bits drawn lazily: the top 16 bits of the K uniforms come four to a
/// random word; the largest of them is the top of `V`, and its low 37 bits
/// are the largest of the low bits of the uniforms that share that top
/// (usually one), drawn a word each. Beyond, `V = exp(ln U / K)` for one
/// fresh `U`, within a relative `(1 + 56/K)·2⁻⁵²` of the exact root
/// `U^(1/K)` when `ln` and `exp` are within 1 ulp, as `libm`'s are (the
/// 1.5 ulps of `ln U / K`, with `|ln U| ≤ 53 ln 2`, pass into `exp` as at
/// most `1.5 · 36.8/K` ulps).
#[inline(always)]
pub(super) fn root_uniform<R: Rng + ?Sized>(k: usize, rng: &mut R) -> f64 {
    if k == 1 {
        // The largest of one uniform is the uniform: one word, the jump
        // rule's.
        return open_closed(rng);
    }
    if k > MAX_OF_UNIFORMS {
        return math::exp(math::ln(open_closed(rng)) / k as f64);
    }
    // The tops of four lanes a word; the largest by a reduction, then how
    // many lanes share it, so that neither waits on the other lane by lane.
    let mut words = [0u64; MAX_OF_UNIFORMS / 4];
    let groups = k.div_ceil(4);
    for word in &mut words[..groups] {
        *word = rng.next_u64();
    }
    let top = |i: usize| (words[i / 4] >> (16 * (i % 4))) & 0xffff;
    let largest = (0..k).map(top).fold(0, u64::max);
    let sharing = (0..k).map(|i| u32::from(top(i) == largest)).sum::<u32>();
    let low = (0..sharing)
        .map(|_| rng.next_u64() >> 27)
        .max()
        .unwrap_or(0);
    (((largest << 37) | low) + 1) as f64 * UNIT
}

#[cfg(test)]
mod tests {
    use super::super::words::Words;
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(0xabc)
    }

    #[test]
    fn coins_are_exact_on_the_grid() {
        // w/x = 1/3: ⌊2⁵³/3⌋ uniforms take it. The uniform of j is
        // (j + 1)·2⁻⁵³, and slot 0's j has its top 15 bits in the first
        // word's low lane and its low 38 bits in the word after the coins.
        let takers = (1u64 << 53) / 3;
        for (j, taken) in [
            (0, true),
            (takers - 2, true),
            (takers - 1, true),
            (takers, false),
            (takers + 1, false),
            ((1 << 53) - 1, false),
        ] {
            let (top, low) = (j >> 38, j & ((1 << 38) - 1));
            // Lanes 1 to 3 all-ones: far above w/x, never taken.
            let first = 0xffff_ffff_ffff_0000 | top;
            let mut words = Words(vec![first, low << 26]);
            let mask = coin_mask(4, 1.0, 3.0, &mut words);
            assert_eq!(mask, u64::from(taken), "j = {j}");
        }
        // Every lane of 64 below w/x, and every lane above.
        assert_eq!(coin_mask(64, 1.0, 3.0, &mut Words(vec![0; 16])), u64::MAX);
        assert_eq!(coin_mask(64, 1.0, 3.0, &mut Words(vec![])), 0);
        assert_eq!(coin_mask(5, 3.0, 3.0, &mut Words(vec![])), 0b11111);
        assert_eq!(coin_mask(7, 0.0, 3.0, &mut Words(vec![0; 2])), 0);
    }

    /// Every lane of random words whose top 15 bits decide its coin (the
    /// same decision for the lowest and the highest low bits, decided
    /// exactly) gets that decision, at random `w/x` and lane counts.
    #[test]
    fn lanes_decide_as_their_exact_uniforms() {
        use rand::RngExt;
        let mut rng = rng();
        let mut decided = 0;
        for _ in 0..20_000 {
            let n: usize = rng.random_range(1..=64);
            let x = 1.0 + rng.random::<f64>();
            let w = x * rng.random::<f64>().powi(rng.random_range(1..4));
            let words: Vec<u64> = (0..n.div_ceil(4) + 64).map(|_| rng.next_u64()).collect();
            let mask = coin_mask(n, w, x, &mut Words(words.clone()));
            for i in 0..n {
                let top = (words[i / 4] >> (16 * (i % 4))) & 0x7fff;
                let take = |low: u64| {
                    let u = (((top << 38) | low) + 1) as f64 * UNIT;
                    !product_exceeds(u, x, w)
                };
                if take(0) == take((1 << 38) - 1) {
                    assert_eq!(
                        mask >> i & 1 == 1,
                        take(0),
                        "lane {i} of {n}, w/x {}",
                        w / x
                    );
                    decided += 1;
                }
            }
            if n < 64 {
                assert_eq!(mask >> n, 0, "no lane past n");
            }
        }
        assert!(decided > 300_000, "{decided}");
    }

    #[test]
    fn roots_span_their_ends() {
        for k in [1, 4, 5, 16, 64, 65, 1000] {
            assert_eq!(root_uniform(k, &mut Words(vec![])), 1.0, "k {k}");
        }
        for k in [1, 4, 5, 8, 9, MAX_OF_UNIFORMS] {
            assert_eq!(root_uniform(k, &mut Words(vec![0; 80])), UNIT, "k {k}");
        }
        for k in [MAX_OF_UNIFORMS + 1, 64] {
            let v = root_uniform(k, &mut Words(vec![0]));
            assert!((v / 2f64.powf(-53.0 / k as f64) - 1.0).abs() < 1e-15, "{v}");
        }
        // The largest of the tops, then of the low bits sharing it: lanes
        // 0 and 2 share the top 7, so two low words follow.
        let v = root_uniform(4, &mut Words(vec![0x0003_0007_0001_0007, 5 << 27, 9 << 27]));
        assert_eq!(v, ((7u64 << 37 | 9) + 1) as f64 * UNIT);
        let v = root_uniform(100, &mut Words(vec![0]));
        assert!((v - 2f64.powf(-53.0 / 100.0)).abs() < 1e-15, "{v}");
    }

    #[test]
    fn below_is_uniform_and_exact() {
        assert_eq!(below(7, &mut Words(vec![])), 6);
        assert_eq!(below(1, &mut Words(vec![0])), 0);
        // Word 0 has the low product 0, below 2⁶⁴ mod 3: rejected.
        assert_eq!(below(3, &mut Words(vec![0, 1 << 63])), 1);
        let mut rng = rng();
        let mut counts = [0u32; 5];
        for _ in 0..50_000 {
            counts[below(5, &mut rng)] += 1;
        }
        // 10 000 expected each, sd 89: 6 sd bound a false alarm at 1e-8.
        assert!(
            counts.iter().all(|&c| c.abs_diff(10_000) < 540),
            "{counts:?}"
        );
    }
}
