//! The number of slots a crossing replaces: Binomial(K, p) conditioned on
//! at least one.

use crate::math;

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
    let log_q = math::ln_1p(-p);
    let some = -math::exp_m1(n * log_q);
    let mut term = n * p * math::exp((n - 1.0) * log_q) / some;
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
