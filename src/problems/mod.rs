//! Test problems with known integrals, each a [`Problem`](crate::Problem).
//!
//! - [`book`]: `∫₀² x² sin x dx`, the seed book's chapter-2 integral.

pub mod book;
