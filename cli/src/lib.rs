//! The demonstration code behind the `ris` command, kept out of the `ris`
//! library so that a renderer embedding the library compiles none of it.
//!
//! - [`lighting`]: direct lighting from many lights in a small scene, the
//!   scene of `ris render` and of `ris tune --problem lighting`;
//! - [`scene_file`]: the demo's scene in Mitsuba 3's XML format, read and
//!   written;
//! - [`costly`]: any problem with an artificially expensive integrand, the
//!   busy work of `ris tune --integrand-cost-ns` and of
//!   `ris render --shadow-ray-ns`.
//!
//! The package is not published; the command's own modules are in
//! `src/bin/ris/`.

#![forbid(unsafe_code)]
#![warn(missing_docs, missing_debug_implementations)]
// `!(g > 0.0)` is deliberate: unlike `g <= 0.0`, it is true for NaN, so one
// compare rejects NaN with the other bad values (as in the library).
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod costly;
pub mod lighting;
pub mod scene_file;
