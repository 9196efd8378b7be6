//! The global traversability prior from satellite imagery (paper IV-B): drive logs registered into the
//! satellite image by GPS, a Gaussian process from satellite features to traversability over the whole map, and
//! steep DEM slopes made lethal.
//!
//! Conventions: every map layer is in the satellite image's pixel grid (row 0 north); traversability is
//! `1 − cost` in [0,1], 0 lethal, NaN unknown.

pub mod layers;
pub mod prior;
pub mod registration;
pub mod slope;

use std::path::PathBuf;

/// Everything that can go wrong building a prior, each naming what was wrong.
#[derive(Debug, thiserror::Error)]
pub enum PriorError {
    #[error(transparent)]
    Bag(#[from] farsight_bag::BagError),
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    #[error("{0}: not a float32 array of the expected shape ({1})")]
    Npy(PathBuf, String),
    #[error("{0}: {1}")]
    Image(PathBuf, String),
    #[error("array shape: {0}")]
    Shape(String),
    #[error("the bag has no GPS fix with a position")]
    NoFixes,
    #[error(
        "the odometry cannot be aligned to GPS: {pairs} fixes paired with odometry spanning {span_m:.1} m \
         (needs 3 fixes over at least 5 m of driving)"
    )]
    TooLittleMotion { pairs: usize, span_m: f64 },
    #[error("topic {0} is not in {1}")]
    MissingTopic(String, PathBuf),
    #[error("malformed costmap: {0}")]
    BadCostmap(String),
    #[error("the costmap lies off the satellite image")]
    OutsideImage,
    #[error("DEM: {0}")]
    BadDem(String),
    #[error("GP: {0}")]
    Gp(#[from] farsight_gp::GpError),
}
