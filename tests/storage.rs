//! The serialised forms (the `serde` feature): a state written and read
//! back is the same state, continues with the same numbers, and a state
//! the library could not have made is refused with a message naming what
//! is wrong.
//!
//! Run with `cargo test --release --features serde,bytemuck --test storage`.

use ris::batch::Moments;
use ris::reuse::{Finished, Packed32};

/// JSON text of a value, and the value read back.
fn round_trip<T: serde::Serialize + serde::de::DeserializeOwned>(value: &T) -> T {
    let text = serde_json::to_string(value).expect("serialises");
    serde_json::from_str(&text).expect("reads back")
}

/// The error message of reading `text` as a `T`.
fn refused<T: serde::de::DeserializeOwned + std::fmt::Debug>(text: &str) -> String {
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
