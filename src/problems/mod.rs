//! Test problems with known integrals, each a [`Problem`](crate::Problem).
//!
//! - [`book`]: `∫₀² x² sin x dx`, the seed book's chapter-2 integral;
//! - [`cos_sin4`]: `g = cos θ + sin⁴ θ` with a uniform source, the book's
//!   figure of the law of `Y` moving from `p` to `g`;
//! - [`costly`]: any problem with an artificially expensive integrand;
//! - [`lighting`]: direct lighting from many lights in a small scene.

pub mod book;
pub mod cos_sin4;
pub mod costly;
pub mod lighting;
