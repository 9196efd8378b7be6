//! Each critic on a hand-made batch of two samples × two steps, against costs worked out by hand.

use mppi_controller::critics::{
    CostmapCritic, Critic, GoalAngleCritic, GoalCritic, Rollouts, Scene, SmoothnessCritic,
    SpeedCritic,
};
use mppi_controller::grid::Grid;
use mppi_controller::params::{
    CostmapCriticParams, GoalAngleCriticParams, GoalCriticParams, SmoothnessCriticParams,
    SpeedCriticParams,
};

/// Two samples, two steps, time-major (entry t·2 + i).
struct Batch {
    speed_cmd: [f32; 4],
    steering_cmd: [f32; 4],
    x: [f32; 4],
    y: [f32; 4],
    cos: [f32; 4],
    sin: [f32; 4],
    speed: [f32; 4],
}

impl Batch {
    fn rollouts(&self) -> Rollouts<'_> {
        Rollouts {
            n: 2,
            steps: 2,
            speed_cmd: &self.speed_cmd,
            steering_cmd: &self.steering_cmd,
            x: &self.x,
            y: &self.y,
            cos: &self.cos,
            sin: &self.sin,
            speed: &self.speed,
        }
    }
}

/// One row of four 1 m cells from the odom origin: 0.2, unknown, lethal, 0.5.
fn grid() -> Grid {
    Grid {
        origin_x: 0.0,
        origin_y: 0.0,
        origin_yaw: 0.0,
        resolution: 1.0,
        width: 4,
        height: 1,
        cost: vec![0.2, f32::NAN, 1.0, 0.5],
        evidence_ns: 0,
    }
}

fn scene(grid: &Grid) -> Scene<'_> {
    Scene {
        grid: grid.view(0.0, 0.0),
        goal_x: 3.0,
        goal_y: 4.0,
        goal_cos: 1.0,
        goal_sin: 0.0,
        last_speed_cmd: 1.0,
        last_steering_cmd: 0.1,
        dt: 0.1,
    }
}

fn score(critic: &dyn Critic, batch: &Batch) -> [f32; 2] {
    let grid = grid();
    // Non-zero start: critics add to what is there.
    let mut costs = [10.0, 20.0];
    critic.score(&batch.rollouts(), &scene(&grid), &mut costs);
    [costs[0] - 10.0, costs[1] - 20.0]
}

fn close(got: [f32; 2], expected: [f32; 2]) {
    for (g, e) in got.iter().zip(expected) {
        assert!(
            (g - e).abs() < 2e-4 * e.abs().max(1.0),
            "{got:?} vs {expected:?}"
        );
    }
}

fn facing_x() -> Batch {
    Batch {
        speed_cmd: [0.0; 4],
        steering_cmd: [0.0; 4],
        x: [0.0; 4],
        y: [0.5; 4],
        cos: [1.0; 4],
        sin: [0.0; 4],
        speed: [0.0; 4],
    }
}

#[test]
fn costmap_critic_prices_cells_per_metre_and_lethal_steps() {
    let mut batch = facing_x();
    // Sample 0 at 2 m/s over cell 0 (0.2) then cell 1 (unknown); sample 1 at 1 m/s over cell 2 (lethal)
    // then off the map.
    batch.x = [0.5, 2.5, 1.5, -1.0];
    batch.speed = [2.0, 1.0, 2.0, 1.0];
    let params = CostmapCriticParams {
        weight: 2.0,
        unknown_cost: 0.5,
        off_map_cost: 0.8,
        lethal_threshold: 1.0,
        lethal_cost: 1000.0,
        body_points_m: vec![0.0],
        half_width_m: 0.0,
    };
    let critic = CostmapCritic::new(&params);
    // weight · dt · Σ cost · speed: 2 · 0.1 · (0.2·2 + 0.5·2) and 2 · 0.1 · (1.0·1 + 0.8·1) + 1000.
    close(score(&critic, &batch), [0.28, 1000.36]);

    // Two body points, 0 and 1 m ahead: sample 0 reads cells 0 and 1 (mean 0.35), then 1 and 2 (unknown and
    // lethal: mean 0.75, and lethal); sample 1 reads cells 2 and 3 (0.75, lethal), then off-map and 0 (0.5).
    let critic = CostmapCritic::new(&CostmapCriticParams {
        body_points_m: vec![0.0, 1.0],
        ..params
    });
    close(
        score(&critic, &batch),
        [
            0.2 * (0.35 * 2.0 + 0.75 * 2.0) + 1000.0,
            0.2 * (0.75 * 1.0 + 0.5 * 1.0) + 1000.0,
        ],
    );
}

/// The footprint: a lethal cell beside the centre line counts once the half width reaches it, on whichever
/// side of the heading it is, and the price is the mean over the centre line and both sides.
#[test]
fn costmap_critic_footprint_reads_either_side_of_the_centre_line() {
    // Three rows of 1 m cells, 0.2 but for a lethal cell above the middle one (x 1..2, y 2..3) and 0.6
    // below it (y 0..1).
    let mut cost = vec![0.2f32; 9];
    cost[2 * 3 + 1] = 1.0;
    cost[1] = 0.6;
    let grid = Grid {
        origin_x: 0.0,
        origin_y: 0.0,
        origin_yaw: 0.0,
        resolution: 1.0,
        width: 3,
        height: 3,
        cost,
        evidence_ns: 0,
    };
    // Both samples in the middle cell at 1 m/s for both steps: sample 0 facing +x (the lethal cell on its
    // left), sample 1 facing −x (on its right).
    let mut batch = facing_x();
    batch.x = [1.5; 4];
    batch.y = [1.5; 4];
    batch.cos = [1.0, -1.0, 1.0, -1.0];
    batch.speed = [1.0; 4];
    let score = |half_width_m: f64| {
        let critic = CostmapCritic::new(&CostmapCriticParams {
            weight: 2.0,
            unknown_cost: 0.5,
            off_map_cost: 0.8,
            lethal_threshold: 1.0,
            lethal_cost: 1000.0,
            body_points_m: vec![0.0],
            half_width_m,
        });
        let mut costs = [0.0, 0.0];
        critic.score(&batch.rollouts(), &scene(&grid), &mut costs);
        costs
    };
    // weight · dt · mean cost · speed per step, two steps.
    close(score(0.0), [0.08, 0.08]);
    // 0.4 m to either side is still the middle cell.
    close(score(0.4), [0.08, 0.08]);
    // 1 m to either side: the mean of 0.2, 1.0 and 0.6, and lethal on both steps, either way round.
    let beside = 2.0 * 0.2 * (0.2 + 1.0 + 0.6) / 3.0 + 2000.0;
    close(score(1.0), [beside, beside]);
}

#[test]
fn goal_critic_is_the_mean_distance_to_the_waypoint() {
    let mut batch = facing_x();
    // Goal (3, 4): sample 0 at (0, 0) then (3, 0): distances 5 and 4; sample 1 at (3, 4) then (6, 8).
    batch.x = [0.0, 3.0, 3.0, 6.0];
    batch.y = [0.0, 4.0, 0.0, 8.0];
    let critic = GoalCritic::new(&GoalCriticParams { weight: 2.0 });
    close(score(&critic, &batch), [2.0 * 4.5, 2.0 * 2.5]);
}

#[test]
fn goal_angle_critic_scores_the_terminal_heading_near_the_waypoint_only() {
    let mut batch = facing_x();
    // Terminal states: sample 0 at (3, 0), 4 m from the goal, facing +y (90° off the goal's +x); sample 1
    // at (10, 10), 9.2 m away, facing -x.
    batch.x = [0.0, 0.0, 3.0, 10.0];
    batch.y = [0.0, 0.0, 0.0, 10.0];
    batch.cos = [1.0, 1.0, 0.0, -1.0];
    batch.sin = [0.0, 0.0, 1.0, 0.0];
    let critic = GoalAngleCritic::new(&GoalAngleCriticParams {
        weight: 3.0,
        activation_distance_m: 5.0,
    });
    close(score(&critic, &batch), [3.0, 0.0]);
    // Facing -x at the goal costs twice the weight.
    batch.x[3] = 3.0;
    batch.y[3] = 4.0;
    close(score(&critic, &batch), [3.0, 6.0]);
}

#[test]
fn smoothness_critic_sums_squared_command_changes_from_the_last_command() {
    let mut batch = facing_x();
    // Last command (1.0, 0.1). Sample 0: (2, 0.1) then (2, 0.3); sample 1: (1, 0.1) then (0, -0.1).
    batch.speed_cmd = [2.0, 1.0, 2.0, 0.0];
    batch.steering_cmd = [0.1, 0.1, 0.3, -0.1];
    let critic = SmoothnessCritic::new(&SmoothnessCriticParams {
        speed_weight: 0.5,
        steering_weight: 10.0,
    });
    close(
        score(&critic, &batch),
        [0.5 * 1.0 + 10.0 * 0.04, 0.5 * 1.0 + 10.0 * 0.04],
    );
}

#[test]
fn speed_critic_wants_the_target_speed_and_slows_down_near_the_waypoint() {
    let mut batch = facing_x();
    // Goal (3, 4), target 4 m/s ramping to 0 over 8 m. Sample 0: at (3, 0) (4 m: target 2) going 3 m/s, then
    // at (-3, -4) (10 m: target 4) going 4 m/s. Sample 1: at the goal going 1 m/s, then 8 m away going 0.
    batch.x = [3.0, 3.0, -3.0, 3.0];
    batch.y = [0.0, 4.0, -4.0, -4.0];
    batch.speed = [3.0, 1.0, 4.0, 0.0];
    let critic = SpeedCritic::new(&SpeedCriticParams {
        weight: 2.0,
        target_speed_m_s: 4.0,
        slow_down_distance_m: 8.0,
    });
    close(
        score(&critic, &batch),
        [2.0 * (1.0 + 0.0) / 2.0, 2.0 * (1.0 + 16.0) / 2.0],
    );
}
