//! The fuzz harnesses: each checks its invariants after every step and
//! panics on a violation. Shared by the fuzz targets in `fuzz_targets/` and
//! by `tests/fuzz_regressions.rs`, which replays the saved crash inputs.

#![allow(dead_code)]

use core::cmp::Ordering;

/// Unit roundoff, 2⁻⁵³: the relative error of one rounding.
const U: f64 = f64::EPSILON / 2.0;

/// `x · 2^k` for `x` in [0.5, 2) and any `k`, rounded once.
fn scale2(x: f64, k: i32) -> f64 {
    let pow2 = |k: i32| f64::from_bits(((1023 + k) as u64) << 52);
    if k > 1023 {
        f64::INFINITY
    } else if k >= -1022 {
        x * pow2(k)
    } else if k < -1100 {
        // Below 2⁻¹⁰⁹⁹, under half the smallest subnormal.
        0.0
    } else {
        // x · 2⁻¹⁰⁰⁰ is normal and exact; only the last product rounds.
        x * pow2(-1000) * pow2(k + 1000)
    }
}

/// `(m, e)` with `w = m · 2^e` and `m` in [1, 2), for finite `w > 0`.
fn split(w: f64) -> (f64, i32) {
    let (w, offset) = if w < f64::MIN_POSITIVE {
        (w * 2f64.powi(64), -64)
    } else {
        (w, 0)
    };
    let bits = w.to_bits();
    let mantissa = f64::from_bits((bits & ((1 << 52) - 1)) | (1023 << 52));
    (mantissa, ((bits >> 52) & 0x7ff) as i32 - 1023 + offset)
}

/// An exact sum of non-negative finite `f64`s: every such number is an
/// integer multiple of 2⁻¹⁰⁷⁴ below 2¹⁰²⁴, so a 2176-bit integer holds any
/// sum of up to 2⁶⁴ of them without rounding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExactSum {
    /// Little-endian 64-bit limbs of the sum in units of 2⁻¹⁰⁷⁴.
    limbs: Vec<u64>,
}

impl Default for ExactSum {
    fn default() -> Self {
        Self::new()
    }
}

impl Ord for ExactSum {
    fn cmp(&self, other: &Self) -> Ordering {
        self.limbs.iter().rev().cmp(other.limbs.iter().rev())
    }
}

impl PartialOrd for ExactSum {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl ExactSum {
    const LIMBS: usize = 34;

    pub fn new() -> ExactSum {
        ExactSum {
            limbs: vec![0; Self::LIMBS],
        }
    }

    /// The exact value of a finite `w ≥ 0`.
    pub fn of(w: f64) -> ExactSum {
        let mut s = ExactSum::new();
        s.add(w);
        s
    }

    /// f64::MAX plus half an ulp, `(2⁵⁴ − 1)·2⁹⁷⁰`: the least sum that
    /// rounds to +∞ (the tie rounds to the even 2¹⁰²⁴).
    pub fn overflow_threshold() -> ExactSum {
        // In units of 2⁻¹⁰⁷⁴ it is (2⁵⁴ − 1)·2²⁰⁴⁴, and 2044 = 31·64 + 60.
        let wide = ((1u128 << 54) - 1) << 60;
        let mut threshold = ExactSum::new();
        threshold.limbs[31] = wide as u64;
        threshold.limbs[32] = (wide >> 64) as u64;
        threshold
    }

    /// Adds a finite `w ≥ 0` exactly.
    pub fn add(&mut self, w: f64) {
        assert!(w >= 0.0 && w.is_finite());
        let bits = w.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as u32;
        let fraction = bits & ((1 << 52) - 1);
        // w = mantissa · 2^(shift − 1074).
        let (mantissa, shift) = if exponent == 0 {
            (fraction, 0)
        } else {
            (fraction | 1 << 52, exponent - 1)
        };
        let (limb, offset) = ((shift / 64) as usize, shift % 64);
        let wide = u128::from(mantissa) << offset;
        let mut carry = 0u128;
        for (i, part) in [wide as u64, (wide >> 64) as u64].into_iter().enumerate() {
            let total = u128::from(self.limbs[limb + i]) + u128::from(part) + carry;
            self.limbs[limb + i] = total as u64;
            carry = total >> 64;
        }
        let mut i = limb + 2;
        while carry > 0 {
            let total = u128::from(self.limbs[i]) + carry;
            self.limbs[i] = total as u64;
            carry = total >> 64;
            i += 1;
        }
    }

    /// `|self − other|`, exactly.
    pub fn abs_diff(&self, other: &ExactSum) -> ExactSum {
        let (big, small) = if self >= other {
            (self, other)
        } else {
            (other, self)
        };
        let mut out = big.clone();
        let mut borrow = false;
        for (o, &s) in out.limbs.iter_mut().zip(&small.limbs) {
            let (d, b1) = o.overflowing_sub(s);
            let (d, b2) = d.overflowing_sub(u64::from(borrow));
            *o = d;
            borrow = b1 || b2;
        }
        out
    }

    /// `⌊self / 2^k⌋`, for `k < 64`.
    pub fn shr(&self, k: u32) -> ExactSum {
        assert!(k > 0 && k < 64);
        let mut out = ExactSum::new();
        for i in 0..Self::LIMBS {
            let above = self.limbs.get(i + 1).map_or(0, |&l| l << (64 - k));
            out.limbs[i] = self.limbs[i] >> k | above;
        }
        out
    }

    /// The number of significant bits, 0 for 0.
    fn bit_len(&self) -> usize {
        self.limbs
            .iter()
            .rposition(|&l| l != 0)
            .map_or(0, |i| 64 * i + 64 - self.limbs[i].leading_zeros() as usize)
    }

    /// Bits `low .. low + count` (count ≤ 64).
    fn bits(&self, low: usize, count: usize) -> u64 {
        let (limb, offset) = (low / 64, low % 64);
        let wide = u128::from(self.limbs[limb])
            | u128::from(self.limbs.get(limb + 1).copied().unwrap_or(0)) << 64;
        let mask = if count == 64 {
            u64::MAX
        } else {
            (1 << count) - 1
        };
        (wide >> offset) as u64 & mask
    }

    /// Whether any bit below bit `i` is set.
    fn any_below(&self, i: usize) -> bool {
        self.limbs[..i / 64].iter().any(|&l| l != 0) || self.bits(i / 64 * 64, i % 64) != 0
    }

    /// The sum rounded to 53 significant bits, ties to even, as `(m, e)`
    /// with value `m · 2^e`, `m < 2⁵³`: the rounding of an `f64` with an
    /// unbounded exponent. `None` for 0.
    pub fn rounded(&self) -> Option<(u64, i32)> {
        let len = self.bit_len();
        if len == 0 {
            return None;
        }
        if len <= 53 {
            return Some((self.limbs[0], -1074));
        }
        let low = len - 53;
        let mut m = self.bits(low, 53);
        let half = self.bits(low - 1, 1) == 1;
        if half && (m & 1 == 1 || self.any_below(low - 1)) {
            m += 1;
        }
        let mut e = low as i32 - 1074;
        if m == 1 << 53 {
            m >>= 1;
            e += 1;
        }
        Some((m, e))
    }

    /// The sum rounded once to an `f64`: +∞ from the overflow threshold on.
    pub fn to_f64(&self) -> f64 {
        match self.rounded() {
            None => 0.0,
            // Below 2⁵³ units every integer is an f64 multiple of 2⁻¹⁰⁷⁴.
            Some((m, -1074)) => m as f64 * f64::from_bits(1),
            Some((m, e)) => scale2(m as f64 / 2f64.powi(52), e + 52),
        }
    }

    /// `w / Σ` with Σ rounded once, then the quotient: two roundings of
    /// at most u each (below 2⁻¹⁰²², of half the smallest subnormal).
    pub fn ratio(&self, w: f64) -> f64 {
        let (mut m, mut e) = self.rounded().expect("a positive sum");
        if w == 0.0 {
            return 0.0;
        }
        let shift = m.leading_zeros() as i32 - 11;
        m <<= shift;
        e -= shift;
        let (mw, ew) = split(w);
        let ms = m as f64 / 2f64.powi(52);
        let q = mw / ms;
        let (mq, eq) = split(q);
        scale2(mq, ew - (e + 52) + eq)
    }

    /// The sum as `(m, e)` with value `m · 2^e`, `m` the top 64 bits.
    fn top(&self) -> Option<(u64, i32)> {
        let high = self.limbs.iter().rposition(|&l| l != 0)?;
        let value = if high == 0 {
            u128::from(self.limbs[0])
        } else {
            u128::from(self.limbs[high]) << 64 | u128::from(self.limbs[high - 1])
        };
        let bits = 128 - value.leading_zeros() as i32;
        let drop = (bits - 64).max(0);
        let base = if high == 0 { 0 } else { 64 * (high as i32 - 1) };
        Some(((value >> drop) as u64, base + drop - 1074))
    }

    /// ln of the sum (`-inf` for 0), to about 1e-16 relative.
    pub fn ln(&self) -> f64 {
        match self.top() {
            None => f64::NEG_INFINITY,
            Some((m, e)) => (m as f64).ln() + f64::from(e) * core::f64::consts::LN_2,
        }
    }

    pub fn is_zero(&self) -> bool {
        self.limbs.iter().all(|&l| l == 0)
    }

    /// Whether the sum rounds to +∞ as an `f64`: whether it reaches the
    /// overflow threshold. Decided on the limbs, exactly: a sum within an
    /// ulp of f64::MAX differs from it in ln by about 1e-16, below ln's own
    /// rounding near 709.8, so the logarithm cannot tell.
    pub fn rounds_to_infinity(&self) -> bool {
        *self >= Self::overflow_threshold()
    }
}

/// Checks a weight sum against the exact one.
///
/// The library's sum is compensated (Neumaier 1974): each addition's
/// rounding error is kept exactly in `lo`, so `hi + lo` misses the exact
/// sum only by `lo`'s own roundings (n terms, each at most u·Σ, summed
/// plainly: under n²u²·Σ) and by the plain 8-lane block sums `extend`
/// skips with (four roundings deep: under 4.0001u of each block); reading
/// `hi + lo` as one `f64` rounds once more (u). So Σw errs by at most
/// (5.0001u + n²u²)·Σ, within 4 ulps (8u) for n < 2²⁶, while a plain
/// running sum loses a whole ulp to every addend below half an ulp.
pub fn check_sum(weight_sum: f64, log_weight_sum: f64, reference: &Reference) {
    let exact = &reference.sum;
    assert!(weight_sum >= 0.0, "Σw = {weight_sum}");
    assert!(!log_weight_sum.is_nan());
    if exact.is_zero() {
        assert_eq!(weight_sum, 0.0);
        assert_eq!(log_weight_sum, f64::NEG_INFINITY);
        return;
    }
    // Overflow, both ways: +∞ iff the sum rounds past f64::MAX, where Σw
    // reads `hi + lo` rounded once. `hi + lo` is Σ to the bound above, so
    // only a Σ that close to the threshold may go either way. Near it Σ
    // and the blocks' sum B are at most 2·MAX, so the bound is below
    // 12u·min(B, MAX) + 2n²u²·MAX (above 2·MAX, Σw is +∞ regardless).
    let n = 2.0 * reference.terms as f64 + 2.0;
    let blocks = reference.blocks.to_f64().min(f64::MAX);
    let margin = 12.0 * U * blocks + 2.0 * n * n * U * U * f64::MAX;
    let threshold = ExactSum::overflow_threshold();
    let mut high = threshold.clone();
    high.add(margin);
    let mut low = exact.clone();
    low.add(margin);
    if *exact >= high {
        assert_eq!(weight_sum, f64::INFINITY, "Σ rounds to +∞");
    } else if low < threshold {
        assert!(weight_sum.is_finite(), "Σw overflowed below f64::MAX");
    }
    if weight_sum.is_finite() {
        // |Σw − Σ| ≤ 4 ulps = 2⁻⁵⁰·Σ, exactly: both are whole units.
        let error = ExactSum::of(weight_sum).abs_diff(exact);
        assert!(
            error <= exact.shr(50),
            "Σw = {weight_sum:e}, exact {:e}",
            exact.to_f64()
        );
    }
    // Each ln adds two terms of up to |ln Σ| + 45 (ln 2⁶⁴ ≈ 44.4), each
    // rounded about twice, and Σw's own error adds 8u: 2⁻⁴⁹·(|ln Σ| + 64)
    // covers both sides with room.
    let expected = exact.ln();
    assert!(
        (log_weight_sum - expected).abs() <= (expected.abs() + 64.0) * 2f64.powi(-49),
        "ln Σw = {log_weight_sum}, exact {expected}"
    );
}

/// The counts and exact weight sum of a stream so far.
#[derive(Debug, Default)]
pub struct Reference {
    pub candidates: u64,
    pub invalid: u64,
    pub sum: ExactSum,
    /// The valid weights of whole 16-blocks given to `extend`: those the
    /// library may add as one plain block sum.
    pub blocks: ExactSum,
    /// Additions into the running sum: weights and merged sums.
    pub terms: u64,
}

impl Reference {
    pub fn new() -> Reference {
        Reference::default()
    }

    /// Records one pushed weight: valid ones add to the sum (−0 as 0).
    pub fn see(&mut self, w: f64) {
        self.candidates += 1;
        self.terms += 1;
        match ris::WeightError::check(w) {
            Ok(w) => self.sum.add(w.abs()),
            Err(_) => self.invalid += 1,
        }
    }

    /// Records the weights of one `extend` call.
    pub fn see_slice(&mut self, weights: &[f64]) {
        for (i, &w) in weights.iter().enumerate() {
            self.see(w);
            if i < weights.len() / BLOCK * BLOCK && is_valid(w) {
                self.blocks.add(w.abs());
            }
        }
    }
}

/// Whether `w` is a valid weight: finite and ≥ 0 (−0 included).
fn is_valid(w: f64) -> bool {
    ris::WeightError::check(w).is_ok()
}

/// Whether a sample of weight `w` may be selected: finite and positive.
fn selectable(w: f64) -> bool {
    is_valid(w) && w > 0.0
}

/// The slice length of `extend_with`'s blocks (`src/sum.rs`).
const BLOCK: usize = 16;

/// One operation; weights are raw `f64` bit patterns.
///
/// Saved inputs depend on this layout: arbitrary picks a variant by
/// `(u32 · count) >> 32`, so adding one changes how every saved input
/// decodes, and `fuzz/regressions/` must be re-encoded.
#[derive(Debug, Clone, arbitrary::Arbitrary)]
pub enum Op {
    Push(u64),
    PushWith(u64),
    TryPush(u64),
    /// Merge a fresh reservoir fed these weights.
    Merge(Vec<u64>),
    /// `extend` with `weights` cycled to `16·(blocks % 16)` more: whole
    /// blocks of them, cheap for the fuzzer to make long.
    Extend {
        weights: Vec<u64>,
        blocks: u8,
    },
    /// The same through `extend_with`, counting the samples built.
    ExtendWith {
        weights: Vec<u64>,
        blocks: u8,
    },
}

/// The weights of an `Extend` operation.
fn cycled(weights: &[u64], blocks: u8) -> Vec<f64> {
    let len = weights.len() + BLOCK * usize::from(blocks % 16);
    weights
        .iter()
        .cycle()
        .take(if weights.is_empty() { 0 } else { len })
        .map(|&b| f64::from_bits(b))
        .collect()
}

/// What the operation harness needs of a reservoir type. Samples carry
/// their own weight, so the checks can see that it was positive.
trait Subject: Clone + PartialEq + core::fmt::Debug {
    /// Whether `extend_with` builds at most one sample per call.
    const BUILDS_ONCE: bool;
    fn new() -> Self;
    fn push(&mut self, w: f64, rng: &mut rand_xoshiro::Xoshiro256PlusPlus) -> bool;
    fn push_with(
        &mut self,
        make: impl FnOnce() -> f64,
        w: f64,
        rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
    ) -> bool;
    fn try_push(
        &mut self,
        w: f64,
        rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
    ) -> Result<bool, ris::WeightError>;
    fn extend(&mut self, weights: &[f64], rng: &mut rand_xoshiro::Xoshiro256PlusPlus) -> bool;
    fn extend_with(
        &mut self,
        weights: &[f64],
        make: impl FnMut(usize) -> f64,
        rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
    ) -> bool;
    fn merge(&mut self, other: Self, rng: &mut rand_xoshiro::Xoshiro256PlusPlus);
    /// The selected samples' bits, in slot order.
    fn selection(&self) -> Vec<u64>;
    /// Asserts the type's invariants against the reference.
    fn check(&self, reference: &Reference);
}

/// Checks what a push or `extend` reported against what it did: nothing
/// selected leaves the selection as it was; a selection holds `w`.
fn check_selected<S: Subject>(subject: &S, before: &[u64], accepted: bool, w: f64) {
    let after = subject.selection();
    if accepted {
        assert!(
            after.contains(&w.to_bits()),
            "accepted {w} but kept {after:?}"
        );
    } else {
        assert_eq!(after, before, "nothing accepted, yet the selection changed");
    }
}

/// Runs `ops` on a `S`, checking every invariant after every step.
fn run_ops<S: Subject>(seed: u64, ops: Vec<Op>) {
    use rand::SeedableRng;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut subject = S::new();
    let mut reference = Reference::new();
    for op in ops {
        let before = subject.selection();
        match op {
            Op::Push(bits) => {
                let w = f64::from_bits(bits);
                let accepted = subject.push(w, &mut rng);
                check_selected(&subject, &before, accepted, w);
                reference.see(w);
            }
            Op::PushWith(bits) => {
                let w = f64::from_bits(bits);
                let mut built = 0;
                let accepted = subject.push_with(
                    || {
                        built += 1;
                        w
                    },
                    w,
                    &mut rng,
                );
                assert_eq!(
                    built,
                    u32::from(accepted),
                    "push_with built once per acceptance"
                );
                check_selected(&subject, &before, accepted, w);
                reference.see(w);
            }
            Op::TryPush(bits) => {
                let w = f64::from_bits(bits);
                let state = subject.clone();
                match subject.try_push(w, &mut rng) {
                    Ok(accepted) => {
                        assert!(is_valid(w), "try_push accepted the weight {w}");
                        check_selected(&subject, &before, accepted, w);
                        reference.see(w);
                    }
                    Err(e) => {
                        assert_eq!(Err(e), ris::WeightError::check(w));
                        assert_eq!(subject, state, "a failed try_push changed the state");
                    }
                }
            }
            Op::Merge(list) => {
                let mut other = S::new();
                for bits in list {
                    let w = f64::from_bits(bits);
                    other.push(w, &mut rng);
                    reference.see(w);
                }
                subject.merge(other, &mut rng);
                reference.terms += 1;
            }
            Op::Extend { weights, blocks } => {
                let weights = cycled(&weights, blocks);
                let accepted = subject.extend(&weights, &mut rng);
                let after = subject.selection();
                if accepted {
                    assert!(
                        after.iter().any(|&b| weights.contains(&f64::from_bits(b))),
                        "extend selected, but none of its weights: {after:?}"
                    );
                } else {
                    assert_eq!(after, before, "extend selected nothing, yet changed");
                }
                reference.see_slice(&weights);
            }
            Op::ExtendWith { weights, blocks } => {
                let weights = cycled(&weights, blocks);
                let mut built = Vec::new();
                let accepted = subject.extend_with(
                    &weights,
                    |i| {
                        built.push(i);
                        weights[i]
                    },
                    &mut rng,
                );
                assert_eq!(accepted, !built.is_empty(), "built {built:?}");
                assert!(!S::BUILDS_ONCE || built.len() <= 1, "built {built:?}");
                assert!(
                    built.windows(2).all(|p| p[0] < p[1]),
                    "built {built:?}: at most once per push, in order"
                );
                for &i in &built {
                    assert!(
                        selectable(weights[i]),
                        "built {i}, of weight {}",
                        weights[i]
                    );
                }
                match built.last() {
                    Some(&i) => check_selected(&subject, &before, true, weights[i]),
                    None => check_selected(&subject, &before, false, 0.0),
                }
                reference.see_slice(&weights);
            }
        }
        subject.check(&reference);
    }
}

/// Checks shared by both reservoir types: exact counts, the weight sum
/// against the exact one, and no NaN from `contribution_weight`.
fn check_common(
    candidates: u64,
    invalid: u64,
    sum: f64,
    log_sum: f64,
    weight: impl Fn(f64) -> f64,
    reference: &Reference,
) {
    assert_eq!(candidates, reference.candidates);
    assert_eq!(invalid, reference.invalid);
    check_sum(sum, log_sum, reference);
    for g in [1.0, 5e-324, f64::MAX, 0.0, f64::NAN] {
        assert!(!weight(g).is_nan(), "contribution_weight({g}) is NaN");
    }
}

/// Arbitrary operation sequences on `Reservoir`.
pub mod reservoir_ops {
    use super::{Op, Reference, Subject, check_common, run_ops, selectable};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use ris::{Reservoir, WeightError};

    #[derive(Debug, arbitrary::Arbitrary)]
    pub struct Input {
        pub seed: u64,
        pub ops: Vec<Op>,
    }

    impl Subject for Reservoir<f64> {
        const BUILDS_ONCE: bool = true;
        fn new() -> Self {
            Reservoir::new()
        }
        fn push(&mut self, w: f64, rng: &mut Xoshiro256PlusPlus) -> bool {
            Reservoir::push(self, w, w, rng)
        }
        fn push_with(
            &mut self,
            make: impl FnOnce() -> f64,
            w: f64,
            rng: &mut Xoshiro256PlusPlus,
        ) -> bool {
            Reservoir::push_with(self, make, w, rng)
        }
        fn try_push(&mut self, w: f64, rng: &mut Xoshiro256PlusPlus) -> Result<bool, WeightError> {
            Reservoir::try_push(self, w, w, rng)
        }
        fn extend(&mut self, weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> bool {
            Reservoir::extend(self, weights, weights, rng)
        }
        fn extend_with(
            &mut self,
            weights: &[f64],
            make: impl FnMut(usize) -> f64,
            rng: &mut Xoshiro256PlusPlus,
        ) -> bool {
            Reservoir::extend_with(self, weights, make, rng)
        }
        fn merge(&mut self, other: Self, rng: &mut Xoshiro256PlusPlus) {
            Reservoir::merge(self, other, rng)
        }
        fn selection(&self) -> Vec<u64> {
            self.sample().map(|w| w.to_bits()).into_iter().collect()
        }
        fn check(&self, reference: &Reference) {
            check_common(
                self.candidates(),
                self.invalid(),
                self.weight_sum(),
                self.log_weight_sum(),
                |g| self.contribution_weight(g),
                reference,
            );
            let p = self.sample_probability();
            assert!((0.0..=1.0).contains(&p), "sample probability {p}");
            match self.sample() {
                Some(&w) => assert!(selectable(w), "selected a weight of {w}"),
                None => assert!(
                    reference.sum.is_zero(),
                    "no sample despite a positive weight"
                ),
            }
        }
    }

    pub fn run(input: Input) {
        run_ops::<Reservoir<f64>>(input.seed, input.ops);
    }
}

/// The same operations on `MultiReservoir<_, 4>`.
pub mod multi_reservoir {
    use super::{Op, Reference, Subject, check_common, run_ops, selectable};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use ris::{MultiReservoir, WeightError};

    #[derive(Debug, arbitrary::Arbitrary)]
    pub struct Input {
        pub seed: u64,
        pub ops: Vec<Op>,
    }

    /// Four slots (the largest-of-K root, one word of lanes) and 17 (the
    /// `ln`/`exp` root, five words of lanes, the last one partly used).
    impl<const K: usize> Subject for MultiReservoir<f64, K> {
        const BUILDS_ONCE: bool = false;
        fn new() -> Self {
            MultiReservoir::new()
        }
        fn push(&mut self, w: f64, rng: &mut Xoshiro256PlusPlus) -> bool {
            MultiReservoir::push(self, w, w, rng)
        }
        fn push_with(
            &mut self,
            make: impl FnOnce() -> f64,
            w: f64,
            rng: &mut Xoshiro256PlusPlus,
        ) -> bool {
            MultiReservoir::push_with(self, make, w, rng)
        }
        fn try_push(&mut self, w: f64, rng: &mut Xoshiro256PlusPlus) -> Result<bool, WeightError> {
            MultiReservoir::try_push(self, w, w, rng)
        }
        fn extend(&mut self, weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> bool {
            MultiReservoir::extend(self, weights, weights, rng)
        }
        fn extend_with(
            &mut self,
            weights: &[f64],
            make: impl FnMut(usize) -> f64,
            rng: &mut Xoshiro256PlusPlus,
        ) -> bool {
            MultiReservoir::extend_with(self, weights, make, rng)
        }
        fn merge(&mut self, other: Self, rng: &mut Xoshiro256PlusPlus) {
            MultiReservoir::merge(self, other, rng)
        }
        fn selection(&self) -> Vec<u64> {
            self.samples().map(|w| w.to_bits()).collect()
        }
        fn check(&self, reference: &Reference) {
            check_common(
                self.candidates(),
                self.invalid(),
                self.weight_sum(),
                self.log_weight_sum(),
                |g| self.contribution_weight(g),
                reference,
            );
            let samples: Vec<f64> = self.samples().copied().collect();
            assert_eq!(samples.len(), if reference.sum.is_zero() { 0 } else { K });
            for (k, &w) in samples.iter().enumerate() {
                assert!(selectable(w), "slot {k} selected a weight of {w}");
                let p = self.sample_probability(k);
                assert!((0.0..=1.0).contains(&p), "slot {k}: probability {p}");
            }
        }
    }

    pub fn run(input: Input) {
        run_ops::<MultiReservoir<f64, 4>>(input.seed, input.ops.clone());
        run_ops::<MultiReservoir<f64, 17>>(input.seed, input.ops);
    }
}

/// Arbitrary weights and uniforms through the CDF baselines.
pub mod cdf_baselines {
    use super::{ExactSum, U};
    use arbitrary::Arbitrary;
    use ris::WeightError;
    use ris::cdf::{self, AliasTable, Cdf};

    #[derive(Debug, Arbitrary)]
    pub struct Input {
        /// Raw `f64` bit patterns.
        pub weights: Vec<u64>,
        /// A uniform in [0, 1) from its top 53 bits.
        pub u: u64,
        pub column: u32,
    }

    pub fn run(input: Input) {
        let weights: Vec<f64> = input.weights.iter().map(|&b| f64::from_bits(b)).collect();
        let u = (input.u >> 11) as f64 / (1u64 << 53) as f64;
        let first_error = weights.iter().find_map(|&w| WeightError::check(w).err());
        let any_positive = weights
            .iter()
            .any(|&w| WeightError::check(w).is_ok_and(|w| w > 0.0));
        let expected = match first_error {
            Some(e) => Err(e),
            None if !any_positive => Err(WeightError::NoPositiveWeight),
            None => Ok(()),
        };
        let positive = |i: usize| WeightError::check(weights[i]).is_ok_and(|w| w > 0.0);
        let scanned = cdf::scan(&weights, u);
        match scanned {
            Some(i) => assert!(positive(i), "scan chose index {i} of weight {}", weights[i]),
            None => assert!(
                !any_positive,
                "scan found nothing despite a positive weight"
            ),
        }
        let table = Cdf::new(&weights);
        let alias = AliasTable::new(&weights);
        assert_eq!(table.as_ref().map(|_| ()).map_err(|&e| e), expected);
        assert_eq!(alias.as_ref().map(|_| ()).map_err(|&e| e), expected);
        if let (Ok(table), Ok(alias)) = (table, alias) {
            let i = table.sample_at(u);
            assert!(positive(i), "Cdf chose index {i} of weight {}", weights[i]);
            assert_eq!(Some(i), scanned, "scan and Cdf disagree at u = {u}");
            let j = alias.sample_at(input.column as usize % weights.len(), u);
            assert!(
                positive(j),
                "AliasTable chose index {j} of weight {}",
                weights[j]
            );
            let mut sum = ExactSum::new();
            for &w in &weights {
                sum.add(w.abs());
            }
            let n = weights.len() as f64;
            // Below 2⁻¹⁰²² both sides round to the grid of 2⁻¹⁰⁷⁴.
            let tiny = 2.0 * f64::from_bits(1);
            for (k, &w) in weights.iter().enumerate() {
                let (p, q) = (table.probability(k), alias.probability(k));
                assert!((0.0..=1.0).contains(&p) && (0.0..=1.0).contains(&q));
                let exact = sum.ratio(w.abs());
                // AliasTable: w_k over a plain sum, (n − 1) roundings, and
                // the division, against the reference's two: n + 2 times
                // u; n + 4 allows the second-order terms.
                let slack = (n + 4.0) * U * exact + tiny;
                assert!(
                    (q - exact).abs() <= slack,
                    "AliasTable p({k}) = {q:e}, exact {exact:e}"
                );
                // Cdf: C_k − C_{k−1} over C_{n−1}, where the running sum
                // C_k errs by up to k·u·Σ: (2k − 1)·u absolute more, and
                // (2k + 1)·u allows the second-order terms.
                let slack = slack + (2 * k + 1) as f64 * U;
                assert!(
                    (p - exact).abs() <= slack,
                    "Cdf p({k}) = {p:e}, exact {exact:e}"
                );
            }
        }
    }
}

/// Arbitrary finished reservoirs and target values through
/// `Reuse::combine`, against a plain implementation in log space.
#[path = "reuse_combine.rs"]
pub mod reuse_combine;
