//! # ea-sweep — parallel sweeps and optimisers on top of `ea-model`
//!
//! * [`sweep`] — rayon-parallel lifetimes over speed × fade scenario × capacity, returned in input
//!   order whatever the thread count;
//! * [`optimize`] — the cruise speed that maximises total lifetime endurance or range, found with
//!   argmin's Brent method inside the speed bounds;
//! * [`batch`] — independent lifetimes with a fade law, capacity and speed per draw (Monte Carlo);
//! * [`config`] — scenario files (TOML) in and out, with one-line errors that name the line.
//!
//! Parallelism is across lifetimes, never inside one: each lifetime is a short sequential,
//! allocation-free loop in `ea-model`.
#![warn(missing_docs)]

pub mod batch;
pub mod config;
pub mod error;
pub mod lifetime;
pub mod optimize;
pub mod sweep;

pub use error::Error;
