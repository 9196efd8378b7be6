//! A simulated off-road world, the ground truth that `viking_sim` drives in and renders from.
//!
//! Coordinates are local ENU metres (x east, y north, z up) around a geodetic origin; a grid cell `(col, row)`
//! covers `[x0 + col·res, x0 + (col+1)·res) × [y0 + row·res, y0 + (row+1)·res)`, rows going north.
//! Nothing in the deployed graph or the label pipeline may read the true cost map: it is for evaluation only.

mod cover;
pub mod dem;
pub mod generate;
mod grid;
mod material;
mod noise;
pub mod products;
mod trees;
pub mod truth;

pub use generate::{GeneratedWorld, TrailNetwork, WorldParams, generate};
pub use grid::Grid;
pub use material::Material;
pub use trees::{Tree, TreeIndex};

/// Where local ENU (0, 0, 0) is on the Earth, for GPS.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GeoOrigin {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    pub altitude_m: f64,
}

/// A planar pose in the world's ENU frame (yaw counter-clockwise from east [rad]): where a vehicle is put;
/// its height and tilt come from the ground.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl Pose2 {
    pub fn xy(&self) -> [f64; 2] {
        [self.x, self.y]
    }
}

/// Everything the simulator knows about the ground.
#[derive(Debug, Clone)]
pub struct World {
    /// Ground height [m] at cell centres.
    pub heights: Grid<f32>,
    /// Surface material per cell (same grid as `heights`).
    pub materials: Grid<Material>,
    /// Trees: lethal trunks, canopies that hide the ground from above.
    pub trees: TreeIndex,
    pub origin: GeoOrigin,
}

impl World {
    /// Ground height at (x, y), bilinear between cell centres; `None` outside the map.
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        self.heights.bilinear(x, y)
    }

    /// Material at (x, y); `None` outside the map.
    pub fn material_at(&self, x: f64, y: f64) -> Option<Material> {
        self.materials.at(x, y).copied()
    }

    /// Unit surface normal at (x, y) from central differences of the height field.
    pub fn normal_at(&self, x: f64, y: f64) -> Option<[f64; 3]> {
        let d = self.heights.resolution;
        let dzdx = (self.height_at(x + d, y)? - self.height_at(x - d, y)?) / (2.0 * d);
        let dzdy = (self.height_at(x, y + d)? - self.height_at(x, y - d)?) / (2.0 * d);
        let n = (dzdx * dzdx + dzdy * dzdy + 1.0).sqrt();
        Some([-dzdx / n, -dzdy / n, 1.0 / n])
    }

    /// Slope angle [rad] at (x, y).
    pub fn slope_at(&self, x: f64, y: f64) -> Option<f64> {
        self.normal_at(x, y).map(|n| n[2].acos())
    }
}
