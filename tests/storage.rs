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
//! (4) and `DynMultiReservoir` with 3 draws (3), over two weight vectors
//! (`ORDINARY` and `HUGE`): 16 calls, 32 tests, so the Bonferroni bound on
//! a false alarm in a run is 3.2e-5. At `TRIALS` = 20 000 a
//! total-variation distance of 0.04 from the law is detected with power
//! above 0.99 (`law_power_holds`, computed).
//!
//! The law of one process, with reservoirs sent as postcard bytes at every
//! boundary of a merge tree (`PAIR_TRIALS` = 60 000 trials): for
//! `Reservoir`, one two-sample call per weight vector (2 calls); for
//! `MultiReservoir<_, 4>`, per neighbouring pair of slots (3) a two-sample
//! call against one process and a goodness of fit to the product law
//! (12 calls); for `DynMultiReservoir` with 3 draws, 2 pairs (8 calls).
//! Each call is two tests: 44 tests. With the 32 above, 76 tests, so the
//! Bonferroni bound on a false alarm in a run is 7.6e-5. A pair's law at
//! total-variation distance 0.04 is detected with power above 0.99 by
//! either test (`pair_law_power_holds`, computed). The seeds are fixed, so
//! a run is deterministic.

mod common;

use common::{ALPHA, chi_square_power, counts, goodness_of_fit, probabilities};
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::batch::Moments;
use ris::reuse::{Finished, Packed32};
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

/// One step of a continued stream.
type Step<'a, D> = dyn Fn(&mut D, &mut Xoshiro256PlusPlus) + 'a;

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
            let steps: [&Step<'_, D>; 4] = [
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

/// One change to a stored form, applied once.
type Edit = Box<dyn FnOnce(&mut serde_json::Value)>;

/// One change to a stored form, applied to several types.
type EditAgain = Box<dyn Fn(&mut serde_json::Value)>;

/// The message of reading `value`, with `edit` applied, as a `D`.
fn refused_edit<D: DeserializeOwned + std::fmt::Debug>(
    value: &serde_json::Value,
    edit: impl FnOnce(&mut serde_json::Value),
) -> String {
    let mut value = value.clone();
    edit(&mut value);
    refused::<D>(&value.to_string())
}

/// A `Reservoir` that holds a sample, with a drawn threshold, as JSON.
fn filled_reservoir() -> (Reservoir<u32>, serde_json::Value) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut r = Reservoir::new();
    push_all(&mut r, 0, &[1.0, 2.0, 0.5, f64::NAN, 3.0], &mut rng);
    let value = serde_json::to_value(&r).unwrap();
    assert!(value["next"]["threshold"]["root"].is_f64(), "{value}");
    (r, value)
}

/// A `Reservoir` state the engine could not have made is refused, with a
/// message naming the field: a negative weight, a sample without weight
/// and a weight without sample; a negative `hi`, a compensation larger
/// than `hi`, a sum past 2^960; scales that are not 2^(−64 n) in the
/// normal range; roots outside (0, 1], a negative threshold sum, direct
/// decisions of one slot after a weight; more invalid candidates than
/// candidates, a positive sum without valid candidate, without sample,
/// and a sample without sum.
#[test]
fn impossible_reservoirs_are_refused() {
    use serde_json::{Value, json};
    let (_, value) = filled_reservoir();
    let candidates = value["candidates"].as_u64().unwrap();
    let cases: Vec<(&str, Edit)> = vec![
        ("weight: negative", Box::new(|v| v["weight"] = json!(-1.0))),
        (
            "a sample without weight",
            Box::new(|v| v["weight"] = json!(0.0)),
        ),
        (
            "a weight without sample",
            Box::new(|v| v["sample"] = Value::Null),
        ),
        ("sum.hi", Box::new(|v| v["sum"]["hi"] = json!(-1.0))),
        (
            "sum: beyond 2^960",
            Box::new(|v| v["sum"]["hi"] = json!(2f64.powi(961))),
        ),
        ("sum.lo", Box::new(|v| v["sum"]["lo"] = json!(1e10))),
        ("sum.scale", Box::new(|v| v["sum"]["scale"] = json!(0.75))),
        ("sum.scale", Box::new(|v| v["sum"]["scale"] = json!(2.0))),
        (
            "sum.scale",
            Box::new(|v| v["sum"]["scale"] = json!(2f64.powi(-32))),
        ),
        ("sum.scale", Box::new(|v| v["sum"]["scale"] = json!(0.0))),
        // 2^(−64·16) is a step of the rescaling, but subnormal.
        (
            "sum.scale",
            Box::new(|v| v["sum"]["scale"] = json!(2f64.powi(-1024))),
        ),
        (
            "next.root",
            Box::new(|v| v["next"]["threshold"]["root"] = json!(1.5)),
        ),
        (
            "next.root",
            Box::new(|v| v["next"]["threshold"]["root"] = json!(0.0)),
        ),
        (
            "next.root",
            Box::new(|v| v["next"]["threshold"]["root"] = json!(-0.5)),
        ),
        (
            "next.at",
            Box::new(|v| v["next"]["threshold"]["at"] = json!(-1.0)),
        ),
        (
            "direct decisions of one slot",
            Box::new(|v| v["next"] = json!({"direct": {"at": 3.0}})),
        ),
        (
            "more invalid candidates than candidates",
            Box::new(move |v| v["invalid"] = json!(candidates + 1)),
        ),
        (
            "no valid candidate",
            Box::new(move |v| v["invalid"] = json!(candidates)),
        ),
        (
            "a sample, but no weight in the sum",
            Box::new(|v| v["sum"] = json!({"hi": 0.0, "lo": 0.0, "scale": 1.0})),
        ),
    ];
    for (says, edit) in cases {
        let message = refused_edit::<Reservoir<u32>>(&value, edit);
        assert!(message.contains("Reservoir: "), "{message}");
        assert!(message.contains(says), "{says}: {message}");
    }
    // An empty reservoir with a positive sum.
    let empty = serde_json::to_value(Reservoir::<u32>::new()).unwrap();
    let message = refused_edit::<Reservoir<u32>>(&empty, |v| v["sum"]["hi"] = json!(1.0));
    assert!(message.contains("positive, but no sample"), "{message}");
}

/// `Reservoir<u32>`'s postcard form, written field by field, to reach
/// the values JSON cannot hold (NaN and infinities).
#[derive(Serialize, Clone)]
struct RawReservoir {
    sample: Option<u32>,
    weight: f64,
    sum: (f64, f64, f64),
    next: RawNext,
    candidates: u64,
    invalid: u64,
}

#[derive(Serialize, Clone)]
#[allow(dead_code)] // the variants before `Threshold` give it its tag
enum RawNext {
    Direct { at: f64 },
    Deferred { at: f64 },
    Threshold { at: f64, root: f64 },
}

/// Non-finite weights, sums, threshold sums and roots are refused (in
/// postcard, which holds them, where JSON cannot); the same bytes with
/// finite values read back as the reservoir they were taken from, so each
/// refusal is of the one field changed. (postcard's error keeps no
/// message: the messages of the same checks are shown through JSON by
/// `impossible_reservoirs_are_refused`.)
#[test]
fn non_finite_values_are_refused() {
    let (r, value) = filled_reservoir();
    let f = |path: &str| value.pointer(path).unwrap().as_f64().unwrap();
    let raw = RawReservoir {
        sample: Some(value["sample"].as_u64().unwrap() as u32),
        weight: f("/weight"),
        sum: (f("/sum/hi"), f("/sum/lo"), f("/sum/scale")),
        next: RawNext::Threshold {
            at: f("/next/threshold/at"),
            root: f("/next/threshold/root"),
        },
        candidates: value["candidates"].as_u64().unwrap(),
        invalid: value["invalid"].as_u64().unwrap(),
    };
    let read = |raw: &RawReservoir| {
        postcard::from_bytes::<Reservoir<u32>>(&postcard::to_allocvec(raw).unwrap())
    };
    assert_eq!(read(&raw).unwrap(), r);
    assert_eq!(
        postcard::to_allocvec(&raw).unwrap(),
        postcard::to_allocvec(&r).unwrap()
    );
    let (at, root) = (f("/next/threshold/at"), f("/next/threshold/root"));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut cases = vec![("weight", raw.clone()); 5];
        cases[0].1.weight = bad;
        cases[1] = ("sum.hi", raw.clone());
        cases[1].1.sum.0 = bad;
        cases[2] = ("sum.lo", raw.clone());
        cases[2].1.sum.1 = bad;
        cases[3] = ("next.root", raw.clone());
        cases[3].1.next = RawNext::Threshold { at, root: bad };
        cases[4] = ("next.at", raw.clone());
        cases[4].1.next = RawNext::Threshold { at: bad, root };
        for (says, case) in cases {
            let error = read(&case).expect_err(says);
            assert!(
                matches!(error, postcard::Error::SerdeDeCustom),
                "{says}: {error:?}"
            );
        }
    }
}

/// A `MultiReservoir<_, 4>` over a few candidates, and its JSON.
fn filled_multi() -> serde_json::Value {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
    let mut m = MultiReservoir::<u32, 4>::new();
    push_all(
        &mut m,
        0,
        &(0..50).map(f64::from).collect::<Vec<_>>(),
        &mut rng,
    );
    serde_json::to_value(&m).unwrap()
}

/// A multi-draw state the engine could not have made is refused, naming
/// the field: slot orders that are not a permutation, an empty slot's
/// order other than 0, some slots filled and some empty, a slot's
/// negative weight or weight without sample, a different number of slots
/// than K (fewer or more), no slots for `DynMultiReservoir`, and the
/// engine's own checks (a scale) under each type's name.
#[test]
fn impossible_multi_reservoirs_are_refused() {
    use serde_json::{Value, json};
    let value = filled_multi();
    let cases: Vec<(&str, EditAgain)> = vec![
        (
            "order: not a permutation",
            Box::new(|v| v["slots"][1]["order"] = v["slots"][0]["order"].clone()),
        ),
        (
            "order: not a permutation",
            Box::new(|v| v["slots"][2]["order"] = json!(4)),
        ),
        (
            "some filled and some empty",
            Box::new(|v| v["slots"][2]["sample"] = Value::Null),
        ),
        (
            "weight: negative",
            Box::new(|v| v["slots"][3]["weight"] = json!(-2.0)),
        ),
        (
            "a sample without weight",
            Box::new(|v| v["slots"][0]["weight"] = json!(0.0)),
        ),
        ("sum.scale", Box::new(|v| v["sum"]["scale"] = json!(3.0))),
    ];
    for (says, edit) in &cases {
        for name in ["MultiReservoir", "DynMultiReservoir"] {
            let message = if name == "MultiReservoir" {
                refused_edit::<MultiReservoir<u32, 4>>(&value, edit)
            } else {
                refused_edit::<DynMultiReservoir<u32>>(&value, edit)
            };
            assert!(message.contains(&format!("{name}: ")), "{message}");
            assert!(message.contains(says), "{says}: {message}");
        }
    }
    let message = refused_edit::<MultiReservoir<u32, 4>>(&value, |v| {
        v["slots"].as_array_mut().unwrap().pop();
    });
    assert!(
        message.contains("slots: 3 stored, but this type has K = 4"),
        "{message}"
    );
    let message = refused::<MultiReservoir<u32, 5>>(&value.to_string());
    assert!(
        message.contains("slots: 4 stored, but this type has K = 5"),
        "{message}"
    );
    let message = refused_edit::<DynMultiReservoir<u32>>(&value, |v| v["slots"] = json!([]));
    assert!(message.contains("slots: none"), "{message}");
    // An empty reservoir: new slots' entries are 0, and none has a weight.
    let empty = serde_json::to_value(MultiReservoir::<u32, 4>::new()).unwrap();
    let message =
        refused_edit::<MultiReservoir<u32, 4>>(&empty, |v| v["slots"][1]["order"] = json!(1));
    assert!(
        message.contains("an empty slot's entry is not 0"),
        "{message}"
    );
    let message =
        refused_edit::<MultiReservoir<u32, 4>>(&empty, |v| v["slots"][1]["weight"] = json!(1.0));
    assert!(message.contains("a weight without sample"), "{message}");
    // The unedited forms read back.
    assert!(serde_json::from_value::<DynMultiReservoir<u32>>(value).is_ok());
    assert!(serde_json::from_value::<MultiReservoir<u32, 4>>(empty).is_ok());
}

/// Trials of each law check.
const TRIALS: usize = 20_000;

/// Ordinary weights: uneven, with a zero, a NaN and a negative one
/// (weight 0, never selected), a heavy one and a tiny one.
const ORDINARY: [f64; 11] = [
    0.5,
    3.0,
    0.0,
    1.25,
    f64::NAN,
    6.0,
    2.0,
    1e-8,
    -1.0,
    0.75,
    2.5,
];

/// Weights about 2^960 (9.75e288), where the sum rescales: a part of
/// one weight below it keeps scale 1, a part whose sum passes it scale
/// 2⁻⁶⁴, so that parts of comparable weight and different scales merge
/// (and the lone 1.0, probability about 1e-289, is never selected).
const HUGE: [f64; 10] = [
    4e288, 9e288, 0.0, 2e289, 1.0, 6e288, 3e288, 1.2e289, 5e288, 8e288,
];

/// `d` written and read back, in JSON or postcard by a coin.
fn through<D: Draws>(d: D, rng: &mut Xoshiro256PlusPlus) -> D {
    if rng.random_bool(0.5) {
        round_trip(&d)
    } else {
        round_trip_postcard(&d)
    }
}

/// The selected samples (slot order) of `trials` trials: each splits
/// `weights` into 2 to 8 contiguous parts (some may be empty), builds a
/// reservoir over each (by pushes or `extend`, by a coin), sends it
/// through `send` (written and read back), then merges them in a random
/// binary tree (two of the remaining reservoirs at a time), sending each
/// merge through `send` too.
fn merged_picks<D: Draws>(
    weights: &[f64],
    seed: u64,
    trials: usize,
    send: fn(D, &mut Xoshiro256PlusPlus) -> D,
) -> Vec<Vec<u32>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let n = weights.len();
    let xs: Vec<u32> = (0..n as u32).collect();
    (0..trials)
        .map(|_| {
            let parts = rng.random_range(2..=8);
            let mut cuts: Vec<usize> = (1..parts).map(|_| rng.random_range(0..=n)).collect();
            cuts.push(0);
            cuts.push(n);
            cuts.sort_unstable();
            let mut pool: Vec<D> = cuts
                .windows(2)
                .map(|ab| {
                    let (a, b) = (ab[0], ab[1]);
                    let mut d = D::empty();
                    if rng.random_bool(0.5) {
                        d.extend(&xs[a..b], &weights[a..b], &mut rng);
                    } else {
                        push_all(&mut d, a as u32, &weights[a..b], &mut rng);
                    }
                    send(d, &mut rng)
                })
                .collect();
            while pool.len() > 1 {
                let j = rng.random_range(1..pool.len());
                let i = rng.random_range(0..j);
                let right = pool.remove(j);
                pool[i].merge(right, &mut rng);
                let merged = pool.swap_remove(i);
                pool.push(send(merged, &mut rng));
            }
            pool[0].picks()
        })
        .collect()
}

/// Per slot, the selection counts of [`merged_picks`] through JSON or
/// postcard by a coin ([`through`]).
fn across_serialisation<D: Draws>(weights: &[f64], seed: u64) -> Vec<Vec<u64>> {
    let picks = merged_picks::<D>(weights, seed, TRIALS, through);
    let slots = D::empty().probability_bits().len();
    (0..slots)
        .map(|k| {
            counts(weights.len(), TRIALS, |t| {
                picks[t].get(k).map(|&x| x as usize)
            })
        })
        .collect()
}

/// The law `w_i / Σw` (invalid weights as 0) in every slot of reservoirs built over
/// parts of `weights`, serialised, read back and merged in random trees.
fn law_across_serialisation<D: Draws>(seed: u64) {
    for (name, weights) in [("ordinary", &ORDINARY[..]), ("huge", &HUGE[..])] {
        let law = probabilities(&valid(weights));
        for (slot, observed) in across_serialisation::<D>(weights, seed).iter().enumerate() {
            let p = goodness_of_fit(observed, &law);
            assert!(p > ALPHA, "{name}, slot {slot}: p = {p:e}, {observed:?}");
        }
    }
}

/// `Reservoir`: the law `w_i / Σw` across serialisation and merge trees.
#[test]
fn reservoir_law_across_serialisation() {
    law_across_serialisation::<Reservoir<u32>>(0x1a);
}

/// `MultiReservoir<_, 4>`: the law `w_i / Σw` in each slot across
/// serialisation and merge trees.
#[test]
fn multi_reservoir_law_across_serialisation() {
    law_across_serialisation::<MultiReservoir<u32, 4>>(0x2b);
}

/// `DynMultiReservoir` with 3 draws: the law `w_i / Σw` in each slot
/// across serialisation and merge trees.
#[test]
fn dyn_multi_reservoir_law_across_serialisation() {
    law_across_serialisation::<DynMultiReservoir<u32>>(0x3c);
}

/// The power stated in the file's doc, computed: at α = 1e-6 and
/// `TRIALS`, a total-variation distance of 0.04 (noncentrality
/// 4·TRIALS·0.04² = 128) is detected with power above 0.99 at 10
/// degrees of freedom (`ORDINARY`'s 11 cells, the most these checks
/// have; fewer degrees of freedom have more power).
#[test]
fn law_power_holds() {
    let lambda = 4.0 * TRIALS as f64 * 0.04f64.powi(2);
    assert!(chi_square_power(10, ALPHA, lambda) > 0.99);
}

/// `w` with the invalid weights (NaN, negative) as 0: the law the
/// library's policy gives.
fn valid(weights: &[f64]) -> Vec<f64> {
    weights
        .iter()
        .map(|&w| if w.is_finite() && w >= 0.0 { w } else { 0.0 })
        .collect()
}

/// Trials of each test of the law of one process: more than `TRIALS`,
/// for the power of the two-sample test on pairs ([`pair_law_power_holds`]).
const PAIR_TRIALS: usize = 60_000;

/// The selected samples of `PAIR_TRIALS` reservoirs each built in one process
/// over all of `weights` by one `extend`, never serialised.
fn one_process_picks<D: Draws>(weights: &[f64], seed: u64) -> Vec<Vec<u32>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let xs: Vec<u32> = (0..weights.len() as u32).collect();
    (0..PAIR_TRIALS)
        .map(|_| {
            let mut d = D::empty();
            d.extend(&xs, weights, &mut rng);
            d.picks()
        })
        .collect()
}

/// The counts of the pair of samples in slots `(a, b)`, cell `x · n + y`
/// for samples `x` and `y` of `n`.
fn pair_counts(picks: &[Vec<u32>], n: usize, (a, b): (usize, usize)) -> Vec<u64> {
    counts(n * n, picks.len(), |t| {
        let p = &picks[t];
        Some(*p.get(a)? as usize * n + *p.get(b)? as usize)
    })
}

/// One set of cells of the law of one process: its name, its law, and the
/// counts of the sent picks and of the picks of one process.
type JointCells = (String, Vec<f64>, Vec<u64>, Vec<u64>);

/// The cells of the law of one process: the sample of a single slot for
/// `Reservoir`, and each pair of neighbouring slots `(k, k + 1)` for the
/// multi-draw reservoirs, with its law (`w_x w_y / (Σw)²`, the draws being
/// independent) and the counts of both sets of picks.
fn joint_cells(
    picks: &[Vec<u32>],
    reference: &[Vec<u32>],
    law: &[f64],
    slots: usize,
) -> Vec<JointCells> {
    let n = law.len();
    if slots == 1 {
        let single =
            |picks: &[Vec<u32>]| counts(n, picks.len(), |t| picks[t].first().map(|&x| x as usize));
        return vec![(
            "slot 0".into(),
            law.to_vec(),
            single(picks),
            single(reference),
        )];
    }
    let product: Vec<f64> = law
        .iter()
        .flat_map(|p| law.iter().map(move |q| p * q))
        .collect();
    (0..slots - 1)
        .map(|k| {
            (
                format!("slots ({k}, {})", k + 1),
                product.clone(),
                pair_counts(picks, n, (k, k + 1)),
                pair_counts(reference, n, (k, k + 1)),
            )
        })
        .collect()
}

/// Sent as postcard bytes (the compact binary form) at every boundary of
/// a random merge tree, the reservoirs give the law of one process: for
/// `Reservoir` the two-sample chi-square of the merged picks against
/// picks of reservoirs built in one process over all the weights; for the
/// multi-draw reservoirs, the same two-sample test on each pair of
/// neighbouring slots and the goodness of fit of that pair to the product
/// law `w_x w_y / (Σw)²`, so that the draws are independent and not only
/// each of the right law.
fn joint_law_sent_as_postcard<D: Draws>(seed: u64) {
    let send: fn(D, &mut Xoshiro256PlusPlus) -> D = |d, _| round_trip_postcard(&d);
    for (name, weights) in [("ordinary", &ORDINARY[..]), ("huge", &HUGE[..])] {
        let law = probabilities(&valid(weights));
        let picks = merged_picks::<D>(weights, seed, PAIR_TRIALS, send);
        let reference = one_process_picks::<D>(weights, seed ^ 0x5eed);
        let slots = D::empty().probability_bits().len();
        for (cells, law, sent, local) in joint_cells(&picks, &reference, &law, slots) {
            let p = common::two_sample(&sent, &local, &law);
            assert!(p > ALPHA, "{name}, {cells}, against one process: p = {p:e}");
            if slots > 1 {
                let p = goodness_of_fit(&sent, &law);
                assert!(p > ALPHA, "{name}, {cells}, product law: p = {p:e}");
            }
        }
    }
}

/// `Reservoir` sent as postcard through merge trees: the law of one
/// process (two-sample chi-square).
#[test]
fn reservoir_sent_as_postcard_has_the_law_of_one_process() {
    joint_law_sent_as_postcard::<Reservoir<u32>>(0x4d);
}

/// `MultiReservoir<_, 4>` sent as postcard through merge trees: each pair
/// of neighbouring slots has the law of one process and the product law.
#[test]
fn multi_reservoir_sent_as_postcard_has_the_law_of_one_process() {
    joint_law_sent_as_postcard::<MultiReservoir<u32, 4>>(0x5e);
}

/// `DynMultiReservoir` with 3 draws sent as postcard through merge trees:
/// each pair of neighbouring slots has the law of one process and the
/// product law.
#[test]
fn dyn_multi_reservoir_sent_as_postcard_has_the_law_of_one_process() {
    joint_law_sent_as_postcard::<DynMultiReservoir<u32>>(0x6f);
}

/// The power of the tests of the law of one process, computed: at
/// α = 1e-6 and `PAIR_TRIALS`, a total-variation distance of 0.04 of a
/// pair's law (noncentrality at least 4·PAIR_TRIALS·0.04² = 384, since
/// (Σ|d|)² ≤ Σ d²/p) is detected with power above 0.99 by the goodness
/// of fit at 63 degrees of freedom (`ORDINARY`'s 8 × 8 positive cells,
/// the most these checks have), and by the two-sample test, whose
/// noncentrality with two equal samples is half that (192), also above
/// 0.99.
#[test]
fn pair_law_power_holds() {
    let lambda = 4.0 * PAIR_TRIALS as f64 * 0.04f64.powi(2);
    assert!(chi_square_power(63, ALPHA, lambda) > 0.99);
    assert!(chi_square_power(63, ALPHA, lambda / 2.0) > 0.99);
}

/// Reads `d` back from JSON and postcard and checks both equal it.
fn reads_back<D: Draws>(d: &D, at: &str) {
    assert_eq!(&round_trip(d), d, "json, {at}");
    assert_eq!(&round_trip_postcard(d), d, "postcard, {at}");
}

/// Every state reached by pushing `a` (every seventh weight NaN), then
/// extending by `b`, merging a reservoir over `b`, and pushing weights
/// near `f64::MAX`, from empty reservoirs made by `empty`.
fn every_state<D: Draws>(empty: impl Fn() -> D, a: &[f64], b: &[f64], seed: u64) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let xs: Vec<u32> = (0..b.len() as u32).collect();
    let mut d = empty();
    reads_back(&d, "empty");
    for (i, &w) in a.iter().enumerate() {
        let w = if i % 7 == 3 { f64::NAN } else { w };
        d.push(i as u32, w, &mut rng);
        reads_back(&d, &format!("push {i}"));
    }
    d.extend(&xs, b, &mut rng);
    reads_back(&d, "extend");
    let mut other = empty();
    other.extend(&xs, b, &mut rng);
    reads_back(&other, "other");
    d.merge(other, &mut rng);
    reads_back(&d, "merge");
    for i in 0..3 {
        d.push(i, f64::MAX, &mut rng);
        reads_back(&d, &format!("huge {i}"));
    }
}

proptest::proptest! {
    #![proptest_config(common::config(128))]

    /// No false refusal: every state that the engine makes from weights
    /// of any magnitude (zeros, subnormals, ties, a dominant one, NaN,
    /// sums past 2^960) is accepted on reading and reads back equal, for
    /// `Reservoir`, `MultiReservoir<_, 4>` and `DynMultiReservoir` with 3
    /// and with 70 draws (past the 64 of the coin and two-pass paths).
    #[test]
    fn every_state_made_reads_back(
        a in common::weights(40),
        b in common::weights(300),
        seed in proptest::prelude::any::<u64>(),
    ) {
        every_state(Reservoir::<u32>::new, &a, &b, seed);
        every_state(MultiReservoir::<u32, 4>::new, &a, &b, seed);
        every_state(|| DynMultiReservoir::<u32>::new(3), &a, &b, seed);
        every_state(|| DynMultiReservoir::<u32>::new(70), &a, &b, seed);
    }
}

/// Finished reservoirs read back are the ones written, in f32 and f64,
/// empty ones with their confidence and their stand-in; the stored form
/// names W, p̂, M and the sample.
#[test]
fn finished_reservoirs_round_trip() {
    let f = Finished::<u32, f32>::new(7, 0.375, 2.5, 33);
    assert_eq!(round_trip(&f), f);
    let text = serde_json::to_string(&f).unwrap();
    assert_eq!(
        text,
        r#"{"contribution_weight":0.375,"target":2.5,"confidence":33,"sample":7}"#
    );
    let g = Finished::<(u32, [f64; 2]), f64>::new((3, [0.25, 0.5]), 1e-300, 1e300, u32::MAX);
    assert_eq!(round_trip(&g), g);
    let empty = Finished::<u32, f32>::empty(u32::MAX, 12);
    let back = round_trip(&empty);
    assert_eq!((back.sample(), back.confidence()), (None, 12));
    // The stand-in survives too (equality ignores it; the packed form shows it).
    assert_eq!(Packed32::from(back).sample, u32::MAX);
}

/// A negative W, a W without a target (or a target without a W), and a W
/// beyond `f32`'s range read as `f32` are refused, each with its reason.
#[test]
fn impossible_finished_reservoirs_are_refused() {
    for (text, says) in [
        (
            r#"{"contribution_weight":-1.0,"target":2.0,"confidence":3,"sample":1}"#,
            "both be positive or both 0",
        ),
        (
            r#"{"contribution_weight":1.0,"target":0.0,"confidence":3,"sample":1}"#,
            "both be positive or both 0",
        ),
        (
            r#"{"contribution_weight":0.0,"target":5.0,"confidence":3,"sample":1}"#,
            "both be positive or both 0",
        ),
        (
            // serde_json itself refuses an f32 beyond its range.
            r#"{"contribution_weight":1e39,"target":2.0,"confidence":3,"sample":1}"#,
            "out of range",
        ),
        (
            r#"{"contribution_weight":1.0,"target":-0.5,"confidence":3,"sample":1}"#,
            "both be positive or both 0",
        ),
    ] {
        let message = refused::<Finished<u32, f32>>(text);
        assert!(message.contains(says), "{text}: {message}");
    }
}
