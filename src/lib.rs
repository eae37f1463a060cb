//! Weighted reservoirs for resampled importance sampling (RIS), for
//! renderers and Monte Carlo integrators.
//!
//! RIS estimates `I = ∫ f` from M candidates `x_j` drawn from an
//! easy-to-sample source density `p`. Each candidate gets the weight
//! `w_j = g(x_j)/p(x_j)`, where `g` is an unnormalised target close to `f`;
//! one sample `y` is picked with probability `w_j / Σw`, and
//! `f(y) · W` with `W = Σw / (M · g(y))` estimates `I` without bias wherever
//! `g > 0` covers `f ≠ 0` (Talbot et al. 2005). With M = 1 it is plain
//! importance sampling. The textbook implementation stores the M
//! candidates and scans their CDF; this crate streams them through a
//! weighted reservoir instead, with the same law:
//!
//! - [`Reservoir`]: one draw, O(1) memory, one random number per
//!   acceptance (about `ln M`), or one caller uniform per call
//!   ([`Reservoir::push_with_uniform`]); weights in `f32` or `f64`
//!   ([`Weight`]); mergeable across streams;
//! - [`MultiReservoir`]: K independent draws with replacement from one pass,
//!   and [`DynMultiReservoir`] with K chosen at run time;
//! - [`reuse`]: finished reservoirs (sample, W, the target at the sample,
//!   confidence; 16 bytes for a `u32` sample in `f32`) and their
//!   combination across pixels and frames, one neighbour at a time
//!   ([`reuse::Combiner`]) or over a slice ([`reuse::Reuse`]), by
//!   generalised RIS with the MIS weights of ReSTIR (Bitterli et al. 2020;
//!   Lin et al. 2022);
//! - [`stream`]: random streams the caller controls: [`stream::keyed`]
//!   gives the stream of any key (a pixel, a frame) in O(1);
//! - [`cdf`]: the classic resamplers it is measured against.
//!
#![cfg_attr(
    feature = "estimators",
    doc = "With the `estimators` feature (a default one):

- [`Ris`] and [`ImportanceSampling`]: estimators over a [`Problem`],
  whose integrand is an `f64` or any [`Value`] (RGB, `[f64; N]`);
- [`StratifiedRis`] and [`MisRis`]: RIS with stratified candidates
  ([`stratified`]) and with candidates from several sources, multiple
  importance sampling ([`mis`]);
- [`Estimator`]: the trait they all implement, whose
  [`run`](Estimator::run) makes parallel batches ([`batch`]) with
  bit-identical results on any thread count;
- [`problems`]: integrals with known values."
)]
#![cfg_attr(
    feature = "tune",
    doc = "- [`tune`]: the speed–accuracy trade of M and K, measured on a problem."
)]
//!
//! # Value stability
//!
//! For a given seed and input, the samplers return the same values from
//! release to release: `tests/value_stability.rs` pins the exact outputs of
//! [`Reservoir`], [`MultiReservoir`], [`cdf::Cdf`], [`cdf::AliasTable`],
//! [`reuse::Reuse`], [`stream::keyed`] and the RIS estimates, and a change
//! to any of them is a breaking change, made only with a new major version
//! (a new minor one before 1.0) and said in the changelog
//! (`CHANGELOG.md`), as rand does for its distributions.
//!
//! # Features
//!
//! Without default features the crate is `#![no_std]` (it needs `core` and
//! `alloc`) and holds the sampling core: [`Reservoir`], [`MultiReservoir`],
//! [`reuse`], [`cdf`], [`stream`] and their errors. Its dependencies are
//! `rand`, `rand_xoshiro` and the pure-Rust `libm`, which computes every
//! `ln` and `exp` of the core in every build, so that the pinned values do
//! not depend on the platform.
//!
//! - `std`: links `std`.
//! - `estimators`: `Problem` and the estimators over it, `Summary`,
//!   `batch` and `problems`; implies `std`.
//! - `parallel` (default): batches on every core with `rayon`, with the
//!   same results bit for bit as on one thread; implies `estimators`.
//! - `tune` (default): the tuner `tune`; implies `estimators`.
//! - `serde`: `Serialize` and `Deserialize` for the reservoirs, the
//!   finished reservoirs and the summaries; reading refuses a state the
//!   library could not have made.
//! - `bytemuck`: `Pod` and `Zeroable` for [`reuse::Packed32`] and
//!   [`reuse::Packed64`].
//!
//! The `ris` command-line tool and its direct-lighting demonstration scene
//! are the repository's unpublished `ris-cli` package.
//!
//! # Example
//!
//! A pixel's reservoir over a light list, in the renderer's `f32`, from
//! the pixel's own keyed stream, finished into what the next frame and the
//! neighbours reuse:
//!
//! ```
//! use rand::RngExt;
//! use ris::Reservoir;
//! use ris::reuse::Finished;
//! use ris::stream::keyed;
//!
//! // Eight lights of powers 1..=8, picked uniformly (p = 1/8); the target
//! // is a light's power.
//! let target = |light: u32| (light + 1) as f32;
//! let (frame, pixel) = (3u64, 1027u64);
//! let mut rng = keyed(frame, pixel);
//! let (mut reservoir, mut g) = (Reservoir::new(), 0.0);
//! for _ in 0..16 {
//!     let light = rng.random_range(0..8u32);
//!     // Keep the target of the candidate the reservoir holds.
//!     if reservoir.push(light, target(light) * 8.0, &mut rng) {
//!         g = target(light);
//!     }
//! }
//! let finished: Finished<u32, f32> = Finished::from_reservoir(reservoir, g, u32::MAX);
//! let y = *finished.sample().unwrap();
//! // f(y) · W estimates the total power, 36, without bias.
//! let estimate = target(y) * finished.contribution_weight();
//! assert!(estimate > 0.0 && estimate < 64.0);
//! assert_eq!((finished.confidence(), size_of_val(&finished)), (16, 16));
//! ```

#![cfg_attr(not(any(feature = "std", test)), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs, missing_debug_implementations)]
// `!(w >= 0.0)` and `!(g > 0.0)` are deliberate: unlike `w < 0.0`, they are
// true for NaN, so one compare rejects NaN with the other bad values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

// The core needs only `core` and `alloc` (the tables and the reuse
// weights are vectors); the estimators, the batch runner and the tuner
// (wall-clock time, threads) need `std`, and so do the unit tests.
extern crate alloc;

// The sampling core, in every build.
pub mod cdf;
mod error;
mod float;
mod math;
mod multi;
mod reservoir;
pub mod reuse;
mod slice;
#[cfg(feature = "serde")]
mod stored;
pub mod stream;
mod sum;
mod uniform;
mod weight;

pub use error::{ReuseError, WeightError};
pub use multi::{DynMultiReservoir, MultiReservoir};
pub use reservoir::Reservoir;
pub use weight::Weight;

// The estimators over a `Problem`, with the `estimators` feature.
#[cfg(feature = "estimators")]
pub mod batch;
#[cfg(feature = "estimators")]
mod estimator;
#[cfg(feature = "estimators")]
pub mod mis;
#[cfg(feature = "estimators")]
mod moments;
#[cfg(feature = "estimators")]
mod problem;
#[cfg(feature = "estimators")]
pub mod problems;
#[cfg(feature = "estimators")]
mod ris;
#[cfg(feature = "estimators")]
mod runner;
#[cfg(feature = "estimators")]
pub mod stratified;
#[cfg(feature = "estimators")]
mod summary;
#[cfg(feature = "tune")]
pub mod tune;
#[cfg(feature = "estimators")]
mod value;

#[cfg(feature = "estimators")]
pub use error::ParamError;
#[cfg(feature = "estimators")]
pub use estimator::{Estimator, Workspace};
#[cfg(feature = "estimators")]
pub use mis::MisRis;
#[cfg(feature = "estimators")]
pub use problem::{Candidate, Problem};
#[cfg(feature = "estimators")]
pub use ris::{ImportanceSampling, Resampler, Ris};
#[cfg(feature = "estimators")]
pub use stratified::StratifiedRis;
#[cfg(feature = "estimators")]
pub use summary::{Estimate, Summary};
#[cfg(feature = "estimators")]
pub use value::Value;
#[cfg(feature = "estimators")]
pub use weight::resampling_weight;

/// The README's examples, compiled and run as doctests (they use the
/// estimators).
#[cfg(all(doctest, feature = "estimators"))]
#[doc = include_str!("../README.md")]
struct ReadmeExamples;

/// The code blocks of the pages under `docs/` that the README links, run
/// as doctests like the README's.
#[cfg(all(doctest, feature = "tune"))]
mod docs_pages {
    #[doc = include_str!("../docs/book.md")]
    struct Book;
    #[doc = include_str!("../docs/correctness.md")]
    struct Correctness;
    #[doc = include_str!("../docs/robustness.md")]
    struct Robustness;
    #[doc = include_str!("../docs/performance.md")]
    struct Performance;
    #[doc = include_str!("../docs/tradeoff.md")]
    struct Tradeoff;
    #[doc = include_str!("../docs/combining.md")]
    struct Combining;
    #[doc = include_str!("../docs/lighting.md")]
    struct Lighting;
}
