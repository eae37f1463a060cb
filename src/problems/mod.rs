//! Test problems with known integrals, each a [`Problem`](crate::Problem).
//!
//! - [`book`]: `∫₀² x² sin x dx`, the seed book's chapter-2 integral;
//! - [`cos_sin4`]: `g = cos θ + sin⁴ θ` with a uniform source, the book's
//!   figure of the law of `Y` moving from `p` to `g`.
//!
//! The direct-lighting scene and the problem wrapper with an artificially
//! expensive integrand are demonstrations of the `ris` command, in the
//! unpublished `ris-cli` package of this repository (`cli/`).

pub mod book;
pub mod cos_sin4;
