//! What decides the next candidate of the engine: direct per-slot coins,
//! or one threshold shared by the K slots (for K = 1 the jump rule of
//! [`Reservoir`](crate::Reservoir)); and the crossing that replaces slots.

use rand::Rng;

use super::binomial::truncated_binomial;
use super::coins::{below, coin_mask, root_uniform};
use super::draws::{Cell, Order};
use crate::float::product_exceeds;
#[cfg(feature = "serde")]
use crate::stored::draws::Next;
use crate::sum::{LIMIT, WeightSum};
use crate::uniform::open_closed;

/// The first `DIRECT · min(K, 64)` candidates are decided directly, by per-slot
/// coins, without a threshold. Chosen by measurement (callgrind of
/// `MultiReservoir::push` over M = 8 to 1024: against 1, 2 takes up to a
/// third fewer instructions and mispredicted branches at K = 4, as many at
/// K = 16; 3 gains nothing more).
const DIRECT: f64 = 2.0;

/// The root `v` of a [`Threshold::deferred`] threshold: never a drawn root,
/// which lies in (0, 1], and reached by every push of a positive sum (its
/// bound S/∞ is 0).
const DEFERRED: f64 = f64::INFINITY;

/// The root `v` of direct decisions ([`Threshold::direct`]): never a drawn
/// root, and positive, so that one slot, never decided directly, reads
/// [`Threshold::START`] as a threshold at 0 that every positive sum
/// crosses.
const DIRECT_ROOT: f64 = 2.0;

/// Whether the candidate after the `seen`-th of K slots is still decided
/// directly: the first `DIRECT · min(K, 64)` are, for K ≥ 2. One slot has
/// no direct phase: its coin would cost a uniform per candidate, where its
/// threshold (the jump rule) draws one per acceptance. Beyond 64 slots the
/// phase stops at 128 candidates: a direct candidate costs K/4 random
/// words, so `DIRECT · K` of them cost K²/2 (5·10⁷ words at K = 10⁴),
/// where the threshold's crossings cost as much only while `K p > 64`
/// (about the first K/64 candidates) and a few words after that.
#[inline]
fn in_direct_phase(seen: u64, k: usize) -> bool {
    k > 1 && (seen as f64) < DIRECT * k.min(COINS_UP_TO) as f64
}

/// The K up to which a crossing with `K p ≥ 1` draws its slots by coins
/// (K/4 random words a round) rather than by inversion.
const COINS_UP_TO: usize = 64;

/// Puts the candidate into `slot`, building it on the first call of a push
/// and cloning it after.
#[inline]
fn put<P: Clone, O, F: FnOnce() -> P>(
    slot: &mut Cell<P, O>,
    built: &mut Option<P>,
    make: &mut Option<F>,
    weight: f64,
) {
    if built.is_none() {
        *built = make.take().map(|make| make());
    }
    slot.sample.clone_from(built.as_ref().expect("built once"));
    slot.weight = weight;
}

/// Per-slot coins ([`coin_mask`]) for weight `w` at running sum `x` over
/// all the slots, 64 at a time; the sample is built at the first taker.
/// Returns whether any slot took it.
#[inline(always)]
fn coins<P, O, F, R>(
    slots: &mut [Cell<P, O>],
    w: f64,
    x: f64,
    built: &mut Option<P>,
    make: &mut Option<F>,
    weight: f64,
    rng: &mut R,
) -> bool
where
    P: Clone,
    F: FnOnce() -> P,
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
pub(super) fn direct<P, O, F, R>(
    slots: &mut [Cell<P, O>],
    w: f64,
    running: f64,
    make: F,
    weight: f64,
    rng: &mut R,
) -> bool
where
    P: Clone,
    O: Order,
    F: FnOnce() -> P,
    R: Rng + ?Sized,
{
    let n = slots.len();
    let mut mask = if w >= running {
        for (i, slot) in slots.iter_mut().enumerate() {
            slot.order = O::of(i);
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
            slot.sample = sample;
            return true;
        }
        slot.sample = sample.clone();
    }
}

/// What decides the next candidate: a threshold, or direct per-slot coins.
///
/// A threshold drawn at scaled running sum `S` with root `V`: a running
/// sum `x` replaces at least one slot when `x · V > S`, which no slot does
/// before `x` with probability `P(V ≤ S/x) = (S/x)^K`. For K = 1, `V` is
/// the uniform `u` of the jump rule. A push whose running sum is at most
/// `bound`, below the exact `S/V` and at most [`LIMIT`], crosses nothing
/// and needs no rescaling, so one compare passes it; the rest are decided
/// exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Threshold {
    /// S; for direct decisions, the running sum they start from.
    pub(super) accepted_sum: f64,
    /// V in (0, 1]; [`DEFERRED`] until drawn; [`DIRECT_ROOT`] when the next
    /// candidate is decided directly, by coins.
    pub(super) v: f64,
    /// At most min(S/V, LIMIT); S itself for direct decisions, so that
    /// every push that raises the running sum is decided.
    pub(super) bound: f64,
}

impl Threshold {
    /// Direct decisions before any positive weight, which holds all the
    /// weight so far and fills every slot. One slot reads it as the
    /// threshold S = 0 with root 2 (x·2 > 0), which the first positive
    /// weight crosses.
    pub(super) const START: Threshold = Threshold {
        accepted_sum: 0.0,
        v: DIRECT_ROOT,
        bound: 0.0,
    };

    /// Whether a push to scaled running sum `running` needs a decision.
    #[inline(always)]
    pub(super) fn reached(&self, running: f64) -> bool {
        running > self.bound
    }

    /// Whether the next candidate is decided directly, by coins.
    #[inline(always)]
    pub(super) fn is_direct(&self) -> bool {
        self.v == DIRECT_ROOT
    }

    /// A threshold at `accepted_sum` with root `v`, and its bound.
    #[inline(always)]
    fn at(accepted_sum: f64, v: f64) -> Threshold {
        let bound = if v == DIRECT_ROOT {
            accepted_sum
        } else {
            bound(accepted_sum, v)
        };
        Threshold {
            accepted_sum,
            v,
            bound,
        }
    }

    /// Direct decisions from scaled running sum `running` on. A push that
    /// leaves it as it is needs no decision: a zero weight, or one too
    /// small to move the running sum as one `f64` (at most about an ulp of
    /// it, which a slot would take with probability at most 2⁻⁵²), which
    /// cannot cross a threshold either.
    #[inline(always)]
    fn direct(running: f64) -> Threshold {
        Threshold::at(running, DIRECT_ROOT)
    }

    /// The threshold with its sums scaled by `factor`, a power of two
    /// (exact: both sides of `x · V > S` scale alike).
    fn rescaled(self, factor: f64) -> Threshold {
        Threshold::at(self.accepted_sum * factor, self.v)
    }

    /// What decides the candidate after the `seen`-th, at scaled running
    /// sum `running`: direct coins for the first `DIRECT · min(K, 64)` candidates, a
    /// fresh threshold from `running` after them.
    ///
    /// Coins cost a quotient and K/4 random words even when no slot takes
    /// the candidate; a threshold costs a root, then a multiply per push,
    /// and a crossing (probability about `K w/S`, so `K/n` for the n-th of
    /// similar weights) costs more than coins. Either way the law is the
    /// same: given the slots, each slot takes the next candidate
    /// independently with probability `w'/S'`.
    #[inline(always)]
    pub(super) fn after<R: Rng + ?Sized>(
        seen: u64,
        running: f64,
        k: usize,
        rng: &mut R,
    ) -> Threshold {
        if in_direct_phase(seen, k) {
            return Threshold::direct(running);
        }
        Threshold::draw(running, k, rng)
    }

    /// Like [`after`](Self::after), but a threshold is only marked, with
    /// `v = ∞` so that the next push reaches it, and drawn there by
    /// [`cross`] from the same `running`: the same law (the root is
    /// independent of everything before it), and no root is drawn for a
    /// stream that ends here, as a whole stream given to `extend` often
    /// does.
    #[inline]
    pub(super) fn deferred(seen: u64, running: f64, k: usize) -> Threshold {
        if in_direct_phase(seen, k) {
            return Threshold::direct(running);
        }
        Threshold::at(running, DEFERRED)
    }

    /// A fresh threshold from the scaled running sum `running`.
    #[inline]
    pub(super) fn draw<R: Rng + ?Sized>(running: f64, k: usize, rng: &mut R) -> Threshold {
        Threshold::at(running, root_uniform(k, rng))
    }

    /// What decides the next candidate, as stored: the bound is left out,
    /// as [`at`](Self::at) recomputes it.
    #[cfg(feature = "serde")]
    pub(super) fn stored(&self) -> Next {
        let at = self.accepted_sum;
        match self.v {
            DIRECT_ROOT => Next::Direct { at },
            DEFERRED => Next::Deferred { at },
            root => Next::Threshold { at, root },
        }
    }

    /// The threshold of `k` slots from its stored form, checked: a sum
    /// in [0, LIMIT] (every running sum is), a drawn root in (0, 1], and
    /// direct decisions for one slot only before any weight (`START`: one
    /// slot has no direct phase).
    #[cfg(feature = "serde")]
    pub(super) fn from_stored(next: Next, k: usize) -> Result<Threshold, &'static str> {
        let (at, v) = match next {
            Next::Direct { at } => {
                if k == 1 && at != 0.0 {
                    return Err("next: direct decisions of one slot after a weight");
                }
                (at, DIRECT_ROOT)
            }
            Next::Deferred { at } => (at, DEFERRED),
            Next::Threshold { at, root } => {
                if !(root > 0.0 && root <= 1.0) {
                    return Err("next.root: not in (0, 1]");
                }
                (at, root)
            }
        };
        if !(0.0..=LIMIT).contains(&at) {
            return Err("next.at: negative, not finite or beyond 2^960");
        }
        Ok(Threshold::at(at, v))
    }
}

/// The lowest scaled running sum that might cross a threshold at
/// `accepted_sum` with root `v`: below the exact S/v, and at most
/// [`LIMIT`], where the sum must be rescaled.
///
/// fl(S/v) errs by at most 2⁻⁵³ relative in the normal range, so
/// fl(S/v)·(1 − 2⁻⁵²) lies below S/v; subtracting the smallest subnormal
/// does the same in the subnormal range, where errors are absolute, and
/// changes nothing above it. For S = 0 or v = ∞ the bound is 0.
#[inline]
fn bound(accepted_sum: f64, v: f64) -> f64 {
    const BELOW_ONE: f64 = 1.0 - f64::EPSILON;
    let below = (accepted_sum / v) * BELOW_ONE - f64::from_bits(1);
    // Compare-and-select, which compiles to max and min instructions.
    let below = if below > 0.0 { below } else { 0.0 };
    if below < LIMIT { below } else { LIMIT }
}

/// `next`, the running sum with `weight` added, when it is within
/// [`LIMIT`]; else the sum and the threshold are rescaled by 2⁻⁶⁴ as often
/// as that needs (exact) and the weight is added again. The one rescaling
/// step of every push.
#[inline(always)]
pub(super) fn within_limit(
    sum: &mut WeightSum,
    threshold: &mut Threshold,
    next: WeightSum,
    weight: f64,
) -> WeightSum {
    if next.scaled() > LIMIT {
        (*sum, *threshold) = rescaled_for(*sum, *threshold, weight);
        return sum.plus(weight * sum.scale());
    }
    next
}

/// The sum and threshold rescaled by 2⁻⁶⁴ as often as adding `weight`
/// needs; out of line, as it is rare.
#[cold]
#[inline(never)]
fn rescaled_for(
    mut sum: WeightSum,
    mut threshold: Threshold,
    weight: f64,
) -> (WeightSum, Threshold) {
    while sum.plus(weight * sum.scale()).scaled() > LIMIT {
        threshold = threshold.rescaled(sum.rescale());
    }
    (sum, threshold)
}

/// A push whose running sum `next` reached the threshold's bound, with
/// what deciding it needs: the slots, the sum before it, the threshold,
/// the candidate (`make` builds what a slot holds, `weight` as pushed) and
/// the count of candidates seen.
pub(super) struct Crossing<'a, P, O, F> {
    pub(super) slots: &'a mut [Cell<P, O>],
    pub(super) sum: WeightSum,
    pub(super) next: WeightSum,
    pub(super) threshold: Threshold,
    pub(super) make: F,
    pub(super) weight: f64,
    pub(super) seen: u64,
}

impl<P: Clone, O: Order, F: FnOnce() -> P> Crossing<'_, P, O, F> {
    /// [`decide`](Self::decide), out of line: the crossing of K ≥ 2 slots,
    /// whose code would crowd the push loop.
    #[cold]
    pub(super) fn decide_cold<R: Rng + ?Sized>(self, rng: &mut R) -> (WeightSum, Threshold, bool) {
        self.decide(rng)
    }

    /// Rescales if needed, decides exactly whether the running sum crosses
    /// the threshold, then which slots take the candidate; builds the
    /// sample once, clones it into them, and chooses what decides the next
    /// candidate. Returns the new sum, the new threshold and whether any
    /// slot took the candidate.
    #[inline(always)]
    pub(super) fn decide<R: Rng + ?Sized>(self, rng: &mut R) -> (WeightSum, Threshold, bool) {
        let Crossing {
            slots,
            mut sum,
            next,
            mut threshold,
            make,
            weight,
            seen,
        } = self;
        let next = within_limit(&mut sum, &mut threshold, next, weight);
        if threshold.v == DEFERRED {
            // A deferred threshold, drawn from the sum it was marked at.
            threshold = Threshold::draw(threshold.accepted_sum, slots.len(), rng);
        }
        let k = slots.len();
        let running = next.scaled();
        // The weight as the sum holds it: 0 for a zero weight (or one below
        // 2⁻¹⁰⁷⁴ of the scale), which no slot may take.
        let w = weight * next.scale();
        // One slot is never decided directly (`in_direct_phase`; `START` it
        // reads as a threshold): saying so here keeps the coins out of its
        // inlined crossing.
        let direct = k > 1 && threshold.is_direct();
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
        let mut make = Some(make);
        let mut built = None;
        let p = w / running;
        let kp = k as f64 * p;
        if w >= running {
            // All the weight so far (the first positive one): p = 1, every
            // slot, no random number; the permutation restarts.
            for (i, slot) in slots.iter_mut().enumerate() {
                put(slot, &mut built, &mut make, weight);
                slot.order = O::of(i);
            }
        } else if direct {
            // Each slot independently with probability w/S.
            coins(slots, w, running, &mut built, &mut make, weight, rng);
        } else if k == 1 {
            // A crossing of one slot replaces it: the jump rule's acceptance.
            let slot = &mut slots[0];
            slot.sample = make.take().map(|make| make()).expect("built once");
            slot.weight = weight;
            return (next, Threshold::after(seen, running, k, rng), true);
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
                slot.sample = make.take().map(|make| make()).expect("built once");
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
                let target = slots[i].order.index();
                put(&mut slots[target], &mut built, &mut make, weight);
            }
            // The last taker gets the sample itself.
            let target = slots[r - 1].order.index();
            let sample = built
                .take()
                .or_else(|| make.take().map(|make| make()))
                .expect("built once");
            slots[target].sample = sample;
            slots[target].weight = weight;
            return (next, Threshold::after(seen, running, k, rng), true);
        }
        let taken = built.is_some();
        (next, Threshold::after(seen, running, k, rng), taken)
    }
}
