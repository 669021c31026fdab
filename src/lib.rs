// Index loops over small fixed-size vectors read like the equations they implement.
#![allow(clippy::needless_range_loop)]
//! # langevin-sph
//!
//! Stochastic-particle (Langevin) turbulence modelling in Smoothed Particle Hydrodynamics,
//! after Violeau, Piccon & Chabard, "Two attempts of turbulence modelling in SPH".
//!
//! - [`sde`]: the generic SDE integrator (`dy = a dt + b dW`) and its schemes;
//! - [`sph`]: kernels, neighbour search and the SPH operators that supply the drift;
//! - [`scene`]: the flows, each with its reference solution;
//! - [`config`]: ensemble specs and model cards, with the words of every choice in
//!   [`choice`];
//! - [`run`]: drivers that integrate a spec and write the outputs ([`io`]).

pub mod choice;
pub mod closure;
pub mod config;
pub mod ensemble;
pub mod error;
pub mod io;
pub mod run;
pub mod scene;
pub mod sde;
pub mod sph;
