//! Arbitrary finished reservoirs and target values, any bit patterns,
//! through `Reuse::try_combine` under each weighting, and under constant
//! and pairwise weights through the incremental `Combiner` too, its
//! neighbours added in the reverse order: the same Σw, confidence and
//! evaluations, and on the same selection the same W and probability.
//! Each input carries its own domain's target at its sample, read from
//! the same target function (an input whose target there is 0 or invalid
//! is empty).
//!
//! Besides the documented evaluation counts, the capped confidence, a
//! valid W and the input selected, every combination is recomputed from
//! its definition (the formulas of `ReuseWeights` and `Reuse`) by
//! [`Plain`], a second implementation that shares no code with the
//! library: every product and sum in log space, so that nothing overflows
//! or underflows whatever the targets, confidences and W. The MIS weights
//! of the unbiased weightings must sum to 1 wherever this domain's target
//! is positive and some input can produce the point, and the library's
//! ln Σw, the selected input's probability and W must match the plain
//! ones to a relative [`TOLERANCE`].

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::ReuseError;
use ris::reuse::{Combined, Combiner, Finished, Identity, Reuse, ReuseWeights};

#[derive(Debug, Clone, arbitrary::Arbitrary)]
pub struct Input {
    pub seed: u64,
    /// Which weighting, modulo 4.
    pub weights: u8,
    pub canonical: u8,
    pub cap: u32,
    /// (W's bits, confidence, sample) per input.
    pub inputs: Vec<(u64, u32, u8)>,
    /// Target values' bits, read as `targets[(7·domain + y) % len]`.
    pub targets: Vec<u64>,
}

/// The relative error allowed between the library and [`Plain`] (as an
/// absolute error in ln): far above both sides' roundings, far below any
/// weight or normalisation that is wrong by a share of a sample.
///
/// The library rounds each MIS weight at most 2k + 6 times (the pairwise
/// canonical's sum of k ≤ 24 shares, each of four operations), its
/// product with p̂ and W twice, the compensated Σw and W's quotient a few
/// times more: under 70u ≈ 8e-15 relative. The plain side's logarithms
/// are summed with terms up to |ln| ≈ 2300 (three factors near 2^±1074),
/// each rounded to about u·2300 ≈ 3e-13, a few of them in a row: under
/// 2e-12. 1e-10 leaves a factor 50.
pub const TOLERANCE: f64 = 1e-10;

/// A target value is usable when finite and ≥ 0.
fn valid(x: f64) -> bool {
    x >= 0.0 && x.is_finite()
}

/// The same positive targets moved into [2⁻⁶⁴, 2⁶⁴): mantissa kept, the
/// exponent taken modulo 128. Zeros and invalid values stay as they are.
pub fn tame(bits: u64) -> u64 {
    let x = f64::from_bits(bits);
    if !(valid(x) && x > 0.0) {
        return bits;
    }
    let exponent = ((bits >> 52) & 0x7ff) % 128;
    (bits & ((1 << 52) - 1)) | ((1023 - 64 + exponent) << 52)
}

/// Whether the library's MIS weights are plain `f64`s to the last few
/// bits: every positive target within 2^±400, so that every ratio of two
/// targets the weights form is a normal number (≥ 2⁻⁸⁰⁰) and no m_i falls
/// below 2⁻⁸⁴⁰. Beyond that an m_i may underflow, which the library's
/// weights, being `f64`s, cannot avoid; W's range is not limited.
fn well_scaled(targets: &[u64]) -> bool {
    let range = 2f64.powi(-400)..=2f64.powi(400);
    targets.iter().all(|&b| {
        let x = f64::from_bits(b);
        !(valid(x) && x > 0.0) || range.contains(&x)
    })
}

/// ln Σ exp(terms): −∞ for no terms or all −∞.
fn log_sum(terms: impl IntoIterator<Item = f64>) -> f64 {
    let terms: Vec<f64> = terms.into_iter().collect();
    let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if top == f64::NEG_INFINITY {
        return top;
    }
    top + terms.iter().map(|&t| (t - top).exp()).sum::<f64>().ln()
}

/// ln(a / (a + b)) from ln a and ln b; −∞ when a = 0.
fn log_share(a: f64, b: f64) -> f64 {
    if a == f64::NEG_INFINITY {
        a
    } else {
        a - log_sum([a, b])
    }
}

/// The combination of `inputs` for the domain of `inputs[canonical]`, by
/// the formulas alone, in log space.
pub struct Plain<'a> {
    pub weights: ReuseWeights,
    pub inputs: &'a [Finished<u8>],
    pub canonical: usize,
    /// Domain j's target at y, raw: an invalid value counts as 0.
    pub target: &'a dyn Fn(usize, &u8) -> f64,
}

impl Plain<'_> {
    /// ln M_j.
    fn log_m(&self, j: usize) -> f64 {
        f64::from(self.inputs[j].confidence()).ln()
    }

    /// ln ΣM, uncapped: the cap bounds the result's confidence, never the
    /// weights.
    fn log_total(&self) -> f64 {
        (self.inputs.iter())
            .map(|f| f64::from(f.confidence()))
            .sum::<f64>()
            .ln()
    }

    /// ln p̂_j(x), −∞ where the target is 0 or invalid.
    fn log_target(&self, j: usize, x: &u8) -> f64 {
        let v = (self.target)(j, x);
        if valid(v) { v.ln() } else { f64::NEG_INFINITY }
    }

    /// The inputs other than the canonical with positive confidence.
    fn neighbours(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.inputs.len()).filter(|&j| j != self.canonical && self.inputs[j].confidence() > 0)
    }

    /// ln Z(x) = ln Σ_{j: p̂_j(x) > 0} M_j over the canonical (taken as
    /// covering x) and the neighbours.
    fn log_z(&self, x: &u8) -> f64 {
        let covering = self
            .neighbours()
            .filter(|&j| self.log_target(j, x) > f64::NEG_INFINITY);
        log_sum(
            std::iter::once(self.canonical)
                .chain(covering)
                .map(|j| self.log_m(j)),
        )
    }

    /// ln m_j(x), the MIS weight of input j at x (Lin et al. 2022): for
    /// `Constant` M_j/ΣM, for `Z` M_j/Z(x) where p̂_j(x) > 0, and the
    /// balance and pairwise formulas of `ReuseWeights`.
    pub fn log_mis(&self, j: usize, x: &u8) -> f64 {
        let c = self.canonical;
        let total = self.log_total();
        match self.weights {
            ReuseWeights::Constant => self.log_m(j) - total,
            ReuseWeights::Z if j != c && self.log_target(j, x) == f64::NEG_INFINITY => {
                f64::NEG_INFINITY
            }
            ReuseWeights::Z => self.log_m(j) - self.log_z(x),
            ReuseWeights::Balance => {
                let term = |i: usize| self.log_m(i) + self.log_target(i, x);
                let all = std::iter::once(c).chain(self.neighbours());
                log_share(term(j), log_sum(all.filter(|&i| i != j).map(term)))
            }
            _ => {
                let m: f64 = self.inputs.iter().map(|f| f64::from(f.confidence())).sum();
                let log_rest = (m - f64::from(self.inputs[c].confidence())).ln();
                // Rest and canonical, each weighed by its confidence.
                let rest = |i: usize| log_rest + self.log_target(i, x);
                let own = self.log_m(c) + self.log_target(c, x);
                if j == c {
                    let pairs = self
                        .neighbours()
                        .map(|n| self.log_m(n) - total + log_share(own, rest(n)));
                    log_sum(std::iter::once(self.log_m(c) - total).chain(pairs))
                } else {
                    self.log_m(j) - total + log_share(rest(j), own)
                }
            }
        }
    }

    /// Whether input i brings its sample: it has one and confidence.
    fn brings(&self, i: usize) -> bool {
        !self.inputs[i].is_empty() && self.inputs[i].confidence() > 0
    }

    /// ln w_i = ln(m_i(y_i) · p̂(y_i) · W_i), with M_i for m_i under
    /// `Constant` and `Z` (their 1/ΣM and 1/Z come with W); −∞ for an
    /// input that brings nothing.
    pub fn log_weight(&self, i: usize) -> f64 {
        if !self.brings(i) {
            return f64::NEG_INFINITY;
        }
        let y = self.inputs[i].sample().unwrap();
        let g = self.log_target(self.canonical, y);
        if g == f64::NEG_INFINITY {
            return g;
        }
        let m = match self.weights {
            ReuseWeights::Constant | ReuseWeights::Z => self.log_m(i),
            _ => self.log_mis(i, y),
        };
        m + g + self.inputs[i].contribution_weight().ln()
    }

    /// ln W for the sample of input `s`: ln Σw − ln p̂(y) − ln(ΣM or Z(y)
    /// or 1); `None` when the divisor is 0 (Z where no domain covers y).
    pub fn log_w(&self, s: usize) -> Option<f64> {
        let y = self.inputs[s].sample().unwrap();
        let divisor = match self.weights {
            ReuseWeights::Constant => self.log_total(),
            ReuseWeights::Z => self.log_z(y),
            _ => 0.0,
        };
        let log_sum = log_sum((0..self.inputs.len()).map(|i| self.log_weight(i)));
        (divisor > f64::NEG_INFINITY)
            .then(|| log_sum - self.log_target(self.canonical, y) - divisor)
    }

    /// Asserts that the unbiased weightings' m_j sum to 1 at every
    /// input's sample x where p̂(x) > 0 and some input of positive
    /// confidence covers x (the union of their supports); the constant
    /// weights sum to at most 1 there.
    pub fn check_partition(&self) {
        for i in (0..self.inputs.len()).filter(|&i| self.brings(i)) {
            let x = self.inputs[i].sample().unwrap();
            let covering = |j: usize| {
                self.inputs[j].confidence() > 0 && self.log_target(j, x) > f64::NEG_INFINITY
            };
            if self.log_target(self.canonical, x) == f64::NEG_INFINITY
                || !(0..self.inputs.len()).any(covering)
            {
                continue;
            }
            let js = std::iter::once(self.canonical).chain(self.neighbours());
            let sum = log_sum(
                js.filter(|&j| j == self.canonical || covering(j))
                    .map(|j| self.log_mis(j, x)),
            );
            if self.weights.is_unbiased() {
                assert!(
                    sum.abs() <= TOLERANCE,
                    "{:?}: ln Σm = {sum} at {x}",
                    self.weights
                );
            } else {
                assert!(sum <= TOLERANCE, "constant: ln Σm = {sum} at {x}");
            }
        }
    }

    /// Asserts that the library's result matches the plain one: no sample
    /// exactly when Σw = 0; otherwise ln Σw, the selected input's
    /// probability w_s/Σw and W to [`TOLERANCE`] (W below 2⁻¹⁰⁰⁰ to it
    /// plus one unit of 2⁻¹⁰⁷⁴, its rounding in the subnormal range), and
    /// an error exactly when W exceeds f64::MAX.
    pub fn check(&self, result: &Result<Combined<u8>, ReuseError>) {
        self.check_partition();
        let weights: Vec<f64> = (0..self.inputs.len()).map(|i| self.log_weight(i)).collect();
        let log_sum = log_sum(weights.iter().copied());
        let c = match result {
            Err(_) => {
                // Only a W past f64::MAX may be refused: that of some
                // input the library could have selected.
                let largest = (0..self.inputs.len())
                    .filter(|&s| weights[s] > f64::NEG_INFINITY)
                    .filter_map(|s| self.log_w(s))
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    largest >= f64::MAX.ln() - TOLERANCE,
                    "refused a W of e^{largest}"
                );
                return;
            }
            Ok(c) => c,
        };
        let Some(s) = c.selected else {
            assert_eq!(
                log_sum,
                f64::NEG_INFINITY,
                "no selection, but ln Σw = {log_sum}"
            );
            return;
        };
        assert!(
            weights[s] > f64::NEG_INFINITY,
            "selected input {s} of weight 0"
        );
        assert!(
            (c.log_weight_sum() - log_sum).abs() <= TOLERANCE,
            "ln Σw = {}, plain {log_sum}",
            c.log_weight_sum()
        );
        let p = (weights[s] - log_sum).exp();
        assert!(
            (c.sample_probability - p).abs() <= TOLERANCE * p + 1e-300,
            "p = {}, plain {p}",
            c.sample_probability
        );
        let w = c.reservoir.contribution_weight();
        let tiny = f64::from_bits(1);
        match self.log_w(s) {
            None => assert!(c.reservoir.is_empty(), "W = {w} where no domain covers y"),
            Some(plain) => {
                assert!(
                    plain < f64::MAX.ln() + TOLERANCE,
                    "W = {w} for a plain e^{plain}"
                );
                if w >= 2f64.powi(-1000) {
                    assert!(
                        (w.ln() - plain).abs() <= TOLERANCE,
                        "W = {w:e}, plain e^{plain}"
                    );
                } else {
                    let exact = plain.exp();
                    assert!(
                        (w - exact).abs() <= TOLERANCE * exact + tiny,
                        "W = {w:e}, plain {exact:e}"
                    );
                    assert_eq!(c.reservoir.is_empty(), w == 0.0);
                }
            }
        }
    }
}

/// Runs the checks on the input as given and again with its targets
/// [`tame`]d, where [`Plain`] always applies.
pub fn run(input: Input) {
    let tamed = Input {
        targets: input.targets.iter().map(|&b| tame(b)).collect(),
        ..input.clone()
    };
    check(input);
    check(tamed);
}

fn check(input: Input) {
    let weights = ReuseWeights::ALL[usize::from(input.weights % 4)];
    let target = |domain: usize, y: &u8| match input.targets.len() {
        0 => 1.0,
        n => f64::from_bits(input.targets[(7 * domain + usize::from(*y)) % n]),
    };
    let mut inputs = Vec::new();
    for &(bits, confidence, sample) in input.inputs.iter().take(24) {
        let w = f64::from_bits(bits);
        let own = target(inputs.len(), &sample);
        let plain = Finished::new(sample, w, own, confidence);
        match Finished::try_new(sample, w, own, confidence) {
            Ok(f) => assert_eq!(f, plain),
            Err(e) => {
                let expected = if valid(w) {
                    ReuseError::InvalidTarget
                } else {
                    ReuseError::InvalidContributionWeight
                };
                assert_eq!(e, expected, "{w} {own}");
                assert!(plain.is_empty() && plain.confidence() == confidence);
            }
        }
        inputs.push(plain);
    }
    let canonical = usize::from(input.canonical);
    let mut calls = 0u64;
    let counted = |d: usize, y: &u8| {
        calls += 1;
        target(d, y)
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(input.seed);
    let result = Reuse::new(weights)
        .with_cap(input.cap)
        .try_combine(&inputs, canonical, counted, &mut rng);
    let Some(own) = inputs.get(canonical) else {
        assert_eq!(result.unwrap_err(), ReuseError::NoCanonical);
        return;
    };
    if weights == ReuseWeights::Pairwise && own.confidence() == 0 {
        assert_eq!(result.unwrap_err(), ReuseError::CanonicalWithoutConfidence);
        return;
    }
    if well_scaled(&input.targets) {
        let plain = Plain {
            weights,
            inputs: &inputs,
            canonical,
            target: &target,
        };
        plain.check(&result);
    }
    if weights.streams() {
        incremental(&input, weights, &inputs, canonical, &target, &result);
    }
    let c = match result {
        // Only a true W beyond f64::MAX is refused.
        Err(e) => {
            assert_eq!(e, ReuseError::InvalidContributionWeight);
            return;
        }
        Ok(c) => c,
    };
    // The documented evaluation counts.
    let brings = |f: &Finished<u8>| !f.is_empty() && f.confidence() > 0;
    let s = inputs.iter().filter(|f| brings(f)).count() as u64;
    let k = (inputs.iter().enumerate())
        .filter(|&(j, f)| j == canonical || f.confidence() > 0)
        .count() as u64;
    let own_sample = u64::from(brings(own));
    let s_n = s - own_sample;
    let expected = match weights {
        ReuseWeights::Constant => s_n,
        ReuseWeights::Z => s_n + if c.selected.is_some() { k - 1 } else { 0 },
        ReuseWeights::Balance => s * (k - 1),
        _ => s_n + own_sample * (k - 1),
    };
    assert_eq!((c.evaluations, calls), (expected, expected), "{weights:?}");
    // Every invalid value is a target evaluated, but for one: a result
    // whose W is lost in `F` (selected, yet empty) counts it too.
    let lost = c.selected.is_some() && c.reservoir.is_empty();
    assert!(u64::from(c.invalid) <= c.evaluations + u64::from(lost));
    let total: u64 = inputs.iter().map(|f| u64::from(f.confidence())).sum();
    let confidence = total.min(u64::from(input.cap)).min(u64::from(u32::MAX));
    assert_eq!(u64::from(c.reservoir.confidence()), confidence);
    let w = c.reservoir.contribution_weight();
    assert!(valid(w), "W = {w}");
    assert!((0.0..=1.0).contains(&c.sample_probability));
    assert!(!c.log_weight_sum().is_nan());
    match c.selected {
        Some(i) => {
            let chosen = &inputs[i];
            assert!(brings(chosen), "selected input {i}: {chosen:?}");
            let g = target(canonical, chosen.sample().unwrap());
            assert!(valid(g) && g > 0.0, "selected a target of {g}");
            assert!(c.sample_probability > 0.0);
            if !c.reservoir.is_empty() {
                assert_eq!(c.reservoir.target().to_bits(), g.to_bits());
                assert_eq!(c.reservoir.sample(), chosen.sample());
            }
        }
        None => {
            assert!(c.reservoir.is_empty());
            assert_eq!(c.reservoir.target(), 0.0);
        }
    }
}

/// The incremental combiner over the same inputs, its neighbours added in
/// the reverse of the slice's order, with a stream of its own: the same
/// ln Σw (to [`TOLERANCE`]), confidence, evaluations and invalid values as
/// the slice form, the same error, and on the same selection the same W
/// and probability.
fn incremental(
    input: &Input,
    weights: ReuseWeights,
    inputs: &[Finished<u8>],
    canonical: usize,
    target: &dyn Fn(usize, &u8) -> f64,
    slice: &Result<Combined<u8>, ReuseError>,
) {
    let rest: u64 = (inputs.iter().enumerate())
        .filter(|&(j, _)| j != canonical)
        .map(|(_, f)| u64::from(f.confidence()))
        .sum();
    let mut combiner = Combiner::new(weights, inputs[canonical], rest)
        .unwrap()
        .with_cap(input.cap);
    let neighbours: Vec<usize> = (0..inputs.len())
        .rev()
        .filter(|&j| j != canonical)
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(input.seed ^ 0x1c);
    for &j in &neighbours {
        let here = |y: &u8| target(canonical, y);
        let there = |y: &u8| target(j, y);
        combiner.add(inputs[j], &Identity, here, there, &mut rng);
    }
    let ours = combiner.try_finish(&mut rng);
    let (c, d) = match (slice, ours) {
        (Ok(c), Ok(d)) => (c, d),
        // Which selection meets a W beyond f64::MAX is random.
        (Err(_), _) | (_, Err(_)) => return,
    };
    assert_eq!(c.reservoir.confidence(), d.reservoir.confidence());
    // The two forms draw different random numbers, so their selections
    // may differ; a W lost in F (selected, yet empty) counts in `invalid`
    // for the selection that meets it only.
    let lost = |e: &Combined<u8>| u32::from(e.selected.is_some() && e.reservoir.is_empty());
    assert_eq!(
        (c.evaluations, c.invalid - lost(c)),
        (d.evaluations, d.invalid - lost(&d))
    );
    let close = |a: f64, b: f64| a == b || (a - b).abs() <= TOLERANCE * a.abs().max(b.abs());
    // ln Σw is a log: a relative error ε of Σw is an absolute ε of its
    // log, so near ln Σw = 0 the bound is absolute, not relative.
    let close_log =
        |a: f64, b: f64| a == b || (a - b).abs() <= TOLERANCE * a.abs().max(b.abs()).max(1.0);
    assert!(
        close_log(c.log_weight_sum(), d.log_weight_sum()),
        "ln Σw {} and {}",
        c.log_weight_sum(),
        d.log_weight_sum()
    );
    let selected = d
        .selected
        .map(|n| if n == 0 { canonical } else { neighbours[n - 1] });
    assert_eq!(c.selected.is_some(), selected.is_some());
    if selected == c.selected {
        let (a, b) = (
            c.reservoir.contribution_weight(),
            d.reservoir.contribution_weight(),
        );
        assert!(close(a, b), "W {a} and {b}");
        assert!(close(c.sample_probability, d.sample_probability));
    }
}
