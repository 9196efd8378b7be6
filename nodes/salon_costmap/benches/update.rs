//! One costmap update on a 200×200 map at 0.5 m with every cell known and a full 400-sample GP buffer, one
//! core, after a new label (as in driving): the GP refit (Cholesky of 400×400 and L⁻¹), the budgeted
//! re-prediction (`predict_budget` cells, mean and std) and the CostMap. Then a whole-map refresh for
//! comparison. `cargo bench -p salon_costmap`.

use std::time::Instant;

use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::Imu;
use salon_costmap::{SalonCostmap, SalonParams};

/// Every cell known, with a descriptor that varies over the map.
fn seed_map(core: &mut SalonCostmap, k: usize, seed: usize) {
    let grid = core.grid_mut();
    for c in 0..grid.known.len() {
        let d: Vec<f32> = (0..k)
            .map(|j| ((c * 31 + j * 17 + seed) % 97) as f32 / 97.0)
            .collect();
        grid.blend(c, &d, 1.0);
    }
}

/// Drives 10 ms: one odometry and one IMU sample; true when a label entered the buffer.
fn step(core: &mut SalonCostmap, t: i64) -> bool {
    let mut odom = Odometry::default();
    odom.header.stamp.sec = (t / 1_000_000_000) as i32;
    odom.header.stamp.nanosec = (t % 1_000_000_000) as u32;
    odom.pose.pose.orientation.w = 1.0;
    odom.twist.twist.linear.x = 4.0;
    // Wander over the map so that the tyres meet different cells.
    odom.pose.pose.position.x = ((t / 10_000_000) % 80) as f64 * 0.25 - 10.0;
    odom.pose.pose.position.y = ((t / 800_000_000) % 80) as f64 * 0.25 - 10.0;
    core.on_odometry(&odom).unwrap();
    let mut imu = Imu::default();
    imu.header.stamp = odom.header.stamp.clone();
    imu.linear_acceleration.z = 9.81 + ((t / 10_000_000) % 7) as f64 * 0.3;
    core.on_imu(&imu).unwrap().is_some()
}

/// Steps until the next label.
fn next_label(core: &mut SalonCostmap, t: &mut i64) {
    loop {
        *t += 10_000_000;
        if step(core, *t) {
            return;
        }
    }
}

fn main() {
    let params = SalonParams::default();
    let k = params.clusters as usize;
    let mut core = SalonCostmap::new(params.clone());
    let mut t = 0;
    while core.buffer().len() < params.buffer_size as usize {
        seed_map(&mut core, k, (t / 1_000_000_000) as usize);
        next_label(&mut core, &mut t);
    }
    let (x, y) = core.buffer().training_set();
    let kernel = salon_costmap::Kernel {
        lengthscale: params.gp_lengthscale,
        signal_variance: params.gp_signal_variance,
        noise_variance: params.gp_noise_variance,
    };
    let start = Instant::now();
    std::hint::black_box(salon_costmap::Gp::fit(kernel, &x, k, &y).unwrap());
    println!(
        "GP fit on {} samples alone: {:.1} ms",
        y.len(),
        start.elapsed().as_secs_f64() * 1e3
    );
    seed_map(&mut core, k, 0);
    let cells = (params.map_cells * params.map_cells) as usize;
    assert!(core.grid().known.iter().all(|k| *k));
    let runs = 10;
    let mut times = Vec::new();
    let mut predicted = 0;
    for _ in 0..runs {
        next_label(&mut core, &mut t);
        seed_map(&mut core, k, 0);
        let start = Instant::now();
        predicted = core.update(t);
        std::hint::black_box(core.costmap());
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    let mean = times.iter().sum::<f64>() / runs as f64;
    let max = times.iter().copied().fold(0.0, f64::max);
    println!(
        "update after a label (GP refit on {} samples + {predicted} cells predicted + CostMap), \
         {cells}-cell map: {mean:.1} ms mean, {max:.1} ms max",
        core.buffer().len()
    );
    next_label(&mut core, &mut t);
    // The labels scrolled the map a little; make every cell known again.
    seed_map(&mut core, k, 1);
    let start = Instant::now();
    let (mut done, mut updates) = (0, 0);
    loop {
        let predicted = core.update(t);
        if predicted == 0 {
            break;
        }
        done += predicted;
        updates += 1;
    }
    println!(
        "whole-map refresh after a refit: {done} cells in {updates} updates, {:.0} ms in all",
        start.elapsed().as_secs_f64() * 1e3
    );
}
