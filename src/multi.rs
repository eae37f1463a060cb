//! K independent weighted draws from one pass over one stream.

use rand::Rng;

use crate::error::{WeightError, is_valid_weight};
use crate::float::product_exceeds;
use crate::reservoir::{contribution_weight, probability};
use crate::slice::{select_sorted, slice_sum, two_pass};
use crate::sum::{BLOCK, LIMIT, WeightSum, block_sum};
use crate::uniform::open_closed;

/// 2⁻⁵³, the spacing of the uniforms of [`open_closed`].
const UNIT: f64 = 1.0 / (1u64 << 53) as f64;

/// The first `DIRECT · K` candidates are decided directly, by per-slot
/// coins, without a threshold. Chosen by measurement.
const DIRECT: f64 = 1.0;

/// The K up to which the root of a threshold is the largest of K uniforms
/// (exact, ⌈K/4⌉ + 1 random words) rather than `exp(ln U / K)` (one word,
/// and about 13 ns of `ln` and `exp`, rounded). Chosen by measurement: the
/// lanes cost more than `ln` and `exp` beyond 8, most when K is known only
/// at run time.
const MAX_OF_UNIFORMS: usize = 8;

/// The K up to which a crossing with `K p ≥ 1` draws its slots by coins
/// (K/4 random words a round) rather than by inversion.
const COINS_UP_TO: usize = 64;

/// One draw of a multi-draw reservoir: its sample and the sample's weight.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Slot<T> {
    pub(crate) sample: Option<T>,
    pub(crate) weight: f64,
    /// This slot's entry of a permutation of the slot indices, kept from
    /// crossing to crossing, from which the partial Fisher–Yates draws the
    /// slots to replace.
    order: usize,
}

impl<T> Slot<T> {
    pub(crate) const EMPTY: Slot<T> = Slot {
        sample: None,
        weight: 0.0,
        order: 0,
    };
}

/// Per-slot coins for a candidate of weight `w` at running sum `x`
/// (`0 ≤ w ≤ x`, `x > 0`): slot `i` of `n ≤ 64` takes it when its uniform
/// `u = (j + 1)·2⁻⁵³` of [`open_closed`] (`j` the 53 bits of a word) has
/// `u · x ≤ w` exactly, so with probability `⌊2⁵³ w/x⌋ / 2⁵³`,
/// independently. Returns the mask of takers.
///
/// `k = ⌊fl(w/x)·2⁵³⌋` is within one of `⌊2⁵³ w/x⌋` (a relative error of
/// 2⁻⁵³ on a value at most 2⁵³), so `j < k − 1` takes and `j > k` does not;
/// only `j ∈ {k − 1, k}` needs the exact product. The bits of `j` are drawn
/// lazily: its top 16 bits come four to a random word and decide unless they
/// are those of `k − 1` or `k` (probability about 2⁻¹⁶); then its low 37
/// bits are drawn from a word of their own.
#[inline(always)]
fn coin_mask<R: Rng + ?Sized>(n: usize, w: f64, x: f64, rng: &mut R) -> u64 {
    debug_assert!(n <= 64 && w <= x && x > 0.0);
    const SCALE: f64 = (1u64 << 53) as f64;
    let k = ((w / x) * SCALE).min(SCALE) as u64;
    let sure = k.saturating_sub(1);
    let (high, top_of_k) = (sure >> 37, k >> 37);
    let mut words = [0u64; 16];
    let (mut mask, mut close) = (0u64, false);
    for (group, word) in words[..n.div_ceil(4)].iter_mut().enumerate() {
        *word = rng.next_u64();
        for lane in 0..4 {
            let top = (*word >> (16 * lane)) & 0xffff;
            mask |= u64::from(top < high) << (4 * group + lane);
            close |= top.wrapping_sub(high) <= top_of_k - high;
        }
    }
    // The lanes past n of the last word are dropped.
    let used = u64::MAX >> (64 - n);
    let mut mask = mask & used;
    if close {
        for i in 0..n {
            let top = (words[i / 4] >> (16 * (i % 4))) & 0xffff;
            if top.wrapping_sub(high) <= top_of_k - high {
                let j = (top << 37) | (rng.next_u64() >> 27);
                mask |= u64::from(j < sure || (j <= k && takes(j, w, x))) << i;
            }
        }
    }
    mask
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
fn below<R: Rng + ?Sized>(n: usize, rng: &mut R) -> usize {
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
/// For K ≤ [`MAX_OF_UNIFORMS`] it is that largest uniform, exactly, with its
/// bits drawn lazily: the top 16 bits of the K uniforms come four to a
/// random word; the largest of them is the top of `V`, and its low 37 bits
/// are the largest of the low bits of the uniforms that share that top
/// (usually one), drawn a word each. Beyond, `V = exp(ln U / K)` for one
/// fresh `U`, within a relative `(1 + 56/K)·2⁻⁵²` of the exact root
/// `U^(1/K)` when `ln` and `exp` are within 1 ulp, as glibc's are (the
/// 1.5 ulps of `ln U / K`, with `|ln U| ≤ 53 ln 2`, pass into `exp` as at
/// most `1.5 · 36.8/K` ulps).
#[inline(always)]
fn root_uniform<R: Rng + ?Sized>(k: usize, rng: &mut R) -> f64 {
    if k > MAX_OF_UNIFORMS {
        return (open_closed(rng).ln() / k as f64).exp();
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

/// The number `r ∈ 1..=k` of slots a crossing replaces: Binomial(k, p)
/// conditioned on `r ≥ 1`, by inversion of `u ∈ (0, 1]`: the least `r`
/// with `u ≤ P(1) + … + P(r)`, where
/// `P(1) = k p (1 − p)^(k−1) / (1 − (1 − p)^k)` and
/// `P(i + 1) / P(i) = (k − i)/(i + 1) · p/(1 − p)`.
///
/// For `k ≥ 2`, `0 < p ≤ 1/2` and `k p ≤ 64`, so that `(1 − p)^(k−1)` is at
/// least `e^(−96)` and no term underflows. A `u` at most a rigorous lower
/// bound of `P(1)` ([`single_bound`]) gives `r = 1` exactly and at once;
/// otherwise (with probability about `P(r ≥ 2)`) [`invert`] evaluates the
/// terms in floating point.
#[inline]
pub(crate) fn truncated_binomial(k: usize, p: f64, u: f64) -> usize {
    debug_assert!(k >= 2 && p > 0.0 && p <= 0.5 && k as f64 * p <= 64.0);
    if single_bound(k as f64, p, u) {
        return 1;
    }
    invert(k, p, u)
}

/// The inversion of [`truncated_binomial`] in floating point:
/// `1 − (1 − p)^k` as `−expm1(k · ln1p(−p))`, so that a small `p` keeps its
/// digits; each term within a few ulps, `k` of them at most.
#[cold]
fn invert(k: usize, p: f64, u: f64) -> usize {
    let n = k as f64;
    let log_q = (-p).ln_1p();
    let some = -(n * log_q).exp_m1();
    let mut term = n * p * ((n - 1.0) * log_q).exp() / some;
    let ratio = p / (1.0 - p);
    let (mut r, mut cumulative) = (1, term);
    while u > cumulative && r < k {
        term *= ratio * (k - r) as f64 / (r + 1) as f64;
        r += 1;
        cumulative += term;
    }
    r
}

/// Whether `u` is at most a lower bound of
/// `P(r = 1 | r ≥ 1) = n p q^(n−1) / (1 − q^n)`, `q = 1 − p`, for `n ≥ 2`
/// and `0 < p`: a bound below it by `O((np)³)` while `(n − 1)p ≤ 1`, and
/// none (false) beyond.
///
/// By the Bonferroni inequalities for the union of n independent events
/// of probability p, `1 − q^n ≤ S₁ − S₂ + S₃` with `S_i = C(n, i) p^i`, and
/// likewise `q^(n−1) ≥ 1 − S₁' + S₂' − S₃'` over n − 1 events. Dividing by
/// `n p`, with `a = (n − 1)p`, `b = (n − 2)p` and `c = (n − 3)p`:
/// `P(1) ≥ N / D` with `N = 1 − a + ab/2 − abc/6` and `D = 1 − a/2 + ab/6`.
/// With `a ≤ 1` every term is at most 1 and `D ∈ [1/2, 1]`, so `N`, `D` and
/// `u · D` (with 1/6 rounded too) are each within 8 ulps of 1 of their
/// exact values, which the margin covers: `u·D ≤ N − 2⁻⁴⁶` implies
/// `u ≤ N/D` exactly.
#[inline]
fn single_bound(n: f64, p: f64, u: f64) -> bool {
    let (a, b, c) = ((n - 1.0) * p, (n - 2.0) * p, (n - 3.0) * p);
    // n = 2 has no S₂' and S₃', n = 3 no S₃': b = 0 or c ≤ 0 there.
    const SIXTH: f64 = 1.0 / 6.0;
    let ab = a * b;
    let numerator = 1.0 - a + 0.5 * ab - SIXTH * ab * c.max(0.0);
    let denominator = 1.0 - 0.5 * a + SIXTH * ab;
    a <= 1.0 && u * denominator <= numerator - 64.0 * f64::EPSILON
}

/// Puts the candidate into `slot`, building it on the first call of a push
/// and cloning it after.
#[inline]
fn put<T: Clone, F: FnOnce() -> T>(
    slot: &mut Slot<T>,
    built: &mut Option<T>,
    make: &mut Option<F>,
    weight: f64,
) {
    if built.is_none() {
        *built = make.take().map(|make| make());
    }
    slot.sample.clone_from(built);
    slot.weight = weight;
}

/// Per-slot coins ([`coin_mask`]) for weight `w` at running sum `x` over
/// all the slots, 64 at a time; the sample is built at the first taker.
/// Returns whether any slot took it.
#[inline(always)]
fn coins<T, F, R>(
    slots: &mut [Slot<T>],
    w: f64,
    x: f64,
    built: &mut Option<T>,
    make: &mut Option<F>,
    weight: f64,
    rng: &mut R,
) -> bool
where
    T: Clone,
    F: FnOnce() -> T,
    R: Rng + ?Sized,
{
    let mut any = false;
    for chunk in slots.chunks_mut(64) {
        let mut mask = coin_mask(chunk.len(), w, x, rng);
        any |= mask != 0;
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            put(&mut chunk[i], built, make, weight);
        }
    }
    any
}

/// A direct decision for weight `w > 0` at scaled running sum
/// `running ≥ w` over `n ≤ 64` slots: every slot takes the candidate when
/// it holds all the weight so far (the permutation restarts), each slot
/// independently with probability `w / running` ([`coin_mask`]) otherwise.
/// The sample is built at most once and moved into the last taker.
#[inline(always)]
fn direct<T, F, R>(
    slots: &mut [Slot<T>],
    w: f64,
    running: f64,
    make: F,
    weight: f64,
    rng: &mut R,
) -> bool
where
    T: Clone,
    F: FnOnce() -> T,
    R: Rng + ?Sized,
{
    let n = slots.len();
    let mut mask = if w >= running {
        for (i, slot) in slots.iter_mut().enumerate() {
            slot.order = i;
        }
        u64::MAX >> (64 - n)
    } else {
        coin_mask(n, w, running, rng)
    };
    if mask == 0 {
        return false;
    }
    let sample = make();
    loop {
        let i = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        let slot = &mut slots[i];
        slot.weight = weight;
        if mask == 0 {
            slot.sample = Some(sample);
            return true;
        }
        slot.sample = Some(sample.clone());
    }
}

/// What decides the next candidate: a threshold, or direct per-slot coins.
///
/// A threshold drawn at scaled running sum `S` with root `V`: a running
/// sum `x` replaces at least one slot when `x · V > S`, which no slot does
/// before `x` with probability `P(V ≤ S/x) = (S/x)^K`. A push with
/// `fl(x · V) < S` has `x · V < S` (rounding is monotone), so that one
/// multiply and compare passes it; the rest are decided exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Threshold {
    accepted_sum: f64,
    v: f64,
    /// Whether the next candidate is decided directly, by coins; then
    /// `v = 1` and `accepted_sum` is the float just above the running sum,
    /// so that every push that raises the running sum is decided.
    direct: bool,
}

impl Threshold {
    /// Direct decisions before any positive weight: the first fills every
    /// slot.
    const START: Threshold = Threshold {
        accepted_sum: f64::from_bits(1),
        v: 1.0,
        direct: true,
    };

    /// Whether a push to scaled running sum `running` needs a decision.
    #[inline]
    fn reached(&self, running: f64) -> bool {
        !(running * self.v < self.accepted_sum)
    }

    /// Direct decisions from scaled running sum `running` on. A push that
    /// leaves it as it is needs no decision: a zero weight, or one too
    /// small to move the running sum as one `f64` (at most about an ulp of
    /// it, which a slot would take with probability at most 2⁻⁵²), which
    /// cannot cross a threshold either.
    fn direct(running: f64) -> Threshold {
        Threshold {
            accepted_sum: running.next_up(),
            v: 1.0,
            direct: true,
        }
    }

    /// What decides the candidate after the `seen`-th, at scaled running
    /// sum `running`: direct coins for the first `DIRECT · K` candidates, a
    /// fresh threshold from `running` after them.
    ///
    /// Coins cost a quotient and K/4 random words even when no slot takes
    /// the candidate; a threshold costs a root, then a multiply per push,
    /// and a crossing (probability about `K w/S`, so `K/n` for the n-th of
    /// similar weights) costs more than coins. Either way the law is the
    /// same: given the slots, each slot takes the next candidate
    /// independently with probability `w'/S'`.
    #[inline]
    fn after<R: Rng + ?Sized>(seen: u64, running: f64, k: usize, rng: &mut R) -> Threshold {
        if (seen as f64) < DIRECT * k as f64 {
            return Threshold::direct(running);
        }
        Threshold::draw(running, k, rng)
    }

    /// A fresh threshold from the scaled running sum `running`.
    #[inline]
    fn draw<R: Rng + ?Sized>(running: f64, k: usize, rng: &mut R) -> Threshold {
        Threshold {
            accepted_sum: running,
            v: root_uniform(k, rng),
            direct: false,
        }
    }
}

/// A push that reached the threshold: rescales if needed, decides exactly
/// whether the running sum crosses the threshold, then which slots take
/// the candidate; builds the sample once, clones it into them, and chooses
/// what decides the next candidate. Returns the new sum, the new threshold
/// and whether any slot took the candidate.
#[cold]
fn cross<T, F, R>(
    slots: &mut [Slot<T>],
    (mut sum, mut next): (WeightSum, WeightSum),
    mut threshold: Threshold,
    make: F,
    weight: f64,
    seen: u64,
    rng: &mut R,
) -> (WeightSum, Threshold, bool)
where
    T: Clone,
    F: FnOnce() -> T,
    R: Rng + ?Sized,
{
    while next.scaled() > LIMIT {
        // Exact: both sides of `x · V > S` scale by 2⁻⁶⁴.
        threshold.accepted_sum *= sum.rescale();
        next = sum.plus(weight * sum.scale());
    }
    let running = next.scaled();
    // The weight as the sum holds it: 0 for a zero weight (or one below
    // 2⁻¹⁰⁷⁴ of the scale), which no slot may take.
    let w = weight * next.scale();
    let direct = threshold.direct;
    // fl(x·V) > S implies x·V > S (monotone rounding); a tie is decided
    // exactly.
    let product = running * threshold.v;
    let crossed = direct
        || product > threshold.accepted_sum
        || (product == threshold.accepted_sum
            && product_exceeds(running, threshold.v, threshold.accepted_sum));
    if w == 0.0 || !crossed {
        return (next, threshold, false);
    }
    let k = slots.len();
    let mut make = Some(make);
    let mut built = None;
    let p = w / running;
    let kp = k as f64 * p;
    if w >= running {
        // All the weight so far (the first positive one): p = 1, every
        // slot, no random number; the permutation restarts.
        for (i, slot) in slots.iter_mut().enumerate() {
            put(slot, &mut built, &mut make, weight);
            slot.order = i;
        }
    } else if direct {
        // Each slot independently with probability w/S.
        coins(slots, w, running, &mut built, &mut make, weight, rng);
    } else if k == 1 {
        // A crossing of one slot replaces it.
        put(&mut slots[0], &mut built, &mut make, weight);
    } else if p > 0.5 || kp > 64.0 || (k <= COINS_UP_TO && kp >= 1.0) {
        // A crossing with r ≥ 1 likely: coins, redrawn until some slot
        // takes the candidate, which conditions on r ≥ 1. The first taker
        // builds it, so a redrawn round has built nothing.
        while !coins(slots, w, running, &mut built, &mut make, weight, rng) {}
    } else {
        // A crossing: r ~ Binomial(K, p) conditioned on r ≥ 1.
        let r = truncated_binomial(k, p, open_closed(rng));
        if r == 1 {
            // One uniform slot; the permutation stays as it is.
            let slot = &mut slots[below(k, rng)];
            slot.sample = make.take().map(|make| make());
            slot.weight = weight;
            return (next, Threshold::after(seen, running, k, rng), true);
        }
        // Partial Fisher–Yates: the first r entries of the permutation
        // become a uniform r-subset of the slots, whatever it was before.
        for i in 0..r {
            let j = i + below(k - i, rng);
            let chosen = slots[j].order;
            slots[j].order = slots[i].order;
            slots[i].order = chosen;
        }
        for i in 0..r - 1 {
            let target = slots[i].order;
            put(&mut slots[target], &mut built, &mut make, weight);
        }
        // The last taker gets the sample itself.
        let target = slots[r - 1].order;
        let sample = built
            .take()
            .or_else(|| make.take().map(|make| make()))
            .expect("built once");
        slots[target].sample = Some(sample);
        slots[target].weight = weight;
        return (next, Threshold::after(seen, running, k, rng), true);
    }
    let taken = built.is_some();
    (next, Threshold::after(seen, running, k, rng), taken)
}

/// The state of K reservoirs that share one stream, over any slot storage:
/// an array for [`MultiReservoir`], a reused `Vec` for an estimator whose K
/// is known only at run time.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Draws<S> {
    pub(crate) slots: S,
    pub(crate) sum: WeightSum,
    threshold: Threshold,
    pub(crate) candidates: u64,
    pub(crate) invalid: u64,
}

impl<S> Draws<S> {
    pub(crate) const fn with_slots(slots: S) -> Self {
        Draws {
            slots,
            sum: WeightSum::ZERO,
            threshold: Threshold::START,
            candidates: 0,
            invalid: 0,
        }
    }

    #[inline]
    pub(crate) fn push_with<T, F, R>(&mut self, make: F, weight: f64, rng: &mut R) -> bool
    where
        S: AsMut<[Slot<T>]>,
        T: Clone,
        F: FnOnce() -> T,
        R: Rng + ?Sized,
    {
        self.candidates += 1;
        if !is_valid_weight(weight) {
            self.invalid += 1;
            return false;
        }
        let next = self.sum.plus(weight * self.sum.scale());
        // One multiply and compare against the one threshold, whatever K is.
        if self.threshold.reached(next.scaled()) {
            let slots = self.slots.as_mut();
            if self.threshold.direct && slots.len() <= 64 && !(next.scaled() > LIMIT) {
                // The direct phase, inline so that K is known where it is.
                let running = next.scaled();
                let w = weight * next.scale();
                self.sum = next;
                let taken = w > 0.0 && direct(slots, w, running, make, weight, rng);
                if w > 0.0 {
                    self.threshold = Threshold::after(self.candidates, running, slots.len(), rng);
                }
                return taken;
            }
            // The sum and threshold go by value and only the slots by
            // reference, so the hot fields can stay in registers.
            let (sum, threshold, taken) = cross(
                self.slots.as_mut(),
                (self.sum, next),
                self.threshold,
                make,
                weight,
                self.candidates,
                rng,
            );
            self.sum = sum;
            self.threshold = threshold;
            return taken;
        }
        self.sum = next;
        false
    }

    /// Pushes every weight of `weights` in order, building the sample of
    /// index `i` by `make(i)` whenever some slot takes it; whole blocks
    /// that cannot reach the threshold are summed at once and skipped, as
    /// in [`Reservoir::extend_with`](crate::Reservoir::extend_with).
    pub(crate) fn extend_with<T, F, R>(&mut self, weights: &[f64], mut make: F, rng: &mut R) -> bool
    where
        S: AsMut<[Slot<T>]>,
        T: Clone,
        F: FnMut(usize) -> T,
        R: Rng + ?Sized,
    {
        if two_pass(weights.len(), self.sum.scaled())
            && self.slots.as_mut().len() <= 64
            && let Some((part, invalid)) = slice_sum(weights)
        {
            self.candidates += weights.len() as u64;
            self.invalid += invalid;
            return self.extend_by_scan(weights, part, make, rng);
        }
        let mut any = false;
        let blocks = weights.chunks_exact(BLOCK);
        let start = weights.len() - blocks.remainder().len();
        for (b, block) in blocks.enumerate() {
            let block: &[f64; BLOCK] = block.try_into().expect("chunks_exact gives whole blocks");
            let total = block_sum(block);
            let next = self.sum.plus(total * self.sum.scale());
            // NaN (an invalid weight) and +inf fail `< inf`: weight by weight.
            if total < f64::INFINITY && !self.threshold.reached(next.scaled()) {
                self.sum = next;
                self.candidates += BLOCK as u64;
                continue;
            }
            for (j, &w) in block.iter().enumerate() {
                any |= self.push_with(|| make(b * BLOCK + j), w, rng);
            }
        }
        for (j, &w) in weights[start..].iter().enumerate() {
            any |= self.push_with(|| make(start + j), w, rng);
        }
        any
    }

    /// The two-pass path of [`extend_with`](Self::extend_with) for a short
    /// slice of compensated sum `part` into draws that hold no weight yet:
    /// each of the `K ≤ 64` slots draws its own uniform `u`, and one pass
    /// over the slice ([`select_sorted`], the uniforms in ascending order,
    /// each still bound to its slot) gives every slot the index whose
    /// interval holds `u · Σ`: index i with probability `w_i / Σ`, in every
    /// slot independently, as [`Reservoir::extend_with`](crate::Reservoir)
    /// chooses. A sample is built once per index chosen (the uniforms that
    /// choose it are adjacent in that order) and cloned into its slots.
    /// What decides the next candidate is drawn afresh at Σ, as after any
    /// decision: given the slots, the law of what follows depends on the
    /// sum only.
    fn extend_by_scan<T, F, R>(
        &mut self,
        weights: &[f64],
        part: WeightSum,
        mut make: F,
        rng: &mut R,
    ) -> bool
    where
        S: AsMut<[Slot<T>]>,
        T: Clone,
        F: FnMut(usize) -> T,
        R: Rng + ?Sized,
    {
        let total = part.scaled();
        if total == 0.0 {
            return false;
        }
        let slots = self.slots.as_mut();
        let k = slots.len();
        // Each slot's uniform (the 53 bits of `open_closed`) above its index
        // (K ≤ 64: six bits), so that keys are distinct and their order is
        // that of the uniforms; sorted by rank, K² branch-free compares.
        let mut keys = [0u64; 64];
        for (i, key) in keys[..k].iter_mut().enumerate() {
            *key = (rng.next_u64() >> 11) << 6 | i as u64;
        }
        let keys = &keys[..k];
        let mut sorted = [0u64; 64];
        for &key in keys {
            let rank = keys
                .iter()
                .map(|&other| usize::from(other < key))
                .sum::<usize>();
            sorted[rank] = key;
        }
        let mut us = [0.0; 64];
        for (u, key) in us.iter_mut().zip(&sorted[..k]) {
            *u = ((key >> 6) + 1) as f64 * UNIT;
        }
        let mut built: Option<(usize, T)> = None;
        select_sorted(weights, total, &us[..k], |t, index| {
            let sample = match &built {
                Some((i, sample)) if *i == index => sample.clone(),
                _ => {
                    let sample = make(index);
                    built = Some((index, sample.clone()));
                    sample
                }
            };
            let slot = &mut slots[(sorted[t] & 63) as usize];
            slot.sample = Some(sample);
            slot.weight = weights[index];
        });
        for (i, slot) in slots.iter_mut().enumerate() {
            slot.order = i;
        }
        self.sum = part;
        self.threshold = Threshold::after(self.candidates, total, k, rng);
        true
    }

    /// Merges the draws of a disjoint stream: each slot independently keeps
    /// the other side's sample with probability `Σw_other / Σw` (decided
    /// exactly), and a fresh threshold is drawn from the merged sum. The
    /// inputs' thresholds are dropped: given the slots, the law of what
    /// follows depends on the merged sum only.
    pub(crate) fn merge<T, R>(&mut self, other: Draws<S>, rng: &mut R)
    where
        S: AsMut<[Slot<T>]> + IntoIterator<Item = Slot<T>>,
        R: Rng + ?Sized,
    {
        self.candidates += other.candidates;
        self.invalid += other.invalid;
        self.sum.absorb(other.sum);
        let theirs = self.sum.scaled_in(&other.sum);
        let total = self.sum.scaled();
        if !(total > 0.0) {
            return;
        }
        // Each slot's coin: u · total ≤ Σw_other, exactly.
        let theirs = theirs.min(total);
        let slots = self.slots.as_mut();
        let k = slots.len();
        let mut other = other.slots.into_iter();
        for (c, chunk) in slots.chunks_mut(64).enumerate() {
            let mask = coin_mask(chunk.len(), theirs, total, rng);
            for (i, (slot, their)) in chunk.iter_mut().zip(other.by_ref()).enumerate() {
                if mask >> i & 1 == 1 {
                    slot.sample = their.sample;
                    slot.weight = their.weight;
                }
                slot.order = 64 * c + i;
            }
        }
        self.threshold = Threshold::draw(total, k, rng);
    }

    /// `W = Σw / (M · g(y))`, or 0 without samples or a positive target.
    pub(crate) fn contribution_weight(&self, target_at_sample: f64) -> f64 {
        contribution_weight(&self.sum, self.candidates, target_at_sample)
    }

    /// `w / Σw` for a weight as pushed.
    pub(crate) fn probability(&self, weight: f64) -> f64 {
        probability(weight, &self.sum)
    }
}

/// K independent weighted draws, with replacement, from one pass over one
/// candidate stream.
///
/// Each of the K slots holds a sample distributed as `w_i / Σw`, and the K
/// samples are independent given the candidates: the law of K separate
/// [`Reservoir`](crate::Reservoir)s fed the same stream, or of K CDF scans
/// over the stored candidates (the book's §2.5, "several draws per
/// candidate set"), without storing the candidates. Averaging the K
/// estimates `f(y_k) · W_k` spends K integrand evaluations on one candidate
/// set of M.
///
/// # Algorithm
///
/// WRSWR-SKIP (Meligrana & Fazzone, "Weighted Reservoir Sampling With
/// Replacement from Data Streams", WWW 2026, arXiv:2403.20256): the K slots
/// are K independent reservoirs that share one threshold. After a threshold
/// is drawn at running sum `S`, each slot alone keeps its sample up to
/// running sum `x` with probability `S/x`, so no slot is replaced before `x`
/// with probability `(S/x)^K`, and the first crossing is at
/// `T = S · U^(−1/K) = S / V`, with `V = U^(1/K)` distributed as the largest
/// of K uniforms. At the candidate whose running sum `S'` passes `T`, each
/// slot is replaced independently with probability `p = w / S'`, given that
/// one is: the number replaced, `r`, is Binomial(K, p) conditioned on
/// `r ≥ 1`, drawn by inversion of a fresh uniform, with
/// `P(1) = K p (1 − p)^(K−1) / (1 − (1 − p)^K)` (the denominator as
/// `−expm1(K ln1p(−p))`) and `P(i + 1) / P(i) = (K − i)/(i + 1) · p/(1 − p)`,
/// and which `r` slots by a partial Fisher–Yates over a permutation of the
/// slot indices. The sample is built once, cloned into `r − 1` slots and
/// moved into the last; then a fresh threshold is drawn from `S'`.
///
/// Three shortcuts keep the same law. The first K candidates, which most
/// slots take, are decided directly by per-slot coins: each slot takes
/// candidate j independently with probability `w_j / S_j`, with no
/// threshold. A crossing where `r ≥ 1` is likely (`K p ≥ 1` for K ≤ 64, or
/// `p > 1/2`) draws its slots by coins too, redrawn until one takes the
/// candidate, which conditions on `r ≥ 1`. And for K ≤ 8, `V` is the
/// largest of K uniforms itself, its bits drawn lazily. A merge keeps the
/// other side's sample in each slot independently, with probability
/// `Σw_other / Σw`, and draws a fresh threshold from the merged sum (given
/// the slots, what follows depends on that sum only; adding the two
/// thresholds, as StreamSampling.jl does, biases the pushes after a merge).
///
/// What is exact and what is rounded:
///
/// - The running sum is compensated and scaled by powers of two, as in
///   [`Reservoir`](crate::Reservoir); the threshold rescales with it,
///   exactly.
/// - A crossing is decided exactly as `x · V > S`. For K ≤ 8, `V` is the
///   largest of K 53-bit uniforms, so the threshold's law is exact on the
///   grid of 2⁻⁵³, and for K = 1 the decisions are those of the jump rule
///   of [`Reservoir`](crate::Reservoir). For K > 8, `V = exp(ln U / K)` is
///   within a relative `η = (1 + 56/K)·2⁻⁵²` of the exact root of the same
///   `U` (`ln` and `exp` within 1 ulp, as glibc's are; η is 4.5·2⁻⁵² at
///   K = 16 and at most 7.3·2⁻⁵²): the computed crossing differs from the
///   exact one only when a running sum lies within a relative `η` of the
///   exact threshold, as if the running sums moved by `η`, the kind of
///   error (up to 15 times larger) that holding the sum in one `f64`
///   already makes. A candidate's probability of being the crossing moves
///   by at most about `2Kη·(S/x)^K` against its `K(w/x)·(S/x)^K`, a
///   relative `2η·x/w`: no bias beyond rounding unless `w` is within a few
///   thousand ulps of the running sum's.
/// - Coins are exact for probabilities on the grid of 2⁻⁵³: a slot takes
///   the candidate when `u · S ≤ w` for its own `u ∈ (0, 1]`. So is a
///   merge's choice of side, and the slots chosen (exact uniform integers).
/// - The inversion decides `r = 1` exactly when `u` is below a rigorous
///   lower bound of `P(1)` (by the Bonferroni inequalities, within
///   `O((Kp)³)` of it), which settles all but about `P(r ≥ 2)` of the
///   crossings; past it, the terms are evaluated in floating point, each
///   within a few ulps.
/// - `U` has 53 random bits, so a threshold is at most `S · 2^(53/K)`, as a
///   jump of [`Reservoir`](crate::Reservoir) is at most `S · 2⁵³`.
///
/// # Performance
///
/// - `push` costs one validity check, a compensated add, one multiply and
///   one compare against the one threshold, whatever K is: O(1) for a
///   candidate that no slot takes. [`extend`](Self::extend) sums blocks of
///   16 weights and compares once per block.
/// - A crossing that replaces `r` slots costs O(1 + r): one quotient, one
///   random word for `r` (rarely, about `P(r ≥ 2)`, also a `ln1p`, an
///   `expm1`, an `exp` and up to `r` ratio steps), `r` random indices, one
///   build and `r − 1` clones, and for the next threshold `⌈K/4⌉ + 1`
///   random words (K ≤ 8) or one word, a `ln` and an `exp`. Candidate j
///   crosses with probability `1 − (1 − p_j)^K ≤ K p_j`: about
///   `K ln(M/K)` crossings after the first K candidates of M similar ones.
/// - Each of the first K candidates, and a crossing decided by coins,
///   costs `⌈K/4⌉` random words (16 bits per slot, plus a word for a slot
///   whose 16 bits tie, probability 2⁻¹⁶) and a clone per taker. (For
///   K > 64 a crossing uses coins only when `p > 1/2` or `K p > 64`: O(K),
///   at most `1/p` times the count `r ≈ K p`.)
/// - Memory is K samples plus 2K + 8 machine words. Nothing allocates.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use rand_xoshiro::Xoshiro256PlusPlus;
/// use ris::MultiReservoir;
///
/// let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
/// let mut draws = MultiReservoir::<u32, 4>::new();
/// for i in 0..1000 {
///     draws.push(i, f64::from(i % 10), &mut rng);
/// }
/// // Four independent draws, each with probability w_i / Σw.
/// assert_eq!(draws.samples().count(), 4);
/// assert!(draws.samples().all(|&i| i % 10 != 0));
/// ```
///
/// # Errors
///
/// [`try_push`](Self::try_push) returns a [`WeightError`] for a NaN,
/// negative or infinite weight and leaves the reservoir unchanged;
/// [`push`](Self::push) counts such a weight as 0 and in
/// [`invalid`](Self::invalid), as [`Reservoir`](crate::Reservoir) does.
///
/// # Panics
///
/// [`sample_probability`](Self::sample_probability) panics when its slot
/// index is not below K. `MultiReservoir<T, 0>` does not compile. Nothing
/// else panics.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiReservoir<T: Clone, const K: usize> {
    draws: Draws<[Slot<T>; K]>,
}

impl<T: Clone, const K: usize> Default for MultiReservoir<T, K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Clone, const K: usize> MultiReservoir<T, K> {
    /// An empty reservoir: no samples, weight sum 0, no candidates.
    ///
    /// `K = 0` is rejected when the type is compiled.
    pub const fn new() -> Self {
        const { assert!(K > 0, "a MultiReservoir needs at least one draw") };
        MultiReservoir {
            draws: Draws::with_slots([const { Slot::EMPTY }; K]),
        }
    }

    /// Offers `sample` with weight `weight` to every slot; returns true when
    /// at least one slot selected it.
    ///
    /// A NaN, negative or infinite weight counts as weight 0 and in
    /// [`invalid`](Self::invalid).
    #[inline]
    pub fn push<R: Rng + ?Sized>(&mut self, sample: T, weight: f64, rng: &mut R) -> bool {
        self.draws.push_with(|| sample, weight, rng)
    }

    /// Like [`push`](Self::push), but builds the sample only if some slot
    /// selects it: `make` runs at most once per push, and never when no slot
    /// accepts.
    #[inline]
    pub fn push_with<F, R>(&mut self, make: F, weight: f64, rng: &mut R) -> bool
    where
        F: FnOnce() -> T,
        R: Rng + ?Sized,
    {
        self.draws.push_with(make, weight, rng)
    }

    /// Pushes `samples[i]` with weight `weights[i]` for every `i`, in order,
    /// cloning the selected ones; returns whether any slot selected one.
    ///
    /// Blocks of 16 weights that cannot reach the smallest threshold are
    /// summed at once and skipped, as in
    /// [`Reservoir::extend`](crate::Reservoir::extend): use it whenever a
    /// batch of weights is in memory.
    ///
    /// ```
    /// # use rand::SeedableRng;
    /// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    /// let weights = vec![1.0; 1000];
    /// let samples: Vec<usize> = (0..1000).collect();
    /// let mut draws = ris::MultiReservoir::<usize, 8>::new();
    /// draws.extend(&samples, &weights, &mut rng);
    /// assert_eq!((draws.candidates(), draws.samples().count()), (1000, 8));
    /// ```
    ///
    /// # Panics
    ///
    /// When `samples` and `weights` differ in length.
    pub fn extend<R: Rng + ?Sized>(&mut self, samples: &[T], weights: &[f64], rng: &mut R) -> bool {
        assert_eq!(samples.len(), weights.len(), "one weight per sample");
        self.draws.extend_with(weights, |i| samples[i].clone(), rng)
    }

    /// Like [`extend`](Self::extend), but builds the sample of index `i`
    /// by `make(i)`, once per push that some slot accepts.
    pub fn extend_with<F, R>(&mut self, weights: &[f64], make: F, rng: &mut R) -> bool
    where
        F: FnMut(usize) -> T,
        R: Rng + ?Sized,
    {
        self.draws.extend_with(weights, make, rng)
    }

    /// Like [`push`](Self::push), but rejects an invalid weight.
    ///
    /// # Errors
    ///
    /// Returns the [`WeightError`] for a NaN, negative or infinite weight,
    /// and leaves the reservoir exactly as it was.
    pub fn try_push<R: Rng + ?Sized>(
        &mut self,
        sample: T,
        weight: f64,
        rng: &mut R,
    ) -> Result<bool, WeightError> {
        WeightError::check(weight)?;
        Ok(self.push(sample, weight, rng))
    }

    /// Merges `other`, a reservoir over a disjoint stream, into this one.
    ///
    /// Each slot independently keeps `other`'s draw with probability
    /// `Σw_other / (Σw_self + Σw_other)` (decided exactly); the counts add,
    /// and a fresh threshold is drawn from the merged sum (never from the
    /// two thresholds, which would bias the pushes that follow). It draws
    /// K + 1 random numbers when the merged sum is positive.
    pub fn merge<R: Rng + ?Sized>(&mut self, other: MultiReservoir<T, K>, rng: &mut R) {
        self.draws.merge(other.draws, rng);
    }

    /// The K selected samples in slot order: K items when any weight was
    /// positive, none otherwise. Samples may repeat (draws are with
    /// replacement).
    pub fn samples(&self) -> impl ExactSizeIterator<Item = &T> + '_ {
        let slots = &self.draws.slots;
        let count = if slots.iter().all(|s| s.sample.is_some()) {
            K
        } else {
            0
        };
        slots[..count]
            .iter()
            .map(|slot| slot.sample.as_ref().expect("every slot is filled"))
    }

    /// Consumes the reservoir and returns its K samples, or `None` when no
    /// weight was positive.
    pub fn into_samples(self) -> Option<[T; K]> {
        let slots = self.draws.slots;
        if slots.iter().any(|s| s.sample.is_none()) {
            return None;
        }
        let mut slots = slots.into_iter();
        Some(core::array::from_fn(|_| {
            slots
                .next()
                .and_then(|slot| slot.sample)
                .expect("every slot is filled")
        }))
    }

    /// Σw, the sum of all valid weights pushed: `+inf` only when the true
    /// sum exceeds `f64::MAX` (see [`log_weight_sum`](Self::log_weight_sum)).
    #[inline]
    pub fn weight_sum(&self) -> f64 {
        self.draws.sum.value()
    }

    /// `ln Σw`, finite whenever some weight was positive, even when Σw
    /// exceeds `f64::MAX`; `-inf` when no weight was positive.
    pub fn log_weight_sum(&self) -> f64 {
        self.draws.sum.ln()
    }

    /// M, the number of candidates pushed, invalid ones included.
    #[inline]
    pub fn candidates(&self) -> u64 {
        self.draws.candidates
    }

    /// How many of the candidates had a NaN, negative or infinite weight.
    #[inline]
    pub fn invalid(&self) -> u64 {
        self.draws.invalid
    }

    /// `w_y / Σw` for the sample in slot `slot`, or 0 when there is none.
    ///
    /// # Panics
    ///
    /// When `slot >= K`.
    pub fn sample_probability(&self, slot: usize) -> f64 {
        let slot = &self.draws.slots[slot];
        if slot.sample.is_some() {
            self.draws.probability(slot.weight)
        } else {
            0.0
        }
    }

    /// The unbiased contribution weight `W = Σw / (M · g(y))` of a sample
    /// `y` whose target is `target_at_sample`; the same formula serves every
    /// slot. It is 0 when there are no samples or the target is not
    /// positive (or NaN).
    pub fn contribution_weight(&self, target_at_sample: f64) -> f64 {
        self.draws.contribution_weight(target_at_sample)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::convert::Infallible;
    use rand::{SeedableRng, TryRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(0xabc)
    }

    /// Returns scripted words, then `u64::MAX` forever.
    struct Words(Vec<u64>);

    impl TryRng for Words {
        type Error = Infallible;
        fn try_next_u32(&mut self) -> Result<u32, Infallible> {
            self.try_next_u64().map(|w| w as u32)
        }
        fn try_next_u64(&mut self) -> Result<u64, Infallible> {
            Ok(if self.0.is_empty() {
                u64::MAX
            } else {
                self.0.remove(0)
            })
        }
        fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
            dst.fill(0xff);
            Ok(())
        }
    }

    /// `P(r = 1 | r ≥ 1)` for Binomial(n, p), to a few ulps.
    fn exact_single(n: f64, p: f64) -> f64 {
        let log_q = (-p).ln_1p();
        n * p * ((n - 1.0) * log_q).exp() / -(n * log_q).exp_m1()
    }

    #[test]
    fn single_bound_is_below_the_single_probability_and_tight() {
        for n in 2..=80 {
            let n = n as f64;
            for i in 1..=200 {
                // p up to (n − 1)p = 1, where the bound stops.
                let p = i as f64 / 200.0 / (n - 1.0);
                let exact = exact_single(n, p);
                assert!(!single_bound(n, p, exact * (1.0 + 1e-12)), "n {n}, p {p}");
                let a = (n - 1.0) * p;
                // Below the exact value by O(a³): tight where it matters.
                assert!(
                    single_bound(n, p, exact - a.powi(3) / 4.0 - 1e-12),
                    "n {n}, p {p}"
                );
            }
            assert!(!single_bound(n, 1.01 / (n - 1.0), 1e-300));
        }
    }

    #[test]
    fn truncated_binomial_inverts_its_law() {
        for k in [2, 3, 7, 16, 64, 300] {
            for p in [1e-9, 1e-3, 0.01, 0.1, 0.5] {
                if k as f64 * p > 64.0 {
                    continue;
                }
                // The cumulative law, by the product formula.
                let q = 1.0 - p;
                let some = -(k as f64 * (-p).ln_1p()).exp_m1();
                let mut cumulative = vec![0.0];
                let mut choose = 1.0;
                for i in 1..=k {
                    choose *= (k - i + 1) as f64 / i as f64;
                    let term = choose * p.powi(i as i32) * q.powi((k - i) as i32) / some;
                    cumulative.push(cumulative[i - 1] + term);
                }
                for j in 0..1000 {
                    let u = (j as f64 + 0.5) / 1000.0;
                    let r = truncated_binomial(k, p, u);
                    assert!((1..=k).contains(&r));
                    let near = |c: f64| (u - c).abs() < 1e-9;
                    assert!(
                        u <= cumulative[r] || near(cumulative[r]),
                        "k {k} p {p} u {u} r {r}"
                    );
                    assert!(u > cumulative[r - 1] || near(cumulative[r - 1]));
                }
            }
        }
    }

    #[test]
    fn coins_are_exact_on_the_grid() {
        // w/x = 1/3: ⌊2⁵³/3⌋ uniforms take it. The uniform of j is
        // (j + 1)·2⁻⁵³, and slot 0's j has its top 16 bits in the first
        // word's low lane and its low 37 bits in the word after the coins.
        let takers = (1u64 << 53) / 3;
        for (j, taken) in [
            (0, true),
            (takers - 2, true),
            (takers - 1, true),
            (takers, false),
            (takers + 1, false),
            ((1 << 53) - 1, false),
        ] {
            let (top, low) = (j >> 37, j & ((1 << 37) - 1));
            // Lanes 1 to 3 all-ones: far above w/x, never taken.
            let first = 0xffff_ffff_ffff_0000 | top;
            let mut words = Words(vec![first, low << 27]);
            let mask = coin_mask(4, 1.0, 3.0, &mut words);
            assert_eq!(mask, u64::from(taken), "j = {j}");
        }
        // Every lane of 64 below w/x, and every lane above.
        assert_eq!(coin_mask(64, 1.0, 3.0, &mut Words(vec![0; 16])), u64::MAX);
        assert_eq!(coin_mask(64, 1.0, 3.0, &mut Words(vec![])), 0);
        assert_eq!(coin_mask(5, 3.0, 3.0, &mut Words(vec![])), 0b11111);
        assert_eq!(coin_mask(7, 0.0, 3.0, &mut Words(vec![0; 2])), 0);
    }

    #[test]
    fn roots_span_their_ends() {
        for k in [1, 4, 5, 16, 64, 65, 1000] {
            assert_eq!(root_uniform(k, &mut Words(vec![])), 1.0, "k {k}");
        }
        for k in [1, 4, 5, 8] {
            assert_eq!(root_uniform(k, &mut Words(vec![0; 80])), UNIT, "k {k}");
        }
        for k in [9, 16, 64] {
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

    #[test]
    fn a_merge_draws_a_fresh_threshold_from_the_merged_sum() {
        let mut rng = rng();
        let mut a = MultiReservoir::<u8, 8>::new();
        let mut b = MultiReservoir::<u8, 8>::new();
        a.push(1, 1.0, &mut rng);
        b.push(2, 3.0, &mut rng);
        a.merge(b, &mut Words(vec![]));
        // All words u64::MAX: every slot keeps its own (u = 1 > 3/4), and
        // the root is 1, so the threshold is the merged sum itself.
        assert!(a.samples().all(|&s| s == 1));
        assert_eq!(a.draws.threshold.accepted_sum, 4.0);
        assert_eq!(a.draws.threshold.v, 1.0);
        assert!(!a.draws.threshold.direct);
    }

    #[test]
    fn new_and_default_are_empty() {
        const EMPTY: MultiReservoir<u8, 3> = MultiReservoir::new();
        for r in [EMPTY, MultiReservoir::default()] {
            assert_eq!(r.samples().count(), 0);
            assert_eq!(r.weight_sum(), 0.0);
            assert_eq!((r.candidates(), r.invalid()), (0, 0));
            assert_eq!(r.sample_probability(2), 0.0);
            assert_eq!(r.contribution_weight(1.0), 0.0);
            assert_eq!(r.into_samples(), None);
        }
    }

    #[test]
    fn first_positive_weight_fills_every_slot() {
        let mut rng = rng();
        let mut r = MultiReservoir::<_, 5>::new();
        assert!(!r.push(0, 0.0, &mut rng));
        assert!(r.push(1, 0.5, &mut rng));
        assert_eq!(r.into_samples(), Some([1; 5]));
    }

    #[test]
    fn invalid_weights_count_as_zero() {
        let mut rng = rng();
        let mut r = MultiReservoir::<usize, 2>::new();
        for (i, w) in [f64::NAN, -3.0, f64::INFINITY, -0.0]
            .into_iter()
            .enumerate()
        {
            assert!(!r.push(i, w, &mut rng));
        }
        assert_eq!(r.samples().count(), 0);
        assert_eq!((r.candidates(), r.invalid()), (4, 3));
        r.push(7, 1.0, &mut rng);
        assert!(r.samples().all(|&s| s == 7));
        assert_eq!(r.contribution_weight(1.0), 1.0 / 5.0);
    }

    #[test]
    fn try_push_leaves_state_unchanged_on_error() {
        let mut rng = rng();
        let mut r = MultiReservoir::<u8, 3>::new();
        r.push(1, 1.0, &mut rng);
        let before = r.clone();
        assert_eq!(r.try_push(2, -1.0, &mut rng), Err(WeightError::Negative));
        assert_eq!(
            r.try_push(2, f64::NAN, &mut rng),
            Err(WeightError::NotANumber)
        );
        assert_eq!(
            r.try_push(2, f64::INFINITY, &mut rng),
            Err(WeightError::Infinite)
        );
        assert_eq!(r, before);
        assert_eq!(r.try_push(2, 1.0, &mut rng).map(|_| ()), Ok(()));
    }

    #[test]
    fn push_with_builds_at_most_once_per_push() {
        let mut rng = rng();
        let mut r = MultiReservoir::<Vec<u32>, 8>::new();
        let mut built = 0;
        let mut accepted = 0;
        for i in 0..5000 {
            let took = r.push_with(
                || {
                    built += 1;
                    vec![i]
                },
                1.0,
                &mut rng,
            );
            accepted += u32::from(took);
        }
        assert_eq!(built, accepted);
        assert!(r.samples().all(|s| s.len() == 1));
    }

    #[test]
    fn slots_draw_independently() {
        // With two equal weights, slots agree with probability 1/2. Over
        // n = 20 000 resets of a 4-slot reservoir, the count of "slot 0 ==
        // slot 1" has sd √(n/4) ≈ 70.7; 6 sd bounds a false alarm at 2e-9.
        let mut rng = rng();
        let n = 20_000;
        let mut agree = 0;
        for _ in 0..n {
            let mut r = MultiReservoir::<u8, 4>::new();
            r.push(0, 1.0, &mut rng);
            r.push(1, 1.0, &mut rng);
            let s: Vec<_> = r.samples().copied().collect();
            agree += usize::from(s[0] == s[1]);
        }
        assert!(
            (agree as f64 - n as f64 / 2.0).abs() < 6.0 * 70.7,
            "{agree}"
        );
    }

    #[test]
    fn merge_adds_counts() {
        let mut rng = rng();
        let mut a = MultiReservoir::<char, 3>::new();
        let mut b = MultiReservoir::<char, 3>::new();
        a.push('a', 1.0, &mut rng);
        a.push('x', f64::NAN, &mut rng);
        b.push('b', 1.0, &mut rng);
        b.push('c', 2.0, &mut rng);
        a.merge(b, &mut rng);
        assert_eq!((a.candidates(), a.invalid(), a.weight_sum()), (4, 1, 4.0));
        assert_eq!(a.samples().count(), 3);
        for k in 0..3 {
            let p = a.sample_probability(k);
            assert!([0.25, 0.5].contains(&p), "{p}");
        }
    }

    #[test]
    fn merge_into_empty_takes_every_slot() {
        let mut rng = rng();
        let mut a = MultiReservoir::<u8, 2>::new();
        let mut b = MultiReservoir::<u8, 2>::new();
        b.push(4, 1.0, &mut rng);
        a.merge(b, &mut rng);
        assert_eq!(a.into_samples(), Some([4, 4]));
        let mut empty = MultiReservoir::<u8, 2>::new();
        empty.merge(MultiReservoir::new(), &mut rng);
        assert_eq!(empty.samples().count(), 0);
    }

    #[test]
    fn merging_empty_keeps_subnormal_samples() {
        let mut rng = rng();
        let mut r = MultiReservoir::<u8, 4>::new();
        r.push(1, f64::from_bits(9), &mut rng);
        for _ in 0..10_000 {
            r.merge(MultiReservoir::new(), &mut rng);
            assert_eq!(r.samples().count(), 4);
        }
    }

    #[test]
    fn extend_counts_like_pushes() {
        let mut rng = rng();
        let mut weights = vec![1.0; 64];
        weights[3] = f64::NAN;
        weights[40] = 0.0;
        let samples: Vec<usize> = (0..64).collect();
        let mut r = MultiReservoir::<usize, 3>::new();
        assert!(r.extend(&samples, &weights, &mut rng));
        assert_eq!((r.candidates(), r.invalid(), r.weight_sum()), (64, 1, 62.0));
        assert!(r.samples().all(|&i| i != 3 && i != 40));
        let mut lazy = MultiReservoir::<usize, 3>::new();
        let mut built = 0;
        lazy.extend_with(
            &weights,
            |i| {
                built += 1;
                i
            },
            &mut rng,
        );
        assert!((1..64).contains(&built), "{built}");
        assert_eq!(lazy.samples().count(), 3);
    }

    #[test]
    #[should_panic(expected = "one weight per sample")]
    fn extend_checks_lengths() {
        MultiReservoir::<u8, 2>::new().extend(&[1], &[], &mut rng());
    }

    #[test]
    #[should_panic]
    fn sample_probability_checks_the_slot() {
        MultiReservoir::<u8, 2>::new().sample_probability(2);
    }

    #[test]
    fn contribution_weight_rules() {
        let mut rng = rng();
        let mut r = MultiReservoir::<u8, 2>::new();
        r.push(1, 3.0, &mut rng);
        r.push(2, 1.0, &mut rng);
        assert_eq!(r.contribution_weight(2.0), 4.0 / 4.0);
        assert_eq!(r.contribution_weight(0.0), 0.0);
        assert_eq!(r.contribution_weight(f64::NAN), 0.0);
    }
}
