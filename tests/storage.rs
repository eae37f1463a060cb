//! The serialised forms (the `serde` feature): a state written and read
//! back is the same state, continues with the same numbers, and a state
//! the library could not have made is refused with a message naming what
//! is wrong.
//!
//! Run with `cargo test --release --features serde,bytemuck --test storage`.
//!
//! Statistical thresholds (the law across serialisation): every law check
//! fails at p < 1e-6 (`common::ALPHA`), and each `goodness_of_fit` call is
//! two tests (the pooled chi-square and the exact tail test of rare
//! cells). One call for `Reservoir`, one per slot for `MultiReservoir<_, 4>`
//! (4) and `DynMultiReservoir` with 3 draws (3): 8 calls, 16 tests, so the
//! Bonferroni bound on a false alarm in a run is 1.6e-5. At `TRIALS` =
//! 20 000 a total-variation distance of 0.04 from the law is detected with
//! power above 0.99 (`law_power_holds`, computed). The seeds are fixed, so
//! a run is deterministic.

mod common;

use common::{ALPHA, chi_square_power, counts, goodness_of_fit, probabilities};
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::batch::Moments;
use ris::{DynMultiReservoir, MultiReservoir, Reservoir};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// JSON text of a value, and the value read back.
fn round_trip<T: Serialize + DeserializeOwned>(value: &T) -> T {
    let text = serde_json::to_string(value).expect("serialises");
    serde_json::from_str(&text).expect("reads back")
}

/// The error message of reading `text` as a `T`.
fn refused<T: DeserializeOwned + std::fmt::Debug>(text: &str) -> String {
    serde_json::from_str::<T>(text).expect_err(text).to_string()
}

/// Moments read back are the moments written, bit for bit, and merge with
/// others exactly as the originals do, for scalar and vector values.
#[test]
fn moments_round_trip_and_merge_the_same() {
    let mut a = Moments::new();
    let mut b = Moments::new();
    for i in 0..50 {
        a.add(f64::from(i).sin());
        b.add(f64::from(i).cos() * 3.0);
    }
    let back = round_trip(&a);
    assert_eq!(back, a);
    assert_eq!(back.merge(b), a.merge(b));
    let mut rgb = Moments::<[f64; 3]>::empty();
    rgb.add([1.0, 2.0, 0.5]);
    rgb.add([3.0, -1.0, 0.25]);
    assert_eq!(round_trip(&rgb), rgb);
    assert_eq!(round_trip(&Moments::new()), Moments::new());
}

/// A negative sum of squares, a count past 2^53 and a mean without values
/// are refused, each naming the field.
#[test]
fn impossible_moments_are_refused() {
    for (text, says) in [
        (
            r#"{"count":3,"mean":1.0,"squares":-0.5}"#,
            "negative sum of squares",
        ),
        (
            r#"{"count":9007199254740993,"mean":1.0,"squares":0.5}"#,
            "count beyond 2^53",
        ),
        (r#"{"count":0,"mean":1.0,"squares":0.0}"#, "no values"),
    ] {
        let message = refused::<Moments>(text);
        assert!(message.contains(says), "{text}: {message}");
    }
}

/// The postcard bytes of a value, and the value read back.
fn round_trip_postcard<T: Serialize + DeserializeOwned>(value: &T) -> T {
    let bytes = postcard::to_allocvec(value).expect("serialises");
    postcard::from_bytes(&bytes).expect("reads back")
}

/// The three reservoirs over `u32` samples, behind one interface, so that
/// one test covers each.
trait Draws: Clone + PartialEq + std::fmt::Debug + Serialize + DeserializeOwned {
    /// An empty reservoir (`DynMultiReservoir` with 3 draws).
    fn empty() -> Self;
    fn push(&mut self, x: u32, w: f64, rng: &mut Xoshiro256PlusPlus);
    fn extend(&mut self, xs: &[u32], ws: &[f64], rng: &mut Xoshiro256PlusPlus);
    fn merge(&mut self, other: Self, rng: &mut Xoshiro256PlusPlus);
    /// The selected samples in slot order, none when empty.
    fn picks(&self) -> Vec<u32>;
    /// Each slot's `w_y / Σw`, as bits.
    fn probability_bits(&self) -> Vec<u64>;
    fn weight_sum(&self) -> f64;
}

impl Draws for Reservoir<u32> {
    fn empty() -> Self {
        Reservoir::new()
    }
    fn push(&mut self, x: u32, w: f64, rng: &mut Xoshiro256PlusPlus) {
        Reservoir::push(self, x, w, rng);
    }
    fn extend(&mut self, xs: &[u32], ws: &[f64], rng: &mut Xoshiro256PlusPlus) {
        Reservoir::extend(self, xs, ws, rng);
    }
    fn merge(&mut self, other: Self, rng: &mut Xoshiro256PlusPlus) {
        Reservoir::merge(self, other, rng);
    }
    fn picks(&self) -> Vec<u32> {
        self.sample().copied().into_iter().collect()
    }
    fn probability_bits(&self) -> Vec<u64> {
        vec![self.sample_probability().to_bits()]
    }
    fn weight_sum(&self) -> f64 {
        Reservoir::weight_sum(self)
    }
}

impl Draws for MultiReservoir<u32, 4> {
    fn empty() -> Self {
        MultiReservoir::new()
    }
    fn push(&mut self, x: u32, w: f64, rng: &mut Xoshiro256PlusPlus) {
        MultiReservoir::push(self, x, w, rng);
    }
    fn extend(&mut self, xs: &[u32], ws: &[f64], rng: &mut Xoshiro256PlusPlus) {
        MultiReservoir::extend(self, xs, ws, rng);
    }
    fn merge(&mut self, other: Self, rng: &mut Xoshiro256PlusPlus) {
        MultiReservoir::merge(self, other, rng);
    }
    fn picks(&self) -> Vec<u32> {
        self.samples().copied().collect()
    }
    fn probability_bits(&self) -> Vec<u64> {
        (0..4)
            .map(|k| self.sample_probability(k).to_bits())
            .collect()
    }
    fn weight_sum(&self) -> f64 {
        MultiReservoir::weight_sum(self)
    }
}

impl Draws for DynMultiReservoir<u32> {
    fn empty() -> Self {
        DynMultiReservoir::new(3)
    }
    fn push(&mut self, x: u32, w: f64, rng: &mut Xoshiro256PlusPlus) {
        DynMultiReservoir::push(self, x, w, rng);
    }
    fn extend(&mut self, xs: &[u32], ws: &[f64], rng: &mut Xoshiro256PlusPlus) {
        DynMultiReservoir::extend(self, xs, ws, rng);
    }
    fn merge(&mut self, other: Self, rng: &mut Xoshiro256PlusPlus) {
        DynMultiReservoir::merge(self, other, rng);
    }
    fn picks(&self) -> Vec<u32> {
        self.samples().copied().collect()
    }
    fn probability_bits(&self) -> Vec<u64> {
        (0..self.draws())
            .map(|k| self.sample_probability(k).to_bits())
            .collect()
    }
    fn weight_sum(&self) -> f64 {
        DynMultiReservoir::weight_sum(self)
    }
}

/// Pushes `ws` with samples `first, first + 1, …`.
fn push_all<D: Draws>(d: &mut D, first: u32, ws: &[f64], rng: &mut Xoshiro256PlusPlus) {
    for (i, &w) in ws.iter().enumerate() {
        d.push(first + i as u32, w, rng);
    }
}

/// States that reach every form of the engine's state: empty; only zero
/// and invalid weights; the direct coins of the first candidates (K ≥ 2);
/// a drawn threshold; a deferred one (a short slice into an empty
/// reservoir); a sum rescaled past 2^960 (scale 2⁻⁶⁴); and a merge.
fn states<D: Draws>(rng: &mut Xoshiro256PlusPlus) -> Vec<D> {
    let ramp: Vec<f64> = (0..1000).map(|i| f64::from(i % 7) * 0.5).collect();
    let xs: Vec<u32> = (0..100).collect();
    let mut states = vec![D::empty()];
    let mut invalid = D::empty();
    push_all(&mut invalid, 0, &[0.0, f64::NAN, -1.0, 0.0], rng);
    states.push(invalid);
    let mut few = D::empty();
    push_all(&mut few, 0, &[0.0, 1.0, 2.5], rng);
    states.push(few);
    let mut many = D::empty();
    push_all(&mut many, 0, &ramp, rng);
    states.push(many.clone());
    let mut slice = D::empty();
    slice.extend(&xs, &ramp[..100], rng);
    states.push(slice.clone());
    let mut huge = D::empty();
    push_all(&mut huge, 0, &[1e300, f64::MAX, 3e300, 1.0], rng);
    assert!(huge.weight_sum() > 2f64.powi(960));
    states.push(huge.clone());
    let mut merged = many;
    merged.merge(slice, rng);
    merged.merge(huge, rng);
    states.push(merged);
    states
}

/// A reservoir read back from JSON or postcard is equal to the one
/// written, and pushing, extending and merging both with equal streams
/// keeps them equal bit for bit (samples, weight sums, probabilities)
/// and leaves the streams at the same next output, for every form of the
/// state ([`states`]).
fn continues_the_same<D: Draws>() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5e7d);
    let later: Vec<f64> = (0..300).map(|i| f64::from((i * 37) % 11) * 0.25).collect();
    let xs: Vec<u32> = (1000..1300).collect();
    let states = states::<D>(&mut rng);
    // The states reach every form of what decides the next candidate
    // (direct coins after a weight only for K ≥ 2; every empty state has
    // them at 0) and a rescaled sum.
    let forms: Vec<serde_json::Value> = states
        .iter()
        .map(|d| serde_json::to_value(d).unwrap())
        .collect();
    let multi = D::empty().probability_bits().len() > 1;
    for kind in ["direct", "deferred", "threshold"] {
        let reached = forms
            .iter()
            .any(|f| f["next"][kind]["at"].as_f64().is_some_and(|at| at > 0.0));
        assert_eq!(reached, kind != "direct" || multi, "{kind}");
    }
    assert!(forms.iter().any(|f| f["sum"]["scale"] != 1.0), "rescaled");
    for (n, original) in states.into_iter().enumerate() {
        for (form, back) in [
            ("json", round_trip(&original)),
            ("postcard", round_trip_postcard(&original)),
        ] {
            assert_eq!(back, original, "state {n}, {form}");
            let (mut a, mut b) = (original.clone(), back);
            let seed = 17 * n as u64;
            let mut ra = Xoshiro256PlusPlus::seed_from_u64(seed);
            let mut rb = Xoshiro256PlusPlus::seed_from_u64(seed);
            let mut other = D::empty();
            push_all(&mut other, 5000, &later[..40], &mut ra.clone());
            let steps: [&dyn Fn(&mut D, &mut Xoshiro256PlusPlus); 4] = [
                &|d, r| push_all(d, 2000, &later[..150], r),
                &|d, r| d.extend(&xs, &later, r),
                &|d, r| d.merge(other.clone(), r),
                &|d, r| push_all(d, 3000, &later[150..], r),
            ];
            for (s, step) in steps.iter().enumerate() {
                step(&mut a, &mut ra);
                step(&mut b, &mut rb);
                let at = format!("state {n}, {form}, step {s}");
                assert_eq!(a, b, "{at}");
                assert_eq!(a.picks(), b.picks(), "{at}");
                assert_eq!(a.weight_sum().to_bits(), b.weight_sum().to_bits(), "{at}");
                assert_eq!(a.probability_bits(), b.probability_bits(), "{at}");
            }
            assert_eq!(ra.next_u64(), rb.next_u64(), "state {n}, {form}");
        }
    }
}

/// `Reservoir`: read back, it continues with the same numbers.
#[test]
fn reservoir_continues_the_same_after_a_round_trip() {
    continues_the_same::<Reservoir<u32>>();
}

/// `MultiReservoir<_, 4>`: read back, it continues with the same numbers.
#[test]
fn multi_reservoir_continues_the_same_after_a_round_trip() {
    continues_the_same::<MultiReservoir<u32, 4>>();
}

/// `DynMultiReservoir`: read back, it continues with the same numbers.
#[test]
fn dyn_multi_reservoir_continues_the_same_after_a_round_trip() {
    continues_the_same::<DynMultiReservoir<u32>>();
}

/// A `Reservoir<u32>` in postcard is 58 bytes at most (a tag and a
/// varint for the sample, eight bytes for its weight, 24 for the sum, a
/// tag and 16 bytes for the threshold, two varint counts), and a
/// `MultiReservoir<u32, 4>` about four times the slot part more; JSON
/// takes several times as much.
#[test]
fn postcard_is_compact() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut r = Reservoir::new();
    for i in 0..1000u32 {
        r.push(i, 1.0, &mut rng);
    }
    let bytes = postcard::to_allocvec(&r).unwrap();
    let json = serde_json::to_string(&r).unwrap();
    println!(
        "Reservoir<u32>: {} bytes in postcard, {} in JSON",
        bytes.len(),
        json.len()
    );
    assert!(bytes.len() <= 58, "{} bytes", bytes.len());
    assert!(json.len() > 2 * bytes.len(), "{json}");
    let mut m = MultiReservoir::<u32, 4>::new();
    for i in 0..1000u32 {
        m.push(i, 1.0, &mut rng);
    }
    let multi = postcard::to_allocvec(&m).unwrap().len();
    println!("MultiReservoir<u32, 4>: {multi} bytes in postcard");
    assert!(multi <= 58 + 1 + 3 * 16 + 4 * 2, "{multi} bytes");
}
