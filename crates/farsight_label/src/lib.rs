//! Frontier labels for the affordance decoder (paper IV-C): for every logged image, Fast Marching from the
//! vehicle's pose over the satellite prior, paths traced back from goals on a far circle, the furthest visible
//! point of each path as a frontier, and the heading-space labels P_k, C*_k, A*_k written as a dataset.

pub mod dataset;
pub mod frontier;
pub mod preview;
pub mod sample;
