//! Shared helpers of the statistical tests: chi-square tests with cell
//! pooling, weight-vector strategies, and a scripted random source.

#![allow(dead_code)]

use core::convert::Infallible;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rand::TryRng;

/// The false-alarm rate of one chi-square test. Each test file states the
/// number of tests it runs, so that the Bonferroni bound on a false alarm
/// anywhere is that number times this.
pub const ALPHA: f64 = 1e-6;

/// Proptest settings: a fixed seed, so every run tests the same cases.
pub fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5249_5321),
        ..Config::default()
    }
}

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, nine terms; relative error about
/// 1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const COEFFICIENTS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1 − x) = π / sin(πx).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let mut sum = COEFFICIENTS[0];
    for (i, &c) in COEFFICIENTS.iter().enumerate().skip(1) {
        sum += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// The regularised upper incomplete gamma function `Q(a, x)`: a series for
/// `x < a + 1`, Lentz's continued fraction otherwise (Numerical Recipes
/// §6.2).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let log_prefactor = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-17 {
                break;
            }
        }
        1.0 - sum * log_prefactor.exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        log_prefactor.exp() * h
    }
}

/// `P(χ²_df ≥ statistic)`.
pub fn chi_square_p_value(statistic: f64, df: usize) -> f64 {
    gamma_q(df as f64 / 2.0, statistic / 2.0)
}

/// Cells of a chi-square test: indices grouped so that each group's
/// expected count is at least 5. Cells with expected count below 5 are
/// pooled into one; a pool still below 5 joins the smallest full cell.
/// Cells of expected count 0 are left out (they must be observed 0, which
/// [`rare`] checks).
pub fn pool(expected: &[f64]) -> Vec<Vec<usize>> {
    let mut cells: Vec<Vec<usize>> = Vec::new();
    let mut small = Vec::new();
    let mut small_sum = 0.0;
    for (i, &e) in expected.iter().enumerate() {
        assert!(!e.is_nan(), "expected count {i} is NaN");
        if e >= 5.0 {
            cells.push(vec![i]);
        } else if e > 0.0 {
            small.push(i);
            small_sum += e;
        }
    }
    if !small.is_empty() {
        if small_sum >= 5.0 || cells.is_empty() {
            cells.push(small);
        } else {
            let smallest = (0..cells.len())
                .min_by(|&a, &b| expected[cells[a][0]].total_cmp(&expected[cells[b][0]]))
                .expect("cells is not empty");
            cells[smallest].extend(small);
        }
    }
    cells
}

/// The cells of a test with `trials` trials under `probabilities`, pooled
/// by their expected counts, with each cell's expected count; `None` when
/// fewer than two cells remain (nothing for a chi-square to test: [`rare`]
/// still tests the small cells).
fn cells_for(trials: u64, probabilities: &[f64]) -> Option<(Vec<Vec<usize>>, Vec<f64>)> {
    let expected: Vec<f64> = probabilities.iter().map(|p| p * trials as f64).collect();
    let cells = pool(&expected);
    if cells.len() < 2 {
        return None;
    }
    let totals = cells
        .iter()
        .map(|cell| cell.iter().map(|&i| expected[i]).sum())
        .collect();
    Some((cells, totals))
}

/// `counts` summed over each cell.
fn pooled(cells: &[Vec<usize>], counts: &[u64]) -> Vec<u64> {
    cells
        .iter()
        .map(|cell| cell.iter().map(|&i| counts[i]).sum())
        .collect()
}

/// `P(X ≥ k)` for `X ~ Binomial(n, q)`, summed term by term in logarithms
/// from `k` up (every term is a relative error of about 1e-12 at n = 10⁵,
/// from `ln Γ`); 1 for k = 0, and 0 for q = 0 and k > 0.
pub fn binomial_upper_tail(n: u64, q: f64, k: u64) -> f64 {
    assert!((0.0..=1.0).contains(&q), "q = {q}");
    if k == 0 {
        return 1.0;
    }
    if k > n || q == 0.0 {
        return 0.0;
    }
    if q == 1.0 {
        return 1.0;
    }
    let (ln_q, ln_not_q) = (q.ln(), (-q).ln_1p());
    let ln_n = ln_gamma(n as f64 + 1.0);
    let term = |j: u64| {
        (ln_n - ln_gamma(j as f64 + 1.0) - ln_gamma((n - j) as f64 + 1.0)
            + j as f64 * ln_q
            + (n - j) as f64 * ln_not_q)
            .exp()
    };
    let mut sum = 0.0;
    for j in k..=n {
        let t = term(j);
        sum += t;
        // Past the mode the terms fall geometrically; stop when they no
        // longer count.
        if j as f64 > n as f64 * q && t < sum * 1e-17 {
            break;
        }
    }
    sum.min(1.0)
}

/// The p-value of the test that the cells of small expected count are
/// observed (almost) never: the cells with expected count below 5 (those
/// [`pool`] merges) have total probability `q`, so their observed total is
/// Binomial(trials, q), and the p-value is its exact upper tail at the
/// observed total. A positive-weight cell whose probability rounds to 0
/// belongs here too: one observation of it gives p = 0. So a tiny weight
/// selected even a few times in thousands of trials fails (at q = 1e-6 and
/// 20 000 trials, P(X ≥ 3) = 1.31e-6 and P(X ≥ 4) = 6.56e-9), which the
/// chi-square, having pooled such cells away, cannot see.
pub fn rare(observed: &[u64], probabilities: &[f64]) -> f64 {
    assert_eq!(observed.len(), probabilities.len());
    let trials: u64 = observed.iter().sum();
    let (mut q, mut seen) = (0.0, 0);
    for (&o, &p) in observed.iter().zip(probabilities) {
        assert!(!p.is_nan(), "a probability is NaN");
        if p * (trials as f64) < 5.0 {
            q += p;
            seen += o;
        }
    }
    binomial_upper_tail(trials, q.min(1.0), seen)
}

/// Selection counts over `trials` trials: `select(t)` is trial t's
/// selected index, `None` only when nothing could be selected (a failure).
pub fn counts(n: usize, trials: usize, mut select: impl FnMut(usize) -> Option<usize>) -> Vec<u64> {
    let mut counts = vec![0; n];
    for t in 0..trials {
        counts[select(t).expect("a positive weight exists")] += 1;
    }
    counts
}

/// The p-value of a chi-square goodness-of-fit test of `observed` counts
/// against probabilities `probabilities` (which sum to 1), with pooled
/// cells, combined with [`rare`]'s test of the small cells: the smaller of
/// the two p-values. Each call is therefore two tests in a file's
/// Bonferroni count. The chi-square part is 1 when fewer than two cells
/// remain.
pub fn goodness_of_fit(observed: &[u64], probabilities: &[f64]) -> f64 {
    let tail = rare(observed, probabilities);
    let Some((cells, expected)) = cells_for(observed.iter().sum(), probabilities) else {
        return tail;
    };
    let statistic: f64 = pooled(&cells, observed)
        .iter()
        .zip(&expected)
        .map(|(&o, &e)| (o as f64 - e).powi(2) / e)
        .sum();
    chi_square_p_value(statistic, cells.len() - 1).min(tail)
}

/// The p-value of a two-sample chi-square test that `a` and `b`, counts
/// over the same cells from the same number of trials, come from one law;
/// cells pooled by the expected counts under `probabilities`. Combined, as
/// in [`goodness_of_fit`], with [`rare`]'s test of the small cells over
/// both samples together: two tests per call.
pub fn two_sample(a: &[u64], b: &[u64], probabilities: &[f64]) -> f64 {
    let trials: u64 = a.iter().sum();
    assert_eq!(trials, b.iter().sum::<u64>());
    let both: Vec<u64> = a.iter().zip(b).map(|(x, y)| x + y).collect();
    let tail = rare(&both, probabilities);
    let Some((cells, _)) = cells_for(trials, probabilities) else {
        return tail;
    };
    // With equal sample sizes, Σ (a − b)² / (a + b) is χ² with cells − 1
    // degrees of freedom.
    let statistic: f64 = pooled(&cells, a)
        .iter()
        .zip(pooled(&cells, b))
        .map(|(&x, y)| {
            if x + y == 0 {
                0.0
            } else {
                (x as f64 - y as f64).powi(2) / (x + y) as f64
            }
        })
        .sum();
    chi_square_p_value(statistic, cells.len() - 1).min(tail)
}

/// The critical value of a chi-square test with `df` degrees of freedom at
/// false-alarm rate `alpha`: the `x` with `P(χ²_df ≥ x) = alpha`, by
/// bisection.
pub fn chi_square_critical(df: usize, alpha: f64) -> f64 {
    critical_value(|x| chi_square_p_value(x, df), alpha)
}

/// The `x ≥ 0` where a falling tail probability `p_value(x)` reaches
/// `alpha`, by doubling and then bisection: the critical value of any
/// test whose statistic's tail is `p_value`.
pub fn critical_value(p_value: impl Fn(f64) -> f64, alpha: f64) -> f64 {
    let (mut low, mut high) = (0.0, 1.0);
    while p_value(high) > alpha {
        high *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (low + high);
        if p_value(mid) > alpha {
            low = mid;
        } else {
            high = mid;
        }
    }
    high
}

/// The power of a chi-square test with `df` degrees of freedom at
/// false-alarm rate `alpha` against an alternative of noncentrality
/// `lambda`: `P(χ²_df(λ) ≥ x_α)`, with the noncentral law as its Poisson
/// mixture `Σ_j e^{−λ/2} (λ/2)^j / j! · P(χ²_{df+2j} ≥ x_α)`.
pub fn chi_square_power(df: usize, alpha: f64, lambda: f64) -> f64 {
    let critical = chi_square_critical(df, alpha);
    if lambda == 0.0 {
        return chi_square_p_value(critical, df);
    }
    let half = lambda / 2.0;
    let mut power = 0.0;
    for j in 0..10_000usize {
        let weight = (j as f64 * half.ln() - half - ln_gamma(j as f64 + 1.0)).exp();
        power += weight * chi_square_p_value(critical, df + 2 * j);
        if j as f64 > half && weight < 1e-17 {
            break;
        }
    }
    power.min(1.0)
}

/// Simpson's rule on [a, b] with `n` (even) intervals.
pub fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let inner: f64 = (1..n)
        .map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (f(a) + f(b) + inner) * h / 3.0
}

/// The binary exponent `e` of a positive finite `x`: `x = m · 2^e` with
/// `m ∈ [1/2, 1)`, subnormals included.
fn exponent(x: f64) -> i32 {
    assert!(x > 0.0 && x.is_finite());
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    if biased == 0 {
        // Subnormal: x = fraction · 2⁻¹⁰⁷⁴, and the fraction has
        // 64 − leading_zeros significant bits.
        -1074 + (64 - bits.leading_zeros() as i32)
    } else {
        biased - 1022
    }
}

/// `x · 2^k` in steps that stay in range, so exact whenever the result is
/// normal (the steps are powers of two, and no step overflows while the
/// result does not).
fn times_power_of_two(x: f64, mut k: i32) -> f64 {
    let mut x = x;
    while k > 1000 {
        x *= 2f64.powi(1000);
        k -= 1000;
    }
    while k < -1000 {
        x *= 2f64.powi(-1000);
        k += 1000;
    }
    x * 2f64.powi(k)
}

/// `w_i / Σw`, computed without overflow or underflow for any finite
/// weights, subnormal ones included; never NaN, and summing to 1.
pub fn probabilities(weights: &[f64]) -> Vec<f64> {
    assert!(
        weights.iter().all(|w| w.is_finite() && *w >= 0.0),
        "probabilities takes finite weights ≥ 0"
    );
    let largest = weights.iter().copied().fold(0.0, f64::max);
    if largest == 0.0 {
        return vec![0.0; weights.len()];
    }
    // Scale by 2^−e so that the largest weight lies in [1/2, 1): exact for
    // every weight within 2¹⁰²¹ of it, and a weight further below has a
    // probability under 2⁻¹⁰²¹ anyway. The sum of n such weights is then
    // at most n, far from overflow.
    let shift = -exponent(largest);
    let scaled: Vec<f64> = weights
        .iter()
        .map(|&w| times_power_of_two(w, shift))
        .collect();
    let total: f64 = scaled.iter().sum();
    let p: Vec<f64> = scaled.iter().map(|w| w / total).collect();
    assert!(p.iter().all(|q| !q.is_nan()), "a probability is NaN");
    let sum: f64 = p.iter().sum();
    assert!((sum - 1.0).abs() < 1e-12, "probabilities sum to {sum}");
    p
}

/// A positive weight of any magnitude from 1e-300 to 1e301.
fn magnitude() -> impl Strategy<Value = f64> {
    (-300i32..=300, 1.0f64..10.0).prop_map(|(e, m)| m * 10f64.powi(e))
}

/// One weight: any magnitude, zeros, subnormals, and ordinary values.
fn element() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => magnitude(),
        2 => Just(0.0),
        1 => Just(5e-324),
        1 => Just(1e-310),
        2 => 0.5f64..2.0,
    ]
}

/// Weight vectors of length 1 to `max_len`: mixed magnitudes, exact ties,
/// one dominant weight, and increasing or decreasing runs, with zeros
/// interleaved or not.
pub fn weights(max_len: usize) -> impl Strategy<Value = Vec<f64>> {
    let mixed = proptest::collection::vec(element(), 1..=max_len);
    let ties = (element(), 1..=max_len).prop_map(|(w, n)| vec![w; n]);
    let dominant = (
        proptest::collection::vec(element(), 0..max_len),
        any::<prop::sample::Index>(),
    )
        .prop_map(|(mut v, at)| {
            // 10¹² times the largest other weight, kept below 1e301.
            let largest = v.iter().copied().fold(1e-300, f64::max);
            let at = at.index(v.len() + 1);
            v.insert(at, (largest * 1e12).min(1e301));
            v
        });
    let run =
        (magnitude(), 1.0f64..1e6, 1..=max_len, any::<bool>()).prop_map(|(start, ratio, n, up)| {
            // A geometric run from `start` by `ratio^(1/n)` per step, kept finite.
            let step = ratio.powf(1.0 / n as f64);
            let mut v: Vec<f64> = (0..n)
                .map(|i| (start * step.powi(i as i32)).min(1e301))
                .collect();
            if !up {
                v.reverse();
            }
            v
        });
    (prop_oneof![mixed, ties, dominant, run], any::<bool>()).prop_map(move |(v, interleave)| {
        if interleave {
            v.into_iter().flat_map(|w| [w, 0.0]).take(max_len).collect()
        } else {
            v
        }
    })
}

/// A deterministic seed from a weight vector, so each case draws its own
/// random numbers, the same on every run.
pub fn seed_of(weights: &[f64]) -> u64 {
    // FNV-1a over the bit patterns.
    weights.iter().fold(0xcbf2_9ce4_8422_2325, |h, w| {
        (h ^ w.to_bits()).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A random source that returns scripted words, cycling when it runs out.
#[derive(Debug, Clone)]
pub struct Scripted {
    words: Vec<u64>,
    next: usize,
}

impl Scripted {
    /// A source that returns `words` in order, forever.
    pub fn new(words: Vec<u64>) -> Scripted {
        assert!(!words.is_empty());
        Scripted { words, next: 0 }
    }

    /// How many words have been drawn.
    pub fn drawn(&self) -> usize {
        self.next
    }
}

impl TryRng for Scripted {
    type Error = Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        self.try_next_u64().map(|w| w as u32)
    }

    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        let word = self.words[self.next % self.words.len()];
        self.next += 1;
        Ok(word)
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        for chunk in dst.chunks_mut(8) {
            let word = self.try_next_u64()?.to_le_bytes();
            chunk.copy_from_slice(&word[..chunk.len()]);
        }
        Ok(())
    }
}

/// A random source that counts the words it hands out of another.
#[derive(Debug, Clone)]
pub struct Counted<R> {
    rng: R,
    words: u64,
}

impl<R> Counted<R> {
    /// Counts the words drawn from `rng`.
    pub fn new(rng: R) -> Counted<R> {
        Counted { rng, words: 0 }
    }

    /// How many 64-bit words have been drawn (a `u32` or a byte chunk of
    /// up to 8 counts one).
    pub fn words(&self) -> u64 {
        self.words
    }
}

impl<R: TryRng<Error = Infallible>> TryRng for Counted<R> {
    type Error = Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        self.words += 1;
        self.rng.try_next_u32()
    }

    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        self.words += 1;
        self.rng.try_next_u64()
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        self.words += dst.len().div_ceil(8) as u64;
        self.rng.try_fill_bytes(dst)
    }
}

/// The uniform in (0, 1] that the reservoirs make of one word:
/// `(⌊word / 2¹¹⌋ + 1) · 2⁻⁵³`.
pub fn open_closed(word: u64) -> f64 {
    ((word >> 11) + 1) as f64 / (1u64 << 53) as f64
}

/// The word whose uniform [`open_closed`] is the largest at most `u`
/// (`u` itself when it lies on the grid of 2⁻⁵³).
pub fn word_for(u: f64) -> u64 {
    let j = (u * (1u64 << 53) as f64).floor() as u64;
    j.saturating_sub(1) << 11
}

/// `(m, e)` with `x = m · 2^e` and `m` a 53-bit integer, for finite `x ≥ 0`.
fn integer_parts(x: f64) -> (u128, i32) {
    let bits = x.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i32;
    let fraction = (bits & ((1 << 52) - 1)) as u128;
    if exponent == 0 {
        (fraction, -1074)
    } else {
        (fraction | 1 << 52, exponent - 1075)
    }
}

/// Whether `a · b > c` in exact arithmetic, for finite `a, b, c ≥ 0`, by
/// 128-bit integers: an independent reference for the library's compare.
pub fn exact_product_exceeds(a: f64, b: f64, c: f64) -> bool {
    let (ma, ea) = integer_parts(a);
    let (mb, eb) = integer_parts(b);
    let (mc, ec) = integer_parts(c);
    let (left, right) = (ma * mb, mc);
    if left == 0 || right == 0 {
        return left > right;
    }
    // left·2^(ea+eb) > right·2^ec: shift the one with the larger exponent
    // left, unless that overflows, in which case it is the larger.
    let shift = (ea + eb) - ec;
    let bits = |x: u128| 128 - x.leading_zeros() as i32;
    if shift >= 0 {
        if bits(left) + shift > 127 {
            return true;
        }
        (left << shift) > right
    } else {
        if bits(right) - shift > 127 {
            return false;
        }
        left > (right << -shift)
    }
}
