//! Tools around the two FMUs, kept out of the shipped crates (`fmu-plant`, `fmu-controller`), which
//! therefore depend on nothing they do not ship:
//!
//! - [`contract`]: the closed-loop contract (`contract/closed_loop.json`: coupling, step,
//!   scenarios, metric parameters), which [`cosim`] takes its maps, scenarios and constants from;
//! - [`cosim`]: a Rust co-simulation driver (plant and `RolloverController` through their
//!   `fmi2::Model` tables), for the closed-loop tests in `tests/` and the tools in `src/bin/`;
//! - [`fixture`]: small linear truck models for the MPC's tests and the `mpc_dump` / `bench_mpc` bins.
//!
//! The binaries (`src/bin/`): `robustness` (the closed-loop sweep), `bench_controller` and
//! `bench_mpc` (timings), `lqc_dump`, `dob_dump` and `mpc_dump` (design dumps for the Python
//! oracles), `qp_trace` (the MPC's QPs for the solver comparison) and `obs_model_compare`.

pub mod contract;
pub mod cosim;
pub mod fixture;
