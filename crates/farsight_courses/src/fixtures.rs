//! A hand-built world whose right and wrong routes are known in closed form, for the tests.
//!
//! 160 m × 100 m of tall grass at 0.5 m. A trail runs east from the start S = (10, 50) to a fork F = (50, 50).
//! Straight on, towards the goal G = (150, 50), it becomes a causeway into a lake (x 70–115, y ≥ 30) and ends in
//! the water at x = 100: a cul-de-sac. The right branch goes south-east to (60, 15), east along y = 15 and north
//! to G round the lake. A pond (x 100–110, y 19–26) lies 4 m beside that southern trail.

use farsight_world::{GeoOrigin, Grid, Material, TreeIndex, World, WorldParams};

use crate::course::{Course, Point2, Pose2, WorldSource};

pub const START: [f64; 2] = [10.0, 50.0];
pub const FORK: [f64; 2] = [50.0, 50.0];
pub const GOAL: [f64; 2] = [150.0, 50.0];
pub const SOUTH_TRAIL_Y: f64 = 15.0;
pub const POND: [[f64; 2]; 2] = [[100.0, 19.0], [110.0, 26.0]];

fn paint(m: &mut Grid<Material>, material: Material, inside: impl Fn(f64, f64) -> bool) {
    for row in 0..m.height {
        for col in 0..m.width {
            let [x, y] = m.center(col, row);
            if inside(x, y) {
                m.data[row * m.width + col] = material;
            }
        }
    }
}

/// Distance from p to the segment a–b.
fn to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

pub fn world() -> World {
    let (w, h, res) = (320, 200, 0.5);
    let mut m = Grid::filled(w, h, res, [0.0, 0.0], Material::TallGrass);
    paint(&mut m, Material::Water, |x, y| {
        (70.0..115.0).contains(&x) && y >= 30.0
    });
    paint(&mut m, Material::Water, |x, y| {
        (POND[0][0]..POND[1][0]).contains(&x) && (POND[0][1]..POND[1][1]).contains(&y)
    });
    let trails = [
        (START, FORK),
        (FORK, [100.0, 50.0]),
        (FORK, [60.0, SOUTH_TRAIL_Y]),
        ([60.0, SOUTH_TRAIL_Y], [150.0, SOUTH_TRAIL_Y]),
        ([150.0, SOUTH_TRAIL_Y], GOAL),
    ];
    paint(&mut m, Material::Trail, |x, y| {
        trails.iter().any(|&(a, b)| to_segment([x, y], a, b) <= 1.5)
    });
    World {
        heights: Grid::filled(w, h, res, [0.0, 0.0], 0.0),
        materials: m,
        trees: TreeIndex::new(Vec::new(), [0.0, 0.0], [160.0, 100.0], 8.0),
        origin: GeoOrigin {
            latitude_deg: 40.44,
            longitude_deg: -79.94,
            altitude_m: 300.0,
        },
    }
}

pub fn course() -> Course {
    Course {
        name: "fixture_cul_de_sac".into(),
        world: WorldSource::Procedural(WorldParams::default()),
        start: Pose2 {
            x: START[0],
            y: START[1],
            yaw: 0.0,
        },
        goal: Point2 {
            x: GOAL[0],
            y: GOAL[1],
        },
        time_limit_s: 200.0,
        goal_tolerance_m: 5.0,
    }
}

/// The fixture course made ready for judging.
pub fn referee() -> crate::Referee {
    let cost =
        farsight_world::truth::true_cost(&world(), farsight_world::truth::DEFAULT_LETHAL_SLOPE_RAD);
    crate::Referee::new(&course(), &cost, crate::ProtocolParams::default()).unwrap()
}
