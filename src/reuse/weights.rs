//! The MIS weights of a reuse: which share of a sample each input gets.

/// The MIS weights `m_i` of a combination of finished reservoirs: how the
/// inputs share a sample that several of them could have produced.
///
/// With inputs `i = 1 … k` of confidence `M_i` and domain targets `p̂_i`
/// (canonical input `c`, this domain, with target `p̂ = p̂_c`), input i's
/// sample `y_i` gets the resampling weight `w_i = m_i(y_i) · p̂(y_i) · W_i`,
/// and the result `W = Σw / p̂(y)` is unbiased exactly when
/// `Σ_{i: p̂_i(x) > 0} m_i(x) = 1` wherever `p̂(x) > 0` (Lin et al. 2022,
/// §4.3). The cost counts calls of the caller's target functions, with
/// `s` the inputs that bring a sample, `s'` the neighbours (inputs other
/// than the canonical) that do, and `k` the inputs of positive confidence,
/// the canonical counted whatever its confidence; they are made whatever
/// the values returned. Each input's target at its own sample travels in
/// its [`Finished`](super::Finished) and is never evaluated again.
///
/// # Algorithm
///
/// See each variant. The pairwise weights are the defensive pairwise MIS
/// with confidence weights of Bitterli (2022) and Lin et al. (2022),
/// `M_Σ = Σ M_j`:
///
/// - a neighbour `i ≠ c`:
///   `m_i(x) = (M_i/M_Σ) · (M_Σ − M_c) p̂_i(x) / ((M_Σ − M_c) p̂_i(x) + M_c p̂_c(x))`;
/// - the canonical input:
///   `m_c(x) = M_c/M_Σ + Σ_{i≠c} (M_i/M_Σ) · M_c p̂_c(x) / (M_c p̂_c(x) + (M_Σ − M_c) p̂_i(x))`.
///
/// Each pair's two terms sum to `M_i/M_Σ`, so the weights sum to 1.
///
/// # Performance
///
/// | weights | target evaluations | streams | unbiased |
/// |---|---|---|---|
/// | `Constant` | `s'` | yes ([`Combiner`](super::Combiner)) | only where every input's target covers this one's |
/// | `Z` | `s'`, and `k − 1` more once a sample is selected | no | yes |
/// | `Balance` | `s · (k − 1)` | no | yes |
/// | `Pairwise` | `s' + k − 1` with the canonical's sample, `s'` without | yes ([`Combiner`](super::Combiner)) | yes |
///
/// # Example
///
/// ```
/// use ris::reuse::ReuseWeights;
///
/// assert!(ReuseWeights::Pairwise.is_unbiased());
/// assert!(!ReuseWeights::Constant.is_unbiased());
/// assert!(ReuseWeights::Pairwise.streams() && !ReuseWeights::Balance.streams());
/// assert_eq!(ReuseWeights::ALL.len(), 4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ReuseWeights {
    /// `m_i = M_i / ΣM`: the cheapest, evaluating only this domain's
    /// target at each input's sample. Biased wherever some input's domain
    /// cannot produce a sample that this one can (`p̂_i(x) = 0 < p̂(x)`):
    /// the estimate then has the expectation
    /// `∫ f(x) Σ_{i: p̂_i(x)>0} M_i / ΣM dx`, darker than `∫ f`. ReSTIR's
    /// biased 1/M normalisation (Bitterli et al. 2020).
    Constant,
    /// The 1/Z normalisation of ReSTIR (Bitterli et al. 2020, Alg. 6):
    /// resample by `M_i · p̂(y_i) · W_i`, then divide by
    /// `Z = Σ_{j: p̂_j(y) > 0} M_j`, the confidence of the inputs whose
    /// domain could have produced the selected y. Unbiased; needs every
    /// input's target at the selected sample only.
    ///
    /// Heavy tails: with `W_i ≈ Σw_i / (M_i p̂_i(y_i))`, the resampling
    /// weight carries the ratio `p̂(y_i) / p̂_i(y_i)` of this domain's
    /// target to the neighbour's own, and nothing bounds it. Where a
    /// neighbour's target can be small at a sample that this domain's
    /// target weighs fully (a point of a spherical light that the
    /// neighbour sees at a grazing angle, a light that moved since the
    /// previous frame), the estimate's variance can be infinite: its mean
    /// is right, but an image's MSE is carried by rare chains in a few
    /// pixels, and at one seed it need not fall as the samples per pixel
    /// grow. The constant weighting shares the factor; balance and
    /// pairwise weigh the sample by an `m_i ∝ p̂_i`, which cancels it
    /// (`tests/reuse_law.rs`, `one_over_z_is_not_defensive`). In the
    /// demo's case of issue 25 (`cli/tests/z_tails.rs`), one chain's
    /// per-pixel variance is 34 times pairwise's, 5 of 256 pixels carry
    /// 68% of it, and the largest chain at the worst pixel is 424 times
    /// that pixel's value. Prefer pairwise or balance.
    Z,
    /// The generalised balance heuristic with confidence weights,
    /// `m_i(x) = M_i p̂_i(x) / Σ_j M_j p̂_j(x)` (Lin et al. 2022, eq. 17):
    /// unbiased and the lowest variance of the four, at k − 1 target
    /// evaluations per sample, O(k²) in all.
    Balance,
    /// Defensive pairwise MIS with a canonical input (Bitterli 2022; Lin
    /// et al. 2022, §7.2): each neighbour is weighed against the canonical
    /// input alone, so that the cost is O(k) evaluations, and the
    /// canonical keeps at least its share `M_c/ΣM`, so that poor neighbours
    /// cannot raise the variance much. Unbiased; needs a canonical input of
    /// positive confidence.
    Pairwise,
}

impl ReuseWeights {
    /// Every weighting, cheapest first.
    pub const ALL: [ReuseWeights; 4] = [
        ReuseWeights::Constant,
        ReuseWeights::Z,
        ReuseWeights::Balance,
        ReuseWeights::Pairwise,
    ];

    /// Whether the weighting streams, one neighbour at a time, in a
    /// [`Combiner`](super::Combiner): constant and pairwise. The others are
    /// served by [`Reuse::combine`](super::Reuse::combine) only.
    pub fn streams(self) -> bool {
        matches!(self, ReuseWeights::Constant | ReuseWeights::Pairwise)
    }

    /// Whether the combination is unbiased for inputs whose domains
    /// differ in support.
    pub fn is_unbiased(self) -> bool {
        self != ReuseWeights::Constant
    }

    /// The lower-case name: `constant`, `z`, `balance` or `pairwise`.
    pub fn name(self) -> &'static str {
        match self {
            ReuseWeights::Constant => "constant",
            ReuseWeights::Z => "z",
            ReuseWeights::Balance => "balance",
            ReuseWeights::Pairwise => "pairwise",
        }
    }
}

/// `α a / (α a + β b)` for finite `a, b ≥ 0` and confidences `α, β ≥ 0`,
/// 0 when the denominator is: `a` and `b` are divided by the larger first,
/// so that targets near `f64::MAX` times a confidence cannot overflow.
/// The larger divided by itself is exactly 1, so only the smaller is
/// divided: two divisions, not three, and the same bits.
pub(super) fn share(alpha: f64, a: f64, beta: f64, b: f64) -> f64 {
    let (a, b) = if a >= b {
        if !(a > 0.0) {
            return 0.0;
        }
        (alpha, beta * (b / a))
    } else {
        (alpha * (a / b), beta)
    };
    if a + b > 0.0 { a / (a + b) } else { 0.0 }
}

/// `x` as a target value for an MIS weight: itself when finite and
/// non-negative, else 0 (and `invalid` is told).
pub(super) fn valid_target(x: f64, invalid: &mut u32) -> f64 {
    if crate::weight::is_valid_weight(x) {
        x + 0.0
    } else {
        *invalid += 1;
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_sum_to_one_and_survive_extremes() {
        let m = f64::from(u32::MAX);
        for (a, b) in [
            (1.0, 3.0),
            (f64::MAX, f64::MAX),
            (5e-324, 5e-324),
            (0.0, 2.0),
        ] {
            let sum = share(m, a, 2.0, b) + share(2.0, b, m, a);
            assert!((sum - 1.0).abs() <= 1e-15, "{a} {b}");
        }
        assert_eq!(share(1.0, 0.0, 1.0, 0.0), 0.0);
        assert_eq!(share(0.0, 1.0, 0.0, 1.0), 0.0);
        assert_eq!(share(1.0, 1.0, 1.0, 3.0), 0.25);
        assert_eq!(share(3.0, 1.0, 1.0, 1.0), 0.75);
        assert_eq!(share(1.0, f64::MAX, 1.0, f64::MAX), 0.5);
    }

    /// The three-division form that `share` replaces.
    fn share_by_the_larger(alpha: f64, a: f64, beta: f64, b: f64) -> f64 {
        let top = a.max(b);
        if !(top > 0.0) {
            return 0.0;
        }
        let (a, b) = (alpha * (a / top), beta * (b / top));
        if a + b > 0.0 { a / (a + b) } else { 0.0 }
    }

    #[test]
    fn share_is_bit_identical_to_dividing_both_by_the_larger() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(25);
        let special = [0.0, 5e-324, 1e-300, 0.5, 1.0, 3.0, 1e300, f64::MAX];
        let mut cases = 0;
        for i in 0..20_000 {
            // Targets over the whole range, special values included, and
            // equal pairs; confidences 0 to 2³².
            let mut value = |k: usize| match (i + k) % 5 {
                0 => special[rng.random_range(0..special.len())],
                _ => f64::from_bits(rng.random_range(0..f64::MAX.to_bits())),
            };
            let (a, mut b) = (value(0), value(1));
            if i % 7 == 0 {
                b = a;
            }
            let (alpha, beta) = (
                f64::from(rng.random_range(0..=u32::MAX)),
                f64::from(rng.random::<u8>()),
            );
            for (alpha, a, beta, b) in [(alpha, a, beta, b), (beta, b, alpha, a)] {
                let (new, old) = (
                    share(alpha, a, beta, b),
                    share_by_the_larger(alpha, a, beta, b),
                );
                assert_eq!(new.to_bits(), old.to_bits(), "{alpha} {a} {beta} {b}");
                cases += 1;
            }
        }
        assert_eq!(cases, 40_000);
    }

    #[test]
    fn invalid_targets_count_and_weigh_zero() {
        let mut invalid = 0;
        assert_eq!(valid_target(2.0, &mut invalid), 2.0);
        assert!(valid_target(-0.0, &mut invalid).is_sign_positive());
        for x in [f64::NAN, -1.0, f64::INFINITY] {
            assert_eq!(valid_target(x, &mut invalid), 0.0);
        }
        assert_eq!(invalid, 3);
    }

    #[test]
    fn names_and_bias() {
        let names: Vec<_> = ReuseWeights::ALL.iter().map(|w| w.name()).collect();
        assert_eq!(names, ["constant", "z", "balance", "pairwise"]);
        let unbiased: Vec<_> = ReuseWeights::ALL.iter().map(|w| w.is_unbiased()).collect();
        assert_eq!(unbiased, [false, true, true, true]);
        let streams: Vec<_> = ReuseWeights::ALL.iter().map(|w| w.streams()).collect();
        assert_eq!(streams, [true, false, false, true]);
    }
}
