//! Georeferenced satellite images and their per-pixel VFM features, for the offline pipeline (the global
//! traversability map of the paper's section IV-B).
//!
//! - [`georef`]: pixels ↔ WGS84 ↔ local ENU for local ENU (simulator), EPSG:3857 and EPSG:4326 rasters.
//! - [`raster`]: [`SatelliteImage::read`], GeoTIFFs with GeoKeys or the simulator's JSON sidecar.
//! - [`features`]: [`satellite_features`], the VFM over overlapping tiles, blended, PCA-reduced, upsampled;
//!   [`tiles`], [`pca`] and [`upsample`] are its steps, [`vfm`] the tile model (any [`TileModel`]).

pub mod features;
pub mod georef;
pub mod pca;
pub mod raster;
pub mod tiles;
pub mod upsample;
pub mod vfm;

pub use features::{
    FeatureError, FeatureMap, FeatureParams, SatelliteFeatures, Upsample, satellite_features,
};
pub use georef::{Crs, Georef};
pub use pca::Pca;
pub use raster::{ReadError, SatelliteImage};
pub use vfm::{Tile, TileModel, Vfm};
