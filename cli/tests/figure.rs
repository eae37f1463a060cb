//! `ris figure`: the law of the resampled Y moves from p to g as M grows,
//! and the Y that the reservoir and the CDF scan actually select follow it.

// The chi-square helpers of the library's statistical tests.
#[path = "../../tests/common/mod.rs"]
mod common;

use std::path::PathBuf;
use std::process::Command;

use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::problems::cos_sin4::CosSin4;
use ris::{Candidate, Problem, Reservoir};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ris-figure-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The figure's bins over [0, 2].
const BINS: usize = 50;

/// The family-wise false-alarm rate of the chi-square checks of one test.
const ALPHA: f64 = 1e-3;

/// `P(χ²_k > x)`, by the shared helpers.
fn chi_square_sf(x: f64, k: usize) -> f64 {
    common::chi_square_p_value(x, k)
}

#[test]
fn chi_square_tail_matches_known_values() {
    // χ²₂ has the tail e^(−x/2); χ²₁'s 95% point is 3.841459; P(χ²₂₄ > 24)
    // = 0.4615973; χ²₄₉'s 99.99% and 99.975% points are 94.59672 and
    // 91.02218 (mpmath's regularised incomplete gamma).
    for x in [0.5, 3.0, 20.0, 200.0] {
        let exact: f64 = (-x / 2.0f64).exp();
        assert!(
            (chi_square_sf(x, 2) - exact).abs() <= 1e-12 * exact.max(1e-300),
            "{x}"
        );
    }
    assert!((chi_square_sf(3.841459, 1) - 0.05).abs() < 1e-6);
    assert!((chi_square_sf(24.0, 24) - 0.461_597_9).abs() < 1e-6);
    assert!((chi_square_sf(94.59672, 49) / 1e-4 - 1.0).abs() < 1e-5);
    assert!((chi_square_sf(91.02218, 49) / 2.5e-4 - 1.0).abs() < 1e-5);
}

/// Pearson's `X² = Σ_b (n_b − e_b)² / e_b` of counts against expected
/// counts, and its degrees of freedom (the bins with `e_b > 0`, less one);
/// a count in a bin of zero expectation makes X² infinite.
fn pearson(counts: &[u64], expected: &[f64]) -> (f64, usize) {
    let mut x2 = 0.0;
    let mut bins = 0usize;
    for (&n, &e) in counts.iter().zip(expected) {
        if e > 0.0 {
            x2 += (n as f64 - e).powi(2) / e;
            bins += 1;
        } else if n > 0 {
            x2 = f64::INFINITY;
        }
    }
    (x2, bins.saturating_sub(1).max(1))
}

/// The check every resampler's histogram of Y must pass: Pearson's X² of
/// its counts against the Rao–Blackwellised expected counts `R_b = Σ_sets
/// Σ_{x_j in b} w_j / Σw`, at level `alpha` (already divided by the
/// Bonferroni count). Returns the p-value when the check fails.
///
/// Why χ²_{B−1} bounds it: given the N candidate sets, set s selects bin b
/// with probability `π_{s,b}`, independently of the others, so the counts
/// H have mean R and covariance `C = diag(R) − Σ_s π_s π_sᵀ`. With
/// `D = diag(R)` and `u = √(R/N)` (a unit vector), `Σ_s π_s π_sᵀ ⪰ R Rᵀ / N`
/// (an average of outer products dominates the outer product of the
/// average), so `D^{−½} C D^{−½} ⪯ I − u uᵀ`, whose eigenvalues are B − 1
/// ones and a zero. By the central limit theorem (every `R_b` here is at
/// least about 100) `X² = (H − R)ᵀ D⁻¹ (H − R)` is then a sum `Σ λ_i Z_i²`
/// with `0 ≤ λ_i ≤ 1`: stochastically below χ²_{B−1}, so the false-alarm
/// rate is at most `alpha` (equal to it when every set's law is the same,
/// as in a plain multinomial; 0 at M = 1, where X² is 0).
fn resampled_like_reference(counts: &[u64], reference: &[f64], alpha: f64) -> Result<(), String> {
    let (x2, dof) = pearson(counts, reference);
    let p = chi_square_sf(x2, dof);
    if p >= alpha {
        Ok(())
    } else {
        Err(format!(
            "X² = {x2:.1} on {dof} dof, p = {p:.2e} < {alpha:.1e}"
        ))
    }
}

/// The distance-free bounds on the binned law of Y that the test checks the
/// figure against.
///
/// With `w = g/p = 2g` under the uniform p, `μ = E_p w = ∫₀² g`,
/// `σ² = Var_p w` and `a = min w = 2 g(2)`, the law of Y with M candidates
/// has density `f_M(y) = M p(y) w(y) E[1/(w(y) + S)]`, S the sum of the
/// other M − 1 weights; that is `q(y) h(y)` with `q = g/∫g` and
/// `h = M μ E[1/X]`, `X = w(y) + S`, `E X = m = w(y) + (M−1) μ`,
/// `Var X = (M−1) σ²`. From the identity `1/X = 1/m − (X−m)/m² +
/// (X−m)²/(m² X)` and `X ≥ w(y) + (M−1) a`:
/// `h_lo = Mμ/m ≤ h ≤ h_lo + Mμ (M−1) σ² / (m² (w(y) + (M−1) a)) = h_hi`.
/// Each bin's mass of Y lies in `[∫_b q h_lo, ∫_b q h_hi]` (midpoint rule,
/// 2000 points a bin), so the binned TV to g lies between the returned
/// `(low, high)`. At M = 1 the bracket is exact (`h = μ/w = p/q`).
fn tv_bracket(m: usize) -> (f64, f64) {
    let g = |t: f64| t.cos() + t.sin().powi(4);
    let fine = 2000 * BINS;
    let h = 2.0 / fine as f64;
    let mid = |i: usize| (i as f64 + 0.5) * h;
    let mu: f64 = (0..fine).map(|i| g(mid(i)) * h).sum();
    let second: f64 = (0..fine).map(|i| 0.5 * (2.0 * g(mid(i))).powi(2) * h).sum();
    let var = second - mu * mu;
    let a = 2.0 * g(2.0);
    assert!(
        (0..=fine).all(|i| g(i as f64 * h) >= g(2.0) - 1e-15),
        "g is least at 2"
    );
    let mf = m as f64;
    let (mut low, mut high) = (0.0, 0.0);
    for b in 0..BINS {
        let (mut q, mut lo, mut hi) = (0.0, 0.0, 0.0);
        for i in b * 2000..(b + 1) * 2000 {
            let w = 2.0 * g(mid(i));
            let qi = g(mid(i)) / mu * h;
            let centre = w + (mf - 1.0) * mu;
            let h_lo = mf * mu / centre;
            let h_hi = h_lo + mf * mu * (mf - 1.0) * var / (centre * centre * (w + (mf - 1.0) * a));
            q += qi;
            lo += qi * h_lo;
            hi += qi * h_hi;
        }
        low += 0.5
            * if q < lo {
                lo - q
            } else if q > hi {
                q - hi
            } else {
                0.0
            };
        high += 0.5 * (lo - q).abs().max((hi - q).abs());
    }
    (low, high)
}

/// The law of Y falls towards g/∫g, and both resamplers' Y follow it.
///
/// For each M, `ris figure` resamples each of its N = 4·10⁵ candidate sets
/// with a `Reservoir` and with the CDF scan and reports both histograms of
/// Y with the Rao–Blackwellised expected counts R (see
/// [`resampled_like_reference`]). At M = 1 each set has one candidate, so
/// both histograms equal R exactly. For every M, each histogram passes the
/// chi-square check at family-wise α = 1e-3 over the 5 M × 2 resamplers =
/// 10 tests (Bonferroni: 1e-4 each).
///
/// The Rao–Blackwellised law's TV to g, per M, lies within ε of the
/// bracket of [`tv_bracket`], which holds the exact binned law's distance.
/// ε is the noise of N sets, distribution-free: per bin the
/// Rao–Blackwellised frequency is the conditional expectation of the
/// histogram's, so its variance is at most the histogram's `L_b(1 − L_b)/N`
/// (Rao–Blackwell), and by Jensen and Cauchy–Schwarz its expected TV to the
/// exact binned law L is at most `½ Σ_b √(L_b(1 − L_b)/N) ≤ ½ √((B−1)/N)`
/// = 0.0055 (Cauchy–Schwarz and `Σ L_b² ≥ 1/B`); one set moves that TV by
/// at most 1/N, so by McDiarmid's inequality it exceeds its mean by t with
/// probability at most `e^{−2Nt²}`: at α = 1e-3 over the 5 M (one tail
/// each: by the triangle inequality the one bound on TV(RB, L) gives both
/// sides), `t = √(ln(5·10³)/(2N)) = 0.0033`. So ε = 0.0088 for every M,
/// and the test's false-alarm rate is at most 2e-3 (the chi-square family
/// and this one). At M = 256 the bracket is [9e-5, 3.1e-4] and
/// the bound 0.0091 (the old bound was 0.02); the figure's value, 3.2e-4,
/// lies at the bracket's top: the slack of the bound is the noise term,
/// which does not use the Rao–Blackwellised law's 1/M smaller variance.
/// The exact binned laws' distances fall strictly along the grid: each
/// M's bracket lies wholly above the next M's (asserted). The measured
/// distances fall too: their steps, 0.035, 0.021, 0.0044 and 0.0016, are
/// each several times the noise of the two distances they separate as
/// estimated heuristically (a set's binned law has a variance of about
/// `q_b / M` per bin, so the noise is about `½ √(2/π) √(B/(MN))`, 4.5e-3/√M),
/// a check with no stated false-alarm rate. The seed is fixed. The SVG is
/// written whole.
#[test]
fn distance_to_target_falls_with_m() {
    let out = scratch("figure.svg");
    let output = Command::new(env!("CARGO_BIN_EXE_ris"))
        .args(["figure", "--json", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(report["problem"], "cos_sin4");
    let sets = report["sets"].as_u64().unwrap();
    assert_eq!(sets, 400_000);
    let n = sets as f64;
    let rows = report["rows"].as_array().unwrap();
    let m: Vec<u64> = rows
        .iter()
        .map(|r| r["candidates"].as_u64().unwrap())
        .collect();
    assert_eq!(m, [1, 2, 8, 32, 256]);
    let floats = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let counts = |v: &serde_json::Value| -> Vec<u64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect()
    };
    let tests = 2 * rows.len();
    let mut failures = Vec::new();
    for row in rows {
        let reference = floats(&row["reference"]);
        assert_eq!(reference.len(), BINS);
        let total: f64 = reference.iter().sum();
        assert!((total - n).abs() < 1e-6 * n, "{total}");
        for (name, tv_field) in [
            ("reservoir", "tv_reservoir_to_reference"),
            ("cdf", "tv_cdf_to_reference"),
        ] {
            let h = counts(&row[name]);
            assert_eq!(h.iter().sum::<u64>(), sets, "{name}: every set selects");
            if row["candidates"] == 1 {
                let exact: Vec<f64> = h.iter().map(|&c| c as f64).collect();
                assert_eq!(exact, reference, "{name} at M = 1");
            }
            let tv: f64 = 0.5
                * h.iter()
                    .zip(&reference)
                    .map(|(&c, &r)| (c as f64 - r).abs() / n)
                    .sum::<f64>();
            assert!((tv - row[tv_field].as_f64().unwrap()).abs() < 1e-12);
            if let Err(e) = resampled_like_reference(&h, &reference, ALPHA / tests as f64) {
                failures.push(format!("{name}, M = {}: {e}", row["candidates"]));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    let tv: Vec<f64> = rows
        .iter()
        .map(|r| r["tv_to_target"].as_f64().unwrap())
        .collect();
    for pair in tv.windows(2) {
        assert!(pair[1] < pair[0], "{tv:?}");
    }
    let bins = BINS as f64;
    let epsilon =
        0.5 * ((bins - 1.0) / n).sqrt() + ((rows.len() as f64 / ALPHA).ln() / (2.0 * n)).sqrt();
    let brackets: Vec<(f64, f64)> = m.iter().map(|&mm| tv_bracket(mm as usize)).collect();
    for pair in brackets.windows(2) {
        assert!(pair[1].1 < pair[0].0, "{brackets:?}");
    }
    for ((&mm, &d), &(low, high)) in m.iter().zip(&tv).zip(&brackets) {
        assert!(
            low - epsilon <= d && d <= high + epsilon,
            "M = {mm}: TV {d:.5} outside [{low:.5}, {high:.5}] ± {epsilon:.5}"
        );
    }
    let high = brackets[4].1;
    assert!(high + epsilon < 0.0092, "{high} + {epsilon}");
    let source = report["tv_source_to_target"].as_f64().unwrap();
    assert!((tv[0] - source).abs() < 0.01, "{} vs {source}", tv[0]);
    // ½∫|1/2 − g/∫g| by a finer rule in the test itself.
    let n = 200_000;
    let total = {
        let g = |t: f64| t.cos() + t.sin().powi(4);
        let h = 2.0 / n as f64;
        let norm: f64 = (0..n).map(|i| g((i as f64 + 0.5) * h) * h).sum();
        0.5 * (0..n)
            .map(|i| (0.5 - g((i as f64 + 0.5) * h) / norm).abs() * h)
            .sum::<f64>()
    };
    assert!((source - total).abs() < 1e-6);
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("M = 256"));
    assert!(svg.contains("Rao–Blackwellised") && svg.contains("Reservoir selects"));
}

/// How a test selector picks one of a set's candidates from their weights.
type Selector = fn(&[f64], &mut Xoshiro256PlusPlus) -> Option<usize>;

/// The figure's experiment in miniature with any selector: `sets` sets of
/// M candidates of CosSin4, the selector's histogram of Y and the
/// Rao–Blackwellised expected counts, as `ris figure` computes them.
fn histogram(m: usize, sets: usize, seed: u64, select: Selector) -> (Vec<u64>, Vec<f64>) {
    let mut rng = ris::batch::streams(seed, 1).remove(0);
    let (mut counts, mut reference) = (vec![0u64; BINS], vec![0.0; BINS]);
    let (mut bins, mut weights) = (Vec::new(), Vec::new());
    for _ in 0..sets {
        bins.clear();
        weights.clear();
        for _ in 0..m {
            let Candidate { sample, pdf } = CosSin4.draw(&mut rng);
            weights.push(CosSin4.target(&sample) / pdf);
            bins.push(((sample / CosSin4::END * BINS as f64) as usize).min(BINS - 1));
        }
        let sum: f64 = weights.iter().sum();
        for (&b, &w) in bins.iter().zip(&weights) {
            reference[b] += w / sum;
        }
        if let Some(j) = select(&weights, &mut rng) {
            counts[bins[j]] += 1;
        }
    }
    (counts, reference)
}

fn reservoir(weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> Option<usize> {
    let mut r = Reservoir::new();
    for (j, &w) in weights.iter().enumerate() {
        r.push(j, w, rng);
    }
    r.sample().copied()
}

fn cdf_scan(weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> Option<usize> {
    let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    ris::cdf::scan(weights, u)
}

/// Broken: the heaviest candidate, always.
fn argmax(weights: &[f64], _: &mut Xoshiro256PlusPlus) -> Option<usize> {
    (0..weights.len()).max_by(|&a, &b| weights[a].total_cmp(&weights[b]))
}

/// Broken: uniform over the candidates, ignoring the weights.
fn uniform(weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> Option<usize> {
    Some((rng.next_u64() % weights.len() as u64) as usize)
}

/// Broken: a reservoir that never sees the last candidate.
fn drops_last(weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> Option<usize> {
    reservoir(&weights[..weights.len() - 1], rng)
}

/// The check of [`distance_to_target_falls_with_m`] fails a broken
/// resampler: on 20 000 sets at M = 2 and M = 8, the reservoir and the CDF
/// scan pass (4 tests at family-wise α = 1e-3, 2.5e-4 each) and an argmax,
/// a uniform pick that ignores the weights and a reservoir that drops the
/// last candidate fail at the same level (their X² are in the thousands
/// against the 99.975% point of χ²₄₉, 91.02).
/// Dropping the last candidate is caught at small M only: at M = 8 its
/// law differs from the true one by O(1/M²), so it is checked at M = 2,
/// where it selects the first candidate, uniformly distributed.
#[test]
fn broken_resamplers_fail_the_check() {
    let alpha = ALPHA / 4.0;
    for (m, seed) in [(2, 31), (8, 32)] {
        for (name, select) in [("reservoir", reservoir as Selector), ("cdf", cdf_scan)] {
            let (h, r) = histogram(m, 20_000, seed, select);
            resampled_like_reference(&h, &r, alpha)
                .unwrap_or_else(|e| panic!("{name}, M = {m}: {e}"));
        }
        let broken: &[(&str, Selector)] = if m == 2 {
            &[
                ("argmax", argmax),
                ("uniform", uniform),
                ("drops last", drops_last),
            ]
        } else {
            &[("argmax", argmax), ("uniform", uniform)]
        };
        for &(name, select) in broken {
            let (h, r) = histogram(m, 20_000, seed, select);
            assert!(
                resampled_like_reference(&h, &r, alpha).is_err(),
                "{name} at M = {m} passed: X² = {:?}",
                pearson(&h, &r)
            );
        }
    }
}
