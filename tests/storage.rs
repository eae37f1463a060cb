//! The serialised forms (the `serde` feature): a state written and read
//! back is the same state, continues with the same numbers, and a state
//! the library could not have made is refused with a message naming what
//! is wrong.
//!
//! Run with `cargo test --release --features serde,bytemuck --test storage`.

use ris::batch::Moments;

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
