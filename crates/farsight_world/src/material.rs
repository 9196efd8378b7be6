//! Surface materials and what they mean for driving and for the eye.

use serde::{Deserialize, Serialize};

/// The ground types the paper's courses meet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Material {
    /// Dirt trail: cheap and smooth.
    Trail,
    ShortGrass,
    /// Costly but passable.
    TallGrass,
    /// Costly but passable.
    Brush,
    /// Ground under the canopy between trunks (the trunks themselves are lethal).
    ForestFloor,
    /// Lethal.
    Water,
    /// Lethal.
    Mud,
    Rock,
}

impl Material {
    pub const ALL: [Material; 8] = [
        Material::Trail,
        Material::ShortGrass,
        Material::TallGrass,
        Material::Brush,
        Material::ForestFloor,
        Material::Water,
        Material::Mud,
        Material::Rock,
    ];

    /// Traversal cost in [0, 1]; 1 is lethal.
    pub fn cost(self) -> f32 {
        match self {
            Material::Trail => 0.05,
            Material::ShortGrass => 0.2,
            Material::TallGrass => 0.5,
            Material::Brush => 0.65,
            Material::ForestFloor => 0.45,
            Material::Rock => 0.35,
            Material::Water | Material::Mud => 1.0,
        }
    }

    pub fn is_lethal(self) -> bool {
        self.cost() >= 1.0
    }

    /// Surface roughness as the standard deviation of the ground's height profile [m]; the IMU's
    /// vibration grows with it and with speed.
    pub fn roughness_m(self) -> f64 {
        match self {
            Material::Trail => 0.005,
            Material::ShortGrass => 0.015,
            Material::TallGrass => 0.03,
            Material::Brush => 0.05,
            Material::ForestFloor => 0.035,
            Material::Rock => 0.06,
            Material::Water | Material::Mud => 0.02,
        }
    }

    /// Base colour (sRGB) as seen from the vehicle in daylight.
    pub fn color(self) -> [u8; 3] {
        match self {
            Material::Trail => [150, 120, 85],
            Material::ShortGrass => [96, 140, 62],
            Material::TallGrass => [128, 142, 70],
            Material::Brush => [80, 100, 50],
            Material::ForestFloor => [88, 72, 50],
            Material::Water => [55, 80, 100],
            Material::Mud => [90, 70, 50],
            Material::Rock => [128, 124, 118],
        }
    }
}
