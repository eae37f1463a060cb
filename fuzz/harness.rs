//! The fuzz harnesses: each checks its invariants after every step and
//! panics on a violation. Shared by the fuzz targets in `fuzz_targets/` and
//! by `tests/fuzz_regressions.rs`, which replays the saved crash inputs.

#![allow(dead_code)]

/// An exact sum of non-negative finite `f64`s: every such number is an
/// integer multiple of 2⁻¹⁰⁷⁴ below 2¹⁰²⁴, so a 2176-bit integer holds any
/// sum of up to 2⁶⁴ of them without rounding.
#[derive(Debug, Clone, Default)]
pub struct ExactSum {
    /// Little-endian 64-bit limbs of the sum in units of 2⁻¹⁰⁷⁴.
    limbs: Vec<u64>,
}

impl ExactSum {
    const LIMBS: usize = 34;

    pub fn new() -> ExactSum {
        ExactSum {
            limbs: vec![0; Self::LIMBS],
        }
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

    /// Whether the sum rounds to +∞ as an `f64`: whether it reaches
    /// f64::MAX plus half an ulp, `(2⁵⁴ − 1)·2⁹⁷⁰`, where round-to-nearest
    /// overflows. Decided on the limbs, exactly: a sum within an ulp of
    /// f64::MAX differs from it in ln by about 1e-16, below ln's own
    /// rounding near 709.8, so the logarithm cannot tell.
    pub fn rounds_to_infinity(&self) -> bool {
        // The threshold in units of 2⁻¹⁰⁷⁴ is (2⁵⁴ − 1)·2²⁰⁴⁴, and
        // 2044 = 31·64 + 60.
        let wide = ((1u128 << 54) - 1) << 60;
        let mut threshold = vec![0u64; Self::LIMBS];
        threshold[31] = wide as u64;
        threshold[32] = (wide >> 64) as u64;
        self.limbs.iter().rev().cmp(threshold.iter().rev()) != core::cmp::Ordering::Less
    }
}

/// Checks a weight sum against the exact one: ln agrees to 1e-13
/// absolute, i.e. the sum to 1e-13 relative (compensated summation errs by
/// a few ulps; rescaling drops weights below 2⁻¹⁰⁰⁰ of the sum).
pub fn check_sum(weight_sum: f64, log_weight_sum: f64, exact: &ExactSum) {
    assert!(!weight_sum.is_nan() && !log_weight_sum.is_nan());
    if exact.is_zero() {
        assert_eq!(weight_sum, 0.0);
        assert_eq!(log_weight_sum, f64::NEG_INFINITY);
        return;
    }
    let expected = exact.ln();
    assert!(
        (log_weight_sum - expected).abs() <= 1e-13 * expected.abs().max(1.0),
        "ln Σw = {log_weight_sum}, exact {expected}"
    );
    if weight_sum.is_finite() {
        assert!((weight_sum.ln() - expected).abs() <= 1e-13 * expected.abs().max(1.0));
    } else {
        assert!(exact.rounds_to_infinity(), "Σw overflowed below f64::MAX");
    }
}

/// The counts and exact weight sum of a stream so far.
#[derive(Debug, Default)]
pub struct Reference {
    pub candidates: u64,
    pub invalid: u64,
    pub sum: ExactSum,
}

impl Reference {
    pub fn new() -> Reference {
        Reference {
            sum: ExactSum::new(),
            ..Reference::default()
        }
    }

    /// Records one pushed weight: valid ones add to the sum (−0 as 0).
    pub fn see(&mut self, w: f64) {
        self.candidates += 1;
        match ris::WeightError::check(w) {
            Ok(w) => self.sum.add(w.abs()),
            Err(_) => self.invalid += 1,
        }
    }
}

/// One operation; weights are raw `f64` bit patterns.
#[derive(Debug, arbitrary::Arbitrary)]
pub enum Op {
    Push(u64),
    PushWith(u64),
    TryPush(u64),
    /// Merge a fresh reservoir fed these weights.
    Merge(Vec<u64>),
}

/// What the operation harness needs of a reservoir type. Samples carry
/// their own weight, so the checks can see that it was positive.
trait Subject: Clone + PartialEq + core::fmt::Debug {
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
    fn merge(&mut self, other: Self, rng: &mut rand_xoshiro::Xoshiro256PlusPlus);
    /// Asserts the type's invariants against the reference.
    fn check(&self, reference: &Reference);
}

/// Runs `ops` on a `S`, checking every invariant after every step.
fn run_ops<S: Subject>(seed: u64, ops: Vec<Op>) {
    use rand::SeedableRng;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut subject = S::new();
    let mut reference = Reference::new();
    for op in ops {
        match op {
            Op::Push(bits) => {
                let w = f64::from_bits(bits);
                subject.push(w, &mut rng);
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
                reference.see(w);
            }
            Op::TryPush(bits) => {
                let w = f64::from_bits(bits);
                let before = subject.clone();
                match subject.try_push(w, &mut rng) {
                    Ok(_) => reference.see(w),
                    Err(e) => {
                        assert_eq!(Err(e), ris::WeightError::check(w));
                        assert_eq!(subject, before, "a failed try_push changed the state");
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
    check_sum(sum, log_sum, &reference.sum);
    for g in [1.0, 5e-324, f64::MAX, 0.0, f64::NAN] {
        assert!(!weight(g).is_nan(), "contribution_weight({g}) is NaN");
    }
}

/// Arbitrary operation sequences on `Reservoir`.
pub mod reservoir_ops {
    use super::{Op, Reference, Subject, check_common, run_ops};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use ris::{Reservoir, WeightError};

    #[derive(Debug, arbitrary::Arbitrary)]
    pub struct Input {
        pub seed: u64,
        pub ops: Vec<Op>,
    }

    impl Subject for Reservoir<f64> {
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
        fn merge(&mut self, other: Self, rng: &mut Xoshiro256PlusPlus) {
            Reservoir::merge(self, other, rng)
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
                Some(&w) => assert!(w > 0.0, "selected a weight of {w}"),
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
    use super::{Op, Reference, Subject, check_common, run_ops};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use ris::{MultiReservoir, WeightError};

    #[derive(Debug, arbitrary::Arbitrary)]
    pub struct Input {
        pub seed: u64,
        pub ops: Vec<Op>,
    }

    type Draws = MultiReservoir<f64, 4>;

    impl Subject for Draws {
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
        fn merge(&mut self, other: Self, rng: &mut Xoshiro256PlusPlus) {
            MultiReservoir::merge(self, other, rng)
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
            assert_eq!(samples.len(), if reference.sum.is_zero() { 0 } else { 4 });
            for (k, &w) in samples.iter().enumerate() {
                assert!(w > 0.0, "slot {k} selected a weight of {w}");
                let p = self.sample_probability(k);
                assert!((0.0..=1.0).contains(&p), "slot {k}: probability {p}");
            }
        }
    }

    pub fn run(input: Input) {
        run_ops::<Draws>(input.seed, input.ops);
    }
}

/// Arbitrary weights and uniforms through the CDF baselines.
pub mod cdf_baselines {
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
            for k in 0..weights.len() {
                let (p, q) = (table.probability(k), alias.probability(k));
                assert!((0.0..=1.0).contains(&p) && (0.0..=1.0).contains(&q));
            }
        }
    }
}
