//! Reuse of finished reservoirs: the selection law and W of each MIS
//! weighting against its formula, written out here a second time, with the
//! canonical input first, in the middle and last, binding M-caps and
//! confidences over orders of magnitude; the incremental combiner against
//! the slice form (same law, same W); the unbiasedness of the three
//! unbiased weightings over domains whose targets differ in support (and
//! the constant weighting's bias, predicted exactly); the unbiasedness of
//! all four across a shift with Jacobian 2, and of the two that stream
//! across it through the combiner's `Shift`; a sample type without
//! `Default` on every path; and occluded inputs (visibility reuse): their
//! confidence kept in the weights, unbiased with visibility in the MIS
//! weights' targets, and the darkening without it, predicted exactly;
//! and why 1/Z has heavy tails (its estimate grows as 1/ε where a
//! neighbour's own target is ε), where balance and pairwise stay bounded.
//!
//! False alarms: 28 calls of [`goodness_of_fit`] and 8 of [`two_sample`]
//! (two tests each, p < [`ALPHA`] = 1e-6: 72 tests) and 16 z-bounds at
//! 4.5σ (two-sided 6.8e-6 each): about 1.8e-4 for the file.

mod common;

use common::{ALPHA, goodness_of_fit, probabilities, simpson, two_sample};
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::Reservoir;
use ris::reuse::{Combiner, Finished, Reuse, ReuseWeights, Shift};

/// The stand-in of an empty `u32` reservoir: no sample value.
const NONE: u32 = u32::MAX;

/// Eight sample values, five domains. Domain 0 is this one (canonical);
/// domain 1 cannot produce 0 and 1, domain 2 cannot produce 6 and 7,
/// domain 3 is positive only where domain 0 is zero or small, so that the
/// supports differ in every way the weightings must handle; domain 4,
/// flat, brings an empty input of positive confidence below.
const TARGETS: [[f64; 8]; 5] = [
    [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 0.0],
    [0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0],
    [4.0, 3.0, 2.0, 1.0, 1.0, 2.0, 0.0, 0.0],
    [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 9.0],
    [1.0; 8],
];

fn target(domain: usize, y: &u32) -> f64 {
    TARGETS[domain][*y as usize]
}

/// The integrand in domain 0: zero where its target is.
fn integrand(y: u32) -> f64 {
    target(0, &y) * (1.0 + f64::from(y % 3))
}

/// RIS in `domain` over `m` uniform candidates, finished.
fn fresh<R: Rng>(domain: usize, m: usize, rng: &mut R) -> Finished<u32> {
    let mut r = Reservoir::new();
    for _ in 0..m {
        let y = rng.random_range(0..8u32);
        r.push(y, target(domain, &y) * 8.0, rng);
    }
    let g = r.sample().map_or(0.0, |y| target(domain, y));
    Finished::from_reservoir(r, g, NONE)
}

/// The sample and W that each domain's input brings, each where its own
/// domain's target is positive (it travels with the sample); domain 3's
/// sample has target 0 here, and domain 4's input is empty.
const INPUTS: [(u32, f64); 5] = [(2, 0.7), (6, 1.3), (5, 0.2), (7, 0.9), (3, 0.0)];

/// Domain d's input, carrying its target at its sample.
fn input(d: usize, confidence: u32) -> Finished<u32> {
    let (y, w) = INPUTS[d];
    Finished::new(y, w, target(d, &y), confidence)
}

/// The normalised MIS weight `m_i(x)` of input i, from the formulas of
/// `ReuseWeights` written out a second time, given every input's
/// confidence `m` (uncapped) and target `p[j] = p̂_j(x)` at x, with
/// canonical input c and `M_Σ = Σ_j M_j`:
///
/// - constant: `M_i / M_Σ`;
/// - 1/Z: `M_i / Z(x)`, `Z(x) = Σ_{j: p̂_j(x) > 0} M_j`;
/// - balance: `M_i p̂_i / Σ_j M_j p̂_j`;
/// - pairwise, a neighbour: `(M_i/M_Σ) (M_Σ − M_c) p̂_i / ((M_Σ − M_c) p̂_i + M_c p̂_c)`;
/// - pairwise, the canonical:
///   `M_c/M_Σ + Σ_{n≠c} (M_n/M_Σ) M_c p̂_c / (M_c p̂_c + (M_Σ − M_c) p̂_n)`;
///
/// each 0 where its denominator is.
fn mis(weights: ReuseWeights, m: &[f64], c: usize, i: usize, p: &[f64]) -> f64 {
    let total: f64 = m.iter().sum();
    let rest = total - m[c];
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    match weights {
        ReuseWeights::Constant => m[i] / total,
        ReuseWeights::Z => {
            let z: f64 = (0..m.len()).filter(|&j| p[j] > 0.0).map(|j| m[j]).sum();
            ratio(m[i], z)
        }
        ReuseWeights::Balance => {
            let den: f64 = (0..m.len()).map(|j| m[j] * p[j]).sum();
            ratio(m[i] * p[i], den)
        }
        ReuseWeights::Pairwise if i == c => {
            m[c] / total
                + (0..m.len())
                    .filter(|&n| n != c)
                    .map(|n| m[n] / total * ratio(m[c] * p[c], m[c] * p[c] + rest * p[n]))
                    .sum::<f64>()
        }
        ReuseWeights::Pairwise => m[i] / total * ratio(rest * p[i], rest * p[i] + m[c] * p[c]),
        _ => unreachable!("a new weighting needs its formula here"),
    }
}

/// The factor of input i's resampling weight `w_i = factor · p̂(y_i) · W_i`:
/// `M_i` for constant and 1/Z, whose normalisation comes with W (by M_Σ
/// and by Z(y) at the selected y), and `m_i(y_i)` for the others.
fn resampling_factor(weights: ReuseWeights, m: &[f64], c: usize, i: usize, p: &[f64]) -> f64 {
    match weights {
        ReuseWeights::Constant | ReuseWeights::Z => m[i],
        _ => mis(weights, m, c, i, p),
    }
}

/// Where the inputs of one selection-law test stand: the domain at each
/// input position (the canonical input is where domain 0 is), each
/// domain's confidence, and the M-cap of the combination.
struct Arrangement {
    order: [usize; 5],
    confidence: [u32; 5],
    cap: u32,
}

/// The canonical input first with no cap; in the middle with a binding cap
/// (15 < ΣM = 22); last with cap 1; and second, with confidences from 1 to
/// 10⁵ (ΣM = 101 014) and cap 5000.
const ARRANGEMENTS: [Arrangement; 4] = [
    Arrangement {
        order: [0, 1, 2, 3, 4],
        confidence: [4, 2, 8, 3, 5],
        cap: u32::MAX,
    },
    Arrangement {
        order: [1, 3, 0, 4, 2],
        confidence: [4, 2, 8, 3, 5],
        cap: 15,
    },
    Arrangement {
        order: [2, 4, 1, 3, 0],
        confidence: [4, 2, 8, 3, 5],
        cap: 1,
    },
    Arrangement {
        order: [3, 0, 1, 2, 4],
        confidence: [1000, 1, 100_000, 10, 3],
        cap: 5000,
    },
];

impl Arrangement {
    /// The canonical input's position and the inputs, in this order.
    fn inputs(&self) -> (usize, Vec<Finished<u32>>) {
        let canonical = self.order.iter().position(|&d| d == 0).unwrap();
        let inputs = (self.order.iter())
            .map(|&d| input(d, self.confidence[d]))
            .collect();
        (canonical, inputs)
    }

    /// The target of the domain at input position j.
    fn target(&self, j: usize, y: &u32) -> f64 {
        target(self.order[j], y)
    }

    /// Every input position's domain target at y.
    fn targets_at(&self, y: u32) -> Vec<f64> {
        (0..5).map(|j| self.target(j, &y)).collect()
    }
}

/// Each input's resampling weight `w_i = factor_i · p̂(y_i) · W_i` by the
/// formulas above, `p[j]` giving input j's domain target at a sample.
fn resampling_weights(
    weights: ReuseWeights,
    inputs: &[Finished<u32>],
    canonical: usize,
    p: impl Fn(u32) -> Vec<f64>,
) -> Vec<f64> {
    let m: Vec<f64> = inputs.iter().map(|i| f64::from(i.confidence())).collect();
    (inputs.iter().enumerate())
        .map(|(i, input)| match input.sample() {
            Some(&y) => {
                resampling_factor(weights, &m, canonical, i, &p(y))
                    * target(0, &y)
                    * input.contribution_weight()
            }
            None => 0.0,
        })
        .collect()
}

/// For every arrangement of [`ARRANGEMENTS`] (the canonical input first,
/// in the middle and last; binding M-caps; confidences over five orders of
/// magnitude), each weighting selects input i with probability `w_i / Σw`,
/// `w_i = factor_i · p̂(y_i) · W_i` by the formulas above with the
/// uncapped confidences, and returns `W = Σw / (D · p̂(y))` with
/// D = M_Σ (constant, uncapped), Z(y) (1/Z) or 1, to a relative 1e-12, the
/// selected sample's probability to 1e-12, `p̂(y)` of the canonical domain,
/// and the confidence `min(M_Σ, cap)`. Law by [`goodness_of_fit`] at
/// 20 000 trials: 16 calls.
#[test]
fn each_weighting_selects_by_its_formula() {
    let trials = 20_000;
    for (a, arrangement) in ARRANGEMENTS.iter().enumerate() {
        let (canonical, inputs) = arrangement.inputs();
        let position_target = |j: usize, y: &u32| arrangement.target(j, y);
        let at = |y: u32| arrangement.targets_at(y);
        let m: Vec<f64> = inputs.iter().map(|i| f64::from(i.confidence())).collect();
        let total: f64 = m.iter().sum();
        let confidence = (total as u32).min(arrangement.cap);
        for (s, weights) in ReuseWeights::ALL.into_iter().enumerate() {
            let w = resampling_weights(weights, &inputs, canonical, at);
            let sum: f64 = w.iter().sum();
            let mut reuse = Reuse::new(weights).with_cap(arrangement.cap);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64((10 * a + s) as u64);
            let mut counts = vec![0u64; inputs.len()];
            for _ in 0..trials {
                let c = reuse.combine(&inputs, canonical, position_target, &mut rng);
                let i = c.selected.unwrap();
                counts[i] += 1;
                let y = *inputs[i].sample().unwrap();
                let divisor = match weights {
                    ReuseWeights::Constant => total,
                    ReuseWeights::Z => (0..5)
                        .filter(|&j| position_target(j, &y) > 0.0)
                        .map(|j| m[j])
                        .sum::<f64>(),
                    _ => 1.0,
                };
                let expected = sum / (divisor * target(0, &y));
                let got = c.reservoir.contribution_weight();
                let at_case = format!("{weights:?}, arrangement {a}");
                assert!(
                    (got / expected - 1.0).abs() < 1e-12,
                    "{at_case}: W = {got} vs {expected}"
                );
                assert!((c.sample_probability / (w[i] / sum) - 1.0).abs() < 1e-12);
                assert_eq!(c.reservoir.target(), target(0, &y), "{at_case}");
                assert_eq!(c.reservoir.confidence(), confidence, "{at_case}");
            }
            let p = goodness_of_fit(&counts, &probabilities(&w));
            assert!(
                p > ALPHA,
                "{weights:?}, arrangement {a}: {counts:?} against {w:?}, p = {p}"
            );
        }
    }
}

/// The mean of `values` and its standard error.
fn mean_and_error(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut n, mut sum, mut squares) = (0.0, 0.0, 0.0);
    for f in values {
        n += 1.0;
        sum += f;
        squares += f * f;
    }
    let mean = sum / n;
    (mean, ((squares / n - mean * mean) / (n - 1.0)).sqrt())
}

/// `E[f(Y) · W]` over independent runs, each four fresh RIS reservoirs
/// (M = 4, 2, 8, 3; one temporal-like input capped from 8 to 3) combined
/// into domain 0, equals `Σ_y f(y)` for the z, balance and pairwise
/// weightings, within 4.5 standard errors (false alarm 6.8e-6 per
/// bound). The constant weighting's mean instead equals the predicted
/// `Σ_y f(y) · Σ_{i: p̂_i(y) > 0} M_i / ΣM` within 4.5σ, and its bias is
/// at least 9σ, so that a 4.5σ test sees it with probability above
/// 1 − Φ(−4.5) ≈ 0.999997: the test's power against the bias it claims.
#[test]
fn unbiased_weightings_converge_to_the_integral() {
    let truth: f64 = (0..8).map(integrand).sum();
    let confidences = [4usize, 2, 8, 8];
    let runs = 60_000;
    for (seed, weights) in ReuseWeights::ALL.into_iter().enumerate() {
        let mut reuse = Reuse::new(weights);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(100 + seed as u64);
        let (mean, se) = mean_and_error((0..runs).map(|_| {
            let mut inputs: Vec<Finished<u32>> =
                (0..4).map(|d| fresh(d, confidences[d], &mut rng)).collect();
            inputs[3] = inputs[3].capped(3);
            let c = reuse.combine(&inputs, 0, target, &mut rng);
            c.reservoir
                .sample()
                .map_or(0.0, |&y| integrand(y) * c.reservoir.contribution_weight())
        }));
        let expected = if weights.is_unbiased() {
            truth
        } else {
            let m = [4.0, 2.0, 8.0, 3.0];
            let total: f64 = m.iter().sum();
            (0..8u32)
                .map(|y| {
                    let covered: f64 = (0..4).filter(|&j| target(j, &y) > 0.0).map(|j| m[j]).sum();
                    integrand(y) * covered / total
                })
                .sum()
        };
        let z = (mean - expected) / se;
        assert!(
            z.abs() <= 4.5,
            "{weights:?}: {mean} ± {se} against {expected}, z = {z}"
        );
        if !weights.is_unbiased() {
            let bias = (truth - expected) / se;
            assert!(bias >= 9.0, "the constant weighting's bias is {bias}σ only");
        }
    }
}

/// The canonical domain C of the shift test, on [0, 2]: target `1 + x`.
fn on_c(x: f64) -> f64 {
    if (0.0..=2.0).contains(&x) {
        1.0 + x
    } else {
        0.0
    }
}

/// The neighbour domain A of the shift test, on [0, 1]: target `2 − y`.
fn on_a(y: f64) -> f64 {
    if (0.0..=1.0).contains(&y) {
        2.0 - y
    } else {
        0.0
    }
}

/// A's target carried into C by the shift `T(y) = 2y`, with the Jacobian
/// of the way back folded in: `p̂_A(x/2) · |∂T⁻¹/∂x| = p̂_A(x/2) / 2`.
fn carried(x: f64) -> f64 {
    on_a(x / 2.0) / 2.0
}

/// RIS over `m` candidates uniform on [0, width] (density 1/width) with
/// target `target`, finished.
fn fresh_on<R: Rng>(m: usize, width: f64, target: fn(f64) -> f64, rng: &mut R) -> Finished<f64> {
    let mut r = Reservoir::new();
    for _ in 0..m {
        let x = width * rng.random::<f64>();
        r.push(x, target(x) * width, rng);
    }
    let g = r.sample().map_or(0.0, |&x| target(x));
    Finished::from_reservoir(r, g, f64::NAN)
}

/// The shift of the Jacobian test: A's [0, 1] stretched onto C's [0, 2],
/// `T(y) = 2y`, `|∂T/∂y| = 2`, and back, `|∂T⁻¹/∂x| = 1/2`.
struct Stretch;

impl Shift<f64> for Stretch {
    fn shift(&self, y: &f64) -> Option<(f64, f64)> {
        Some((2.0 * y, 2.0))
    }
    fn inverse(&self, x: &f64) -> Option<(f64, f64)> {
        Some((x / 2.0, 0.5))
    }
}

/// The mean of `f(Y) · W` if the Jacobian of [`Stretch`] divided where it
/// should multiply (W/2 for 2W, A's contributions a quarter of their due):
/// `Σ_i s_i ∫₀² m_i(x) f(x) dx` with `s_A = 1/4`, `s_C = 1` and the `m_i`
/// of [`mis`] (for constant and 1/Z `E[f W] = Σ_i E[M_i W_i f(y_i) /
/// D(y_i)]` too), by Simpson's rule.
fn dividing_jacobian_mean(weights: ReuseWeights, f: fn(f64) -> f64) -> f64 {
    let m = [8.0, 4.0];
    let integrand = |x| {
        let p = [carried(x), on_c(x)];
        f(x) * (mis(weights, &m, 1, 0, &p) / 4.0 + mis(weights, &m, 1, 1, &p))
    };
    simpson(integrand, 0.0, 2.0, 2000)
}

/// f of the Jacobian tests: x².
fn square(x: f64) -> f64 {
    x * x
}

/// A shift with Jacobian 2: a reservoir of A (M = 8, on [0, 1]) moved into
/// C by `y ↦ 2y` with [`Finished::shifted`] (`|∂T/∂y| = 2`, so W doubles:
/// the shifted sample's density is halved), then combined with C's own
/// (M = 4, canonical, last). `E[f(Y) · W]` with `f(x) = x²` equals
/// `∫₀² x² dx = 8/3` for each of the four weightings (A's shifted support
/// is C's, so the constant weighting is unbiased here too), within 4.5
/// standard errors over 40 000 runs (false alarm 6.8e-6 per bound).
///
/// Power against a Jacobian that divides where it should multiply: the
/// test asserts that [`dividing_jacobian_mean`] lies at least 9σ from
/// 8/3, so that a 4.5σ bound rejects it with probability above
/// `Φ(4.5) ≈ 0.999997`.
#[test]
fn a_shift_with_jacobian_two_is_unbiased() {
    let f = square;
    let target = |j: usize, x: &f64| if j == 1 { on_c(*x) } else { carried(*x) };
    let runs = 40_000;
    for (s, weights) in ReuseWeights::ALL.into_iter().enumerate() {
        let mut reuse = Reuse::new(weights);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(200 + s as u64);
        let (mean, se) = mean_and_error((0..runs).map(|_| {
            let a = fresh_on(8, 1.0, on_a, &mut rng).shifted(&Stretch);
            let c = fresh_on(4, 2.0, on_c, &mut rng);
            let out = reuse.combine(&[a, c], 1, target, &mut rng);
            out.reservoir
                .sample()
                .map_or(0.0, |&x| f(x) * out.reservoir.contribution_weight())
        }));
        check_jacobian_two(weights, mean, se);
    }
}

/// Asserts that `mean ± se` of `f(Y) · W` with `f(x) = x²` is within 4.5σ
/// of `∫₀² x² dx = 8/3`, and that [`dividing_jacobian_mean`] lies at least
/// 9σ from it.
fn check_jacobian_two(weights: ReuseWeights, mean: f64, se: f64) {
    let truth = 8.0 / 3.0;
    let z = (mean - truth) / se;
    assert!(
        z.abs() <= 4.5,
        "{weights:?}: {mean} ± {se} against {truth}, z = {z}"
    );
    let power = (dividing_jacobian_mean(weights, square) - truth).abs() / se;
    assert!(
        power >= 9.0,
        "{weights:?}: a dividing Jacobian is {power}σ off only"
    );
}

/// The Jacobian-2 shift of [`a_shift_with_jacobian_two_is_unbiased`]
/// through the [`Shift`] trait of the incremental combiner: A's reservoir
/// (M = 8, in its own domain) is added to C's (M = 4, canonical) with
/// [`Stretch`], `here` = p̂_C and `there` = p̂_A, for the two weightings
/// that stream, constant and pairwise. `E[f(Y) · W] = 8/3` within 4.5
/// standard errors over 40 000 runs (false alarm 6.8e-6 per bound), with
/// the same power bound against a dividing Jacobian (at least 9σ off).
#[test]
fn the_combiner_shifts_with_jacobian_two_without_bias() {
    let runs = 40_000;
    for (s, weights) in [ReuseWeights::Constant, ReuseWeights::Pairwise]
        .into_iter()
        .enumerate()
    {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(300 + s as u64);
        let (mean, se) = mean_and_error((0..runs).map(|_| {
            let a = fresh_on(8, 1.0, on_a, &mut rng);
            let c = fresh_on(4, 2.0, on_c, &mut rng);
            let mut combiner = Combiner::new(weights, c, 8).unwrap();
            let (here, there) = (|x: &f64| on_c(*x), |y: &f64| on_a(*y));
            combiner.add(a, &Stretch, here, there, &mut rng);
            let out = combiner.finish(&mut rng);
            out.reservoir
                .sample()
                .map_or(0.0, |&x| square(x) * out.reservoir.contribution_weight())
        }));
        check_jacobian_two(weights, mean, se);
    }
}

/// The incremental combiner, its neighbours added in the reverse of the
/// slice's order and its selections decided by the caller's uniforms
/// ([`Combiner::add_with_uniform`], one per call, from a stream of their
/// own), against the slice form [`Reuse::combine`] for every arrangement
/// of [`ARRANGEMENTS`] under constant and pairwise weights: each selects
/// input i with the probability of the formulas (`goodness_of_fit` of the
/// combiner's counts), the two forms' counts come from one law
/// (`two_sample`), and whenever both select the same input their W agree
/// to a relative 1e-12, as do their probabilities. 20 000 trials each:
/// 8 calls of each test, 32 tests in the file's count.
#[test]
fn the_incremental_combiner_has_the_slice_forms_law_and_w() {
    let trials = 20_000;
    for (a, arrangement) in ARRANGEMENTS.iter().enumerate() {
        let (canonical, inputs) = arrangement.inputs();
        let position_target = |j: usize, y: &u32| arrangement.target(j, y);
        let at = |y: u32| arrangement.targets_at(y);
        // The neighbours in reverse order, as the combiner takes them.
        let neighbours: Vec<usize> = (0..5).rev().filter(|&j| j != canonical).collect();
        let rest: u64 = neighbours
            .iter()
            .map(|&j| u64::from(inputs[j].confidence()))
            .sum();
        for (s, weights) in [ReuseWeights::Constant, ReuseWeights::Pairwise]
            .into_iter()
            .enumerate()
        {
            let w = resampling_weights(weights, &inputs, canonical, at);
            let mut reuse = Reuse::new(weights).with_cap(arrangement.cap);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64((40 + 10 * a + s) as u64);
            let mut uniforms = Xoshiro256PlusPlus::seed_from_u64((80 + 10 * a + s) as u64);
            let (mut slice, mut incremental) = (vec![0u64; 5], vec![0u64; 5]);
            let mut w_of: [Option<(f64, f64)>; 5] = [None; 5];
            for _ in 0..trials {
                let c = reuse.combine(&inputs, canonical, position_target, &mut rng);
                let i = c.selected.unwrap();
                slice[i] += 1;
                w_of[i] = Some((c.reservoir.contribution_weight(), c.sample_probability));
                let start = Combiner::new(weights, inputs[canonical], rest).unwrap();
                let mut combiner = start.with_cap(arrangement.cap);
                for &j in &neighbours {
                    let here = |y: &u32| position_target(canonical, y);
                    let there = |y: &u32| position_target(j, y);
                    let u = uniforms.random::<f64>();
                    let identity = ris::reuse::Identity;
                    combiner.add_with_uniform(inputs[j], &identity, here, there, u);
                }
                let d = combiner.finish_with_uniform(uniforms.random::<f64>());
                // 0 is the canonical, n the n-th neighbour added.
                let n = d.selected.unwrap();
                let j = if n == 0 { canonical } else { neighbours[n - 1] };
                incremental[j] += 1;
                assert_eq!(d.reservoir.sample(), inputs[j].sample());
                assert_eq!(d.reservoir.confidence(), c.reservoir.confidence());
                if let Some((w, p)) = w_of[j] {
                    let got = d.reservoir.contribution_weight();
                    assert!(
                        (got / w - 1.0).abs() < 1e-12,
                        "{weights:?} {a}: {got} vs {w}"
                    );
                    assert!((d.sample_probability / p - 1.0).abs() < 1e-12);
                }
            }
            let p = probabilities(&w);
            let fit = goodness_of_fit(&incremental, &p);
            assert!(
                fit > ALPHA,
                "{weights:?}, arrangement {a}: {incremental:?} against {w:?}"
            );
            let same = two_sample(&slice, &incremental, &p);
            assert!(
                same > ALPHA,
                "{weights:?}, arrangement {a}: {slice:?} and {incremental:?}"
            );
        }
    }
}

/// A point on a line: a sample type with no `Default` (nor `Copy`).
#[derive(Debug, Clone, PartialEq)]
struct Point {
    x: f64,
}

/// Shifts a point by one, Jacobian 1.
struct Step;

impl Shift<Point> for Step {
    fn shift(&self, y: &Point) -> Option<(Point, f64)> {
        Some((Point { x: y.x + 1.0 }, 1.0))
    }
    fn inverse(&self, x: &Point) -> Option<(Point, f64)> {
        Some((Point { x: x.x - 1.0 }, 1.0))
    }
}

/// A sample type without `Default` goes through every path: a fresh
/// reservoir finished with a stand-in (and an empty one, which keeps its
/// confidence), `map`, `shifted`, the combiner (constant and pairwise,
/// with an empty canonical too: the result keeps the canonical's
/// stand-in) and the slice form under every weighting; the stand-in is
/// never returned as a sample.
#[test]
fn a_sample_type_without_default_goes_through_every_path() {
    let stand_in = Point { x: f64::NAN };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut r = Reservoir::new();
    for x in [0.5, 1.5] {
        r.push(x, x, &mut rng);
    }
    let y = *r.sample().unwrap();
    let fresh = Finished::from_reservoir(r, y, 0.0).map(|x| Point { x });
    assert_eq!(fresh.sample(), Some(&Point { x: y }));
    let empty = Finished::from_reservoir(Reservoir::<f64>::new(), 1.0, f64::NAN);
    let empty = empty.map(|x| Point { x });
    assert_eq!((empty.sample(), empty.confidence()), (None, 0));
    let moved = fresh.clone().shifted(&Step);
    assert_eq!(moved.sample(), Some(&Point { x: y + 1.0 }));
    let target = |p: &Point| if p.x.is_nan() { f64::NAN } else { 1.0 };
    for canonical in [fresh.clone(), Finished::empty(stand_in.clone(), 3)] {
        for weights in [ReuseWeights::Constant, ReuseWeights::Pairwise] {
            let confidence = u64::from(fresh.confidence());
            let Some(mut c) = Combiner::new(weights, canonical.clone(), confidence) else {
                unreachable!("constant and pairwise stream");
            };
            c.add(fresh.clone(), &Step, target, target, &mut rng);
            let Ok(out) = c.try_finish(&mut rng) else {
                assert_eq!(weights, ReuseWeights::Pairwise);
                continue;
            };
            let sample = out.reservoir.sample().unwrap();
            assert!(!sample.x.is_nan(), "{weights:?}: the stand-in came out");
            assert_eq!(out.invalid, 0);
        }
        let inputs = [canonical.clone(), moved.clone(), empty.clone()];
        for weights in ReuseWeights::ALL {
            let mut reuse = Reuse::new(weights);
            let out = reuse.combine(&inputs, 0, |_, p: &Point| target(p), &mut rng);
            let x = out.reservoir.sample().unwrap().x;
            assert!(x == y + 1.0 || (x == y && !canonical.is_empty()), "{x}");
        }
    }
    let nothing = [Finished::empty(stand_in, 2), empty];
    let out = Reuse::new(ReuseWeights::Z).combine(&nothing, 0, |_, p: &Point| target(p), &mut rng);
    assert_eq!(
        (out.reservoir.sample(), out.reservoir.confidence()),
        (None, 2)
    );
}

/// Where each of the first four domains sees its samples (a shadow test):
/// domain 0, this one, cannot see 4, so its integrand is 0 there; domain 1
/// cannot see 2, 3 and 4; domain 2 cannot see 1 and 5; domain 3 cannot see
/// 6. So a neighbour misses values that this domain sees and needs.
const VISIBLE: [[bool; 8]; 4] = [
    [true, true, true, true, false, true, true, true],
    [true, true, false, false, false, true, true, true],
    [true, false, true, true, true, false, true, true],
    [true, true, true, true, true, true, false, true],
];

/// Domain d's visibility of y, as a factor.
fn seen(domain: usize, y: &u32) -> f64 {
    f64::from(u8::from(VISIBLE[domain][*y as usize]))
}

/// A combination with an occluded input ([`Finished::with_visibility`]):
/// this domain's input (M = 4), domain 1's occluded (M = 2) and domain 2's
/// (M = 8). Each weighting selects input i with probability `w_i / Σw` by
/// the formulas above, where the occluded input brings `w = 0` but its
/// confidence still counts in every `m_i`, and returns W with the divisor
/// D of [`each_weighting_selects_by_its_formula`] over all three
/// confidences (M_Σ = 14; Z(y) counting domain 1 where its target is
/// positive), of confidence 14. Law by [`goodness_of_fit`] at 20 000
/// trials: 4 calls. A `with_visibility` that dropped M as well changes
/// the pairwise and balance laws and every W.
#[test]
fn an_occluded_input_keeps_its_confidence_in_the_weights() {
    let occluded = input(1, 2).with_visibility(false);
    assert_eq!((occluded.sample(), occluded.confidence()), (None, 2));
    assert_eq!(input(1, 2).with_visibility(true), input(1, 2));
    let inputs = [input(0, 4), occluded, input(2, 8)];
    let at = |y: u32| (0..3).map(|j| target(j, &y)).collect::<Vec<_>>();
    for (s, weights) in ReuseWeights::ALL.into_iter().enumerate() {
        let w = resampling_weights(weights, &inputs, 0, at);
        let sum: f64 = w.iter().sum();
        let mut reuse = Reuse::new(weights);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(300 + s as u64);
        let mut counts = vec![0u64; 3];
        for _ in 0..20_000 {
            let c = reuse.combine(&inputs, 0, target, &mut rng);
            let i = c.selected.unwrap();
            counts[i] += 1;
            let y = *inputs[i].sample().unwrap();
            let divisor = match weights {
                ReuseWeights::Constant => 14.0,
                ReuseWeights::Z => [4.0, 2.0, 8.0]
                    .iter()
                    .zip(at(y))
                    .filter(|&(_, p)| p > 0.0)
                    .map(|(m, _)| m)
                    .sum(),
                _ => 1.0,
            };
            let expected = sum / (divisor * target(0, &y));
            let got = c.reservoir.contribution_weight();
            assert!(
                (got / expected - 1.0).abs() < 1e-12,
                "{weights:?}: W = {got} vs {expected}"
            );
            assert_eq!(c.reservoir.confidence(), 14, "{weights:?}");
        }
        let p = goodness_of_fit(&counts, &probabilities(&w));
        assert!(p > ALPHA, "{weights:?}: {counts:?} against {w:?}, p = {p}");
    }
}

/// Visibility reuse, geometry-free: each run makes four fresh RIS
/// reservoirs (M = 4, 2, 8, 3 as in
/// [`unbiased_weightings_converge_to_the_integral`]), drops each one's
/// sample where its own domain does not see it ([`VISIBLE`],
/// [`Finished::with_visibility`]), and combines them into domain 0, whose
/// integrand is `f(y) · V_0(y)`.
///
/// - With each neighbour's visibility in the MIS weights' targets,
///   `target(j, y) · V_j(y)`, the z, balance and pairwise weightings are
///   unbiased: `E[f V_0 · W] = Σ_y f(y) V_0(y)` within 4.5 standard errors
///   (false alarm 6.8e-6 per bound).
/// - With the unshadowed targets in the weights, the mean equals the
///   predicted `Σ_y f(y) V_0(y) (1 − Σ_{i: p̂_i(y) > 0, V_i(y) = 0} m_i(y))`
///   within 4.5σ (the `m_i` of [`mis`], with the capped confidences), and
///   lies at least 9σ below the truth, so that the first check rejects the
///   unshadowed weights with probability above Φ(4.5) ≈ 0.999997.
///
/// 60 000 runs per case; 6 z-bounds.
#[test]
fn visibility_in_the_weights_keeps_reuse_unbiased() {
    let f = |y: u32| integrand(y) * seen(0, &y);
    let truth: f64 = (0..8).map(f).sum();
    let m = [4.0, 2.0, 8.0, 3.0];
    let confidences = [4usize, 2, 8, 8];
    let runs = 60_000;
    for (s, weights) in [
        ReuseWeights::Z,
        ReuseWeights::Balance,
        ReuseWeights::Pairwise,
    ]
    .into_iter()
    .enumerate()
    {
        let predicted: f64 = (0..8u32)
            .map(|y| {
                let p: Vec<f64> = (0..4).map(|j| target(j, &y)).collect();
                let lost: f64 = (0..4)
                    .filter(|&i| p[i] > 0.0 && seen(i, &y) == 0.0)
                    .map(|i| mis(weights, &m, 0, i, &p))
                    .sum();
                f(y) * (1.0 - lost)
            })
            .sum();
        let bias = (truth - predicted) / truth;
        for shadowed in [true, false] {
            let weighed = |j: usize, y: &u32| match shadowed {
                true => target(j, y) * seen(j, y),
                false => target(j, y),
            };
            let mut reuse = Reuse::new(weights);
            let seed = 400 + 2 * s as u64 + u64::from(shadowed);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let (mean, se) = mean_and_error((0..runs).map(|_| {
                let inputs: Vec<Finished<u32>> = (0..4)
                    .map(|d| {
                        let r = fresh(d, confidences[d], &mut rng);
                        let r = if d == 3 { r.capped(3) } else { r };
                        let visible = r.sample().is_some_and(|y| VISIBLE[d][*y as usize]);
                        r.with_visibility(visible)
                    })
                    .collect();
                let c = reuse.combine(&inputs, 0, weighed, &mut rng);
                c.reservoir
                    .sample()
                    .map_or(0.0, |&y| f(y) * c.reservoir.contribution_weight())
            }));
            let expected = if shadowed { truth } else { predicted };
            let z = (mean - expected) / se;
            assert!(
                z.abs() <= 4.5,
                "{weights:?}, visibility in the weights {shadowed}: {mean} ± {se} against {expected}, z = {z}"
            );
            let power = (truth - predicted) / se;
            assert!(
                power >= 9.0,
                "{weights:?}: the unshadowed weights' bias ({bias:.3} of the truth) is {power}σ only"
            );
        }
    }
}

/// Why 1/Z (and the constant weighting) has heavy tails where the
/// balance and pairwise weightings have none: a neighbour's sample at
/// which its own target is ε (so its W is about 1/ε) while this domain's
/// is 1. The canonical input (y = 0, W = 1, p̂ = 1, M = 1) and the
/// neighbour (y = 1, W = 1/ε, its p̂ = ε, M = 1), with both domains'
/// targets 1 at the other's sample. 1/Z resamples by `M_i p̂(y_i) W_i`,
/// so `Σw = 1 + 1/ε` and, whichever sample is selected,
/// `p̂(y) · W = Σw / Z = (1 + 1/ε) / 2`: the estimate grows as 1/ε, and
/// so does the constant weighting's (`Σw / M_Σ`, the same here). Balance
/// and pairwise weigh the neighbour's sample by `m_n ∝ p̂_n(y) = ε`,
/// which cancels its W: `p̂(y) · W = Σw ≤ 3/2` (balance:
/// `ε/(1 + ε) · 1/ε + 1/2`; pairwise: `½ · ε/(ε + 1) · 1/ε + ¾`). Every
/// selection is checked, over ε from 10⁻² to 10⁻¹²; deterministic.
#[test]
fn one_over_z_is_not_defensive() {
    let here = [1.0, 1.0];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(500);
    for epsilon in [1e-2f64, 1e-4, 1e-8, 1e-12] {
        let inputs = [
            Finished::new(0u32, 1.0, 1.0, 1),
            Finished::new(1u32, 1.0 / epsilon, epsilon, 1),
        ];
        let target = |_: usize, y: &u32| here[*y as usize];
        for weights in ReuseWeights::ALL {
            let mut reuse = Reuse::new(weights);
            for _ in 0..20 {
                let c = reuse.combine(&inputs, 0, target, &mut rng);
                let estimate = c.reservoir.target() * c.reservoir.contribution_weight();
                let expected = match weights {
                    ReuseWeights::Z | ReuseWeights::Constant => (1.0 + 1.0 / epsilon) / 2.0,
                    ReuseWeights::Balance => 1.0 / (1.0 + epsilon) + 0.5,
                    _ => 0.5 / (epsilon + 1.0) + 0.75,
                };
                assert!(
                    (estimate / expected - 1.0).abs() < 1e-12,
                    "{weights:?}, ε = {epsilon}: p̂(y) W = {estimate}, not {expected}"
                );
            }
        }
    }
}
