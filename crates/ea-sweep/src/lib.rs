//! # ea-sweep — parallel sweeps and optimisers on top of `ea-model`
//!
//! * [`sweep`] — rayon-parallel lifetimes over speed × fade scenario × capacity, returned in input
//!   order whatever the thread count;
//! * [`optimize`] — the cruise speed that maximises total lifetime endurance or range, found with
//!   argmin's Brent method inside the speed bounds;
//! * [`batch`] — independent lifetimes with a fade law, capacity and speed per draw (Monte Carlo);
//! * [`uam`] — the UAM-like fixed-leg mission: most flights per battery type and cruise speed,
//!   the crossovers where the preferred battery changes, and per-flight histories
//!   (Paek, Kim & Raj, Section 4, Fig. 6);
//! * [`grid_draws`] — a Monte Carlo draw's grid optimum, flying only the speeds that can be best;
//! * [`montecarlo`] — P10/P50/P90 bands on lifetimes and optima from the scenario's
//!   uncertainty tables, streaming, reproducible on any thread count;
//! * [`sweep_bands`] — the same bands on every row of a sweep (speed × scenario);
//! * [`warnings`] — the studies' warnings, worded once for the CLI and Python;
//! * [`config`] — scenario files (TOML) in and out, with one-line errors that name the line;
//! * [`discharge`] — the fit of a Traub cell (on `ea-fit`); the curve and cell files live in
//!   `ea-io` and are re-exported there; [`record_fit`] — the same from any discharge records;
//!   [`discharge_options`] — a `discharge fit` / `discharge simulate` call's keywords as values;
//! * [`front`] — an answer as the Python wheel returns it, the Monte Carlo chunks of a
//!   distributed run;
//! * [`fade_fit`] — capacity-fade and resistance-growth laws fitted to checks, and the fitted
//!   `[[fade]]` block as a `FadeSpec`.
//!
//! Parallelism is across lifetimes, never inside one: each lifetime is a short sequential,
//! allocation-free loop in `ea-model`.
//!
//! # Example: which battery flies the most 50 km legs, at which speed
//!
//! ```
//! use ea_model::mission::{FixedLegSpec, MissionSpec};
//! use ea_sweep::request::{Request, defaults::Study};
//! use ea_sweep::uam::optimize_uam;
//!
//! // The built-in defaults (E-Fan, 80 Ah, the paper's three fade laws) on a 50 km leg.
//! let req = Request {
//!     mission: MissionSpec::fixed_leg(50.0),
//!     ..Request::default()
//! }
//! .resolve()?;
//! let speeds = req.speeds(Study::Optimize, Some((100.0, 150.0, 5.0)))?;
//! let best = optimize_uam(&req.scenario, &FixedLegSpec::default(), &speeds, &req.options)?;
//! assert_eq!(best.best.scenario, "sqrt"); // √n fade is best below ≈ 146 km/h (Fig. 6a)
//! # Ok::<(), ea_sweep::Error>(())
//! ```

pub mod batch;
pub mod charge_fit;
pub mod config;
pub mod discharge;
pub mod discharge_options;
pub mod error;
pub mod fade_fit;
pub mod fit_options;
pub mod front;
pub mod grid_draws;
pub mod lifetime;
pub mod montecarlo;
pub mod optimize;
pub mod options;
pub mod record_fit;
pub mod request;
pub mod study;
pub mod sweep;
pub mod sweep_bands;
pub mod table;
pub mod uam;
pub mod warnings;
pub mod words;

pub use error::{ConfigError, Error, ErrorKind};

#[cfg(test)]
mod tests {
    #[test]
    fn the_resistance_fit_searches_the_exponents_a_scenario_accepts() {
        assert_eq!(
            ea_fit::fade::POWER_Z_RANGE,
            ea_model::resistance::POWER_Z_RANGE
        );
    }

    #[test]
    fn the_fits_search_horizon_is_the_cycle_cap() {
        let cap = ea_model::lifetime::MAX_CYCLES_LIMIT as f64;
        assert_eq!(ea_fit::fade::MAX_FLIGHTS, cap);
        assert_eq!(ea_io::capacity::MAX_FLIGHTS, cap);
    }
}
