//! Streaming resampled importance sampling (RIS) on weighted reservoirs.
//!
//! RIS estimates `I = ∫ f` from M candidates `x_j` drawn from an
//! easy-to-sample source density `p`. Each candidate gets the weight
//! `w_j = g(x_j)/p(x_j)`, where `g` is an unnormalised target close to `f`;
//! one sample `y` is picked with probability `w_j / Σw`, and
//! `f(y) · W` with `W = Σw / (M · g(y))` estimates `I` without bias wherever
//! `g > 0` covers `f ≠ 0` (Talbot et al. 2005). With M = 1 it is plain
//! importance sampling.
//!
//! The textbook implementation stores the M candidates and scans their CDF.
//! This crate streams them through a weighted reservoir instead:
//!
//! - [`Reservoir`]: one draw, O(1) memory, one random number per
//!   acceptance (about `ln M`), mergeable across streams;
//! - [`MultiReservoir`]: K independent draws with replacement from one pass,
//!   and [`DynMultiReservoir`] with K chosen at run time;
//! - [`reuse`]: finished reservoirs (sample, W, the target at the sample,
//!   confidence) and their combination across pixels and frames, one
//!   neighbour at a time or over a slice, by generalised RIS with the MIS
//!   weights of ReSTIR (Bitterli et al. 2020; Lin et al. 2022);
//! - [`stream`]: random streams the caller controls: [`stream::keyed`]
//!   gives the stream of any key (a pixel, a frame) in O(1);
//! - [`cdf`]: the classic resamplers it is measured against;
//! - [`Ris`] and [`ImportanceSampling`]: estimators over a [`Problem`],
//!   whose integrand is an `f64` or any [`Value`] (RGB, `[f64; N]`);
//! - [`StratifiedRis`] and [`MisRis`]: RIS with stratified candidates
//!   ([`stratified`]) and with candidates from several sources, multiple
//!   importance sampling ([`mis`]);
//! - [`Estimator`]: the trait they all implement, whose
//!   [`run`](Estimator::run) makes parallel batches ([`batch`]) with
//!   bit-identical results on any thread count;
//! - [`tune`]: the speed–accuracy trade of M and K, measured on a problem;
//! - [`problems`]: integrals with known values.
//!
//! # Value stability
//!
//! For a given seed and input, the samplers return the same values from
//! release to release: `tests/value_stability.rs` pins the exact outputs of
//! [`Reservoir`], [`MultiReservoir`], [`cdf::Cdf`], [`cdf::AliasTable`],
//! [`reuse::Reuse`], [`stream::keyed`] and [`Ris`] estimates, and a change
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
//! - `estimators`: [`Problem`] and the estimators over it, [`Summary`],
//!   [`batch`] and [`problems`]; implies `std`.
//! - `parallel` (default): batches on every core with `rayon`, with the
//!   same results bit for bit as on one thread; implies `estimators`.
//! - `tune` (default): the tuner [`tune`]; implies `estimators`.
//!
//! The `ris` command-line tool and its direct-lighting demonstration scene
//! are the repository's unpublished `ris-cli` package.
//!
//! # Example
//!
//! ```
//! use rand::{RngExt, SeedableRng};
//! use rand_xoshiro::Xoshiro256PlusPlus;
//! use ris::Reservoir;
//!
//! // Estimate ∫₀² x² sin x dx with p(x) = x/2, g(x) = x sin x, M = 32.
//! let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
//! let mut reservoir = Reservoir::new();
//! for _ in 0..32 {
//!     let x = 2.0 * rng.random::<f64>().sqrt();
//!     let (p, g) = (x / 2.0, x * x.sin());
//!     reservoir.push((x, g), g / p, &mut rng);
//! }
//! let &(y, g) = reservoir.sample().unwrap();
//! let estimate = y * y * y.sin() * reservoir.contribution_weight(g);
//! assert!(estimate > 0.0 && estimate < 8.0);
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
