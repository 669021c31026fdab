//! Scenes: the flows a run can set up, each with its own reference solution.

pub mod homogeneous;
pub mod mixing_length;
pub mod poiseuille;
