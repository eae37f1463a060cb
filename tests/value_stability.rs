//! Value stability: the exact outputs of the samplers and of one estimate
//! for fixed seeds, as rand pins its distributions' values.
//!
//! A change to any value below changes what every seeded program computes,
//! so it is a breaking change: it needs a new major version (or, before
//! 1.0, a new minor one) and a note in the changelog, never a silent edit.
//! The law tests elsewhere say the values are right; these say they stay
//! the same. The roots of `MultiReservoir` with K > 8 use `ln` and `exp`,
//! and the reuse weights `ln`: in every build, with or without `std`, they
//! come from the pure-Rust `libm` crate (`src/math.rs`), not from the
//! platform's libm, so these values hold on every platform. (The values of
//! `MULTI_SIXTEEN`, first computed with glibc's `ln` and `exp`, are the
//! same with `libm`'s.)

use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::cdf::{AliasTable, Cdf};
use ris::{Candidate, Estimator, MultiReservoir, Problem, Reservoir, Ris, Workspace};

/// Fifty weights: a ramp with zeros, one large and one tiny weight.
fn weights() -> Vec<f64> {
    (0..50)
        .map(|i| match i {
            7 | 21 => 0.0,
            30 => 40.0,
            44 => 1e-300,
            _ => 1.0 + (i % 9) as f64 / 4.0,
        })
        .collect()
}

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// `Reservoir::push` and `Reservoir::extend` (both paths: the two-pass
/// slice path into an empty reservoir, and the streaming path).
#[test]
fn reservoir_values() {
    let w = weights();
    let mut picks = Vec::new();
    for seed in 0..8 {
        let mut rng = rng(seed);
        let mut pushed = Reservoir::new();
        for (i, &x) in w.iter().enumerate() {
            pushed.push(i, x, &mut rng);
        }
        let mut extended = Reservoir::new();
        extended.extend_with(&w, |i| i, &mut rng);
        let mut streamed = Reservoir::new();
        streamed.push(usize::MAX, 1.0, &mut rng);
        streamed.extend_with(&w, |i| i, &mut rng);
        picks.push([
            *pushed.sample().unwrap(),
            *extended.sample().unwrap(),
            *streamed.sample().unwrap(),
        ]);
    }
    assert_eq!(picks, RESERVOIR);
}

/// `MultiReservoir` by push and by extend, K = 4 and K = 16.
#[test]
fn multi_reservoir_values() {
    let w = weights();
    let mut four = Vec::new();
    let mut sixteen = Vec::new();
    for seed in 0..4 {
        let mut rng = rng(100 + seed);
        let mut pushed = MultiReservoir::<usize, 4>::new();
        for (i, &x) in w.iter().enumerate() {
            pushed.push(i, x, &mut rng);
        }
        let mut extended = MultiReservoir::<usize, 4>::new();
        extended.extend_with(&w, |i| i, &mut rng);
        four.push((
            pushed.into_samples().unwrap(),
            extended.into_samples().unwrap(),
        ));
        let mut pushed = MultiReservoir::<usize, 16>::new();
        for (i, &x) in w.iter().enumerate() {
            pushed.push(i, x, &mut rng);
        }
        sixteen.push(pushed.into_samples().unwrap());
    }
    assert_eq!(four, MULTI_FOUR);
    assert_eq!(sixteen, MULTI_SIXTEEN);
}

/// `Cdf::sample` and `AliasTable::sample`.
#[test]
fn table_values() {
    let w = weights();
    let cdf = Cdf::new(&w).unwrap();
    let alias = AliasTable::new(&w).unwrap();
    let mut rng = rng(200);
    let by_cdf: Vec<usize> = (0..12).map(|_| cdf.sample(&mut rng)).collect();
    let by_alias: Vec<usize> = (0..12).map(|_| alias.sample(&mut rng)).collect();
    assert_eq!(by_cdf, CDF);
    assert_eq!(by_alias, ALIAS);
}

/// ∫₀¹ 3x² dx with a uniform source and target g(x) = x.
struct Cubic;

impl Problem for Cubic {
    type Sample = f64;
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
        Candidate {
            sample: rng.random::<f64>(),
            pdf: 1.0,
        }
    }
    fn target(&self, x: &f64) -> f64 {
        *x
    }
    fn integrand(&self, x: &f64) -> f64 {
        3.0 * x * x
    }
}

/// One `Ris` estimate with K = 1 and one with K = 4, bit for bit.
#[test]
fn ris_estimate_values() {
    let mut workspace = Workspace::new();
    let mut rng = rng(300);
    let one = Ris::new(32, 1)
        .unwrap()
        .estimate(&Cubic, &mut workspace, &mut rng);
    let four = Ris::new(32, 4)
        .unwrap()
        .estimate(&Cubic, &mut workspace, &mut rng);
    assert_eq!(
        [one.value.to_bits(), four.value.to_bits()],
        RIS,
        "{} {}",
        one.value,
        four.value
    );
}

/// `Ris` estimates past one 64-candidate block, bit for bit: M = 100 and
/// 512 (one block, through the two-pass path), and M = 513 (blocks of
/// 64, the first by the two-pass path, the rest streamed), K = 1 and 4.
#[test]
fn ris_estimate_values_past_one_block() {
    let mut workspace = Workspace::new();
    let mut rng = rng(301);
    let mut bits = Vec::new();
    for m in [100, 512, 513] {
        for k in [1, 4] {
            let estimate = Ris::new(m, k)
                .unwrap()
                .estimate(&Cubic, &mut workspace, &mut rng);
            bits.push(estimate.value.to_bits());
        }
    }
    assert_eq!(bits, RIS_LONG, "{bits:?}");
}

/// The pinned values, as the code of this commit computes them.
const RESERVOIR: [[usize; 3]; 8] = [
    [18, 30, 39],
    [29, 30, 26],
    [45, 31, 30],
    [30, 14, 2],
    [13, 33, 25],
    [30, 30, 47],
    [47, 1, 30],
    [39, 30, 15],
];
const MULTI_FOUR: [([usize; 4], [usize; 4]); 4] = [
    ([34, 30, 15, 30], [35, 4, 23, 36]),
    ([43, 8, 30, 23], [33, 6, 10, 18]),
    ([35, 16, 30, 30], [42, 41, 40, 36]),
    ([2, 41, 30, 41], [8, 12, 35, 9]),
];
const MULTI_SIXTEEN: [[usize; 16]; 4] = [
    [28, 30, 48, 41, 30, 30, 35, 30, 30, 25, 26, 8, 9, 41, 30, 30],
    [17, 3, 6, 30, 12, 32, 30, 27, 23, 17, 30, 27, 30, 25, 32, 15],
    [
        26, 41, 30, 30, 43, 26, 25, 46, 32, 9, 28, 15, 31, 42, 25, 30,
    ],
    [
        30, 11, 27, 32, 30, 11, 30, 30, 30, 30, 13, 24, 16, 45, 16, 33,
    ],
];
const CDF: [usize; 12] = [1, 19, 30, 27, 24, 27, 30, 30, 30, 36, 30, 3];
const ALIAS: [usize; 12] = [32, 41, 24, 48, 30, 37, 47, 13, 40, 8, 19, 30];
const RIS: [u64; 2] = [4607121864964212105, 4608768952349078480];
const RIS_LONG: [u64; 6] = [
    4603443016402369781,
    4607177520662426683,
    4601526322388796507,
    4607816991963264114,
    4606606997237552610,
    4607855317237278578,
];

/// `Reuse::combine` under each MIS weighting: the selected input and W's
/// bits over eight seeds, for seven inputs of three domains (two empty:
/// input 3, and input 0, whose own domain's target at its sample is 0).
/// The balance values are those of 0.1.0; the others changed in
/// Unreleased (see `CHANGELOG.md`).
#[test]
fn reuse_values() {
    use ris::reuse::{Finished, Reuse, ReuseWeights};
    let target = |domain: usize, y: &u32| ((domain as u32 * 3 + y) % 5) as f64 * 0.7;
    // Input i carries its domain's target at its sample (0 for input 0,
    // which is therefore empty).
    let inputs: Vec<Finished<u32>> = (0..7u32)
        .map(|i| match i {
            3 => Finished::empty(3, 5),
            _ => {
                let own = target(i as usize % 3, &i);
                Finished::new(i, 0.1 + f64::from(i) * 0.3, own, 1 + i % 4)
            }
        })
        .collect();
    let mut values = Vec::new();
    for weights in ReuseWeights::ALL {
        let mut reuse = Reuse::new(weights);
        for seed in 0..8 {
            let c = reuse.combine(&inputs, 1, |d, y| target(d % 3, y), &mut rng(seed));
            values.push((
                c.selected.unwrap(),
                c.reservoir.contribution_weight().to_bits(),
            ));
        }
    }
    assert_eq!(values, REUSE);
}
/// Constant, z, balance and pairwise, eight seeds each.
const REUSE: [(usize, u64); 32] = [
    (6, 4603235146185439738),
    (6, 4603235146185439738),
    (6, 4603235146185439738),
    (4, 4607738745812810234),
    (6, 4603235146185439738),
    (6, 4603235146185439738),
    (6, 4603235146185439738),
    (4, 4607738745812810234),
    (5, 4609847048579544951),
    (5, 4609847048579544951),
    (6, 4603235146185439738),
    (1, 4603235146185439738),
    (5, 4609847048579544951),
    (6, 4603235146185439738),
    (6, 4603235146185439738),
    (1, 4603235146185439738),
    (6, 4602489266745934236),
    (5, 4604053650763961961),
    (5, 4604053650763961961),
    (1, 4602489266745934236),
    (5, 4604053650763961961),
    (6, 4602489266745934236),
    (6, 4602489266745934236),
    (1, 4602489266745934236),
    (6, 4602692325626111755),
    (6, 4602692325626111755),
    (6, 4602692325626111755),
    (4, 4607195925253482251),
    (6, 4602692325626111755),
    (6, 4602692325626111755),
    (6, 4602692325626111755),
    (4, 4607195925253482251),
];

/// The first outputs of `keyed(0, 0)`, `keyed(7, 1)` and `keyed(7, 2⁴⁰)`.
const PINNED_KEYED: [u64; 3] = [
    5_987_356_902_031_041_503,
    11_416_515_446_923_121_803,
    12_567_809_470_381_122_604,
];

/// `stream::keyed`: the first outputs of three keyed streams. A change to
/// the map from (seed, key) to the state changes every keyed program.
#[test]
fn keyed_stream_values() {
    let firsts: Vec<u64> = [(0u64, 0u64), (7, 1), (7, 1 << 40)]
        .into_iter()
        .map(|(seed, key)| ris::stream::keyed(seed, key).next_u64())
        .collect();
    assert_eq!(firsts, PINNED_KEYED);
}
