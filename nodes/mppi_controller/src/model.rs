//! The kinematic bicycle the rollouts drive, stepped for a whole batch at once.
//!
//! Each step does what the Viking's bridge does to a command over `dt`: the steering setpoint moves toward the
//! commanded angle at the rate limit and the wheels follow it with a first-order lag; the speed follows the
//! commanded speed with a first-order lag, capped by the acceleration or braking limit; then the rear axle
//! drives the exact arc of that speed and steering. Positions are f32 metres relative to the start of the
//! rollout (so precision does not depend on how far the odom origin is), headings are kept as (cos, sin)
//! and turned by short series, so a step has no transcendental call and the loop over samples vectorises.

use crate::params::VehicleModel;

/// The state a rollout starts from, in odom.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
    /// Along base_link x [m/s].
    pub speed: f64,
    /// Front wheel angle [rad].
    pub steering: f64,
}

/// The bicycle's per-step constants, in f32.
#[derive(Debug, Clone, Copy)]
pub struct Bicycle {
    pub dt: f32,
    pub inv_wheelbase: f32,
    pub max_steering: f32,
    pub min_speed: f32,
    pub max_speed: f32,
    /// Most the steering setpoint moves in one step [rad].
    steering_step: f32,
    /// Fraction of the gap a first-order lag closes in one step (exact discretisation).
    steering_alpha: f32,
    speed_alpha: f32,
    /// Most speed gained / lost in one step [m/s].
    accel_step: f32,
    brake_step: f32,
}

fn lag_alpha(dt: f64, tau: f64) -> f32 {
    if tau > 0.0 {
        (1.0 - (-dt / tau).exp()) as f32
    } else {
        1.0
    }
}

impl Bicycle {
    pub fn new(v: &VehicleModel, dt: f64) -> Self {
        Self {
            dt: dt as f32,
            inv_wheelbase: (1.0 / v.wheelbase_m) as f32,
            max_steering: v.max_steering_rad as f32,
            min_speed: -v.max_reverse_speed_m_s as f32,
            max_speed: v.max_speed_m_s as f32,
            steering_step: (v.max_steering_rate_rad_s * dt) as f32,
            steering_alpha: lag_alpha(dt, v.steering_time_constant_s),
            speed_alpha: lag_alpha(dt, v.speed_time_constant_s),
            accel_step: (v.max_acceleration_m_s2 * dt) as f32,
            brake_step: (v.max_braking_m_s2 * dt) as f32,
        }
    }

    /// A command inside the actuators' range.
    #[inline]
    pub fn clamp(&self, speed: f32, steering: f32) -> (f32, f32) {
        (
            speed.clamp(self.min_speed, self.max_speed),
            steering.clamp(-self.max_steering, self.max_steering),
        )
    }
}

/// The moving part of a batch of rollouts: one entry per sample.
#[derive(Debug, Clone, Default)]
pub struct BatchState {
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub cos: Vec<f32>,
    pub sin: Vec<f32>,
    pub speed: Vec<f32>,
    pub steering: Vec<f32>,
    pub setpoint: Vec<f32>,
}

impl BatchState {
    pub fn with_len(n: usize) -> Self {
        let v = || vec![0.0; n];
        Self {
            x: v(),
            y: v(),
            cos: v(),
            sin: v(),
            speed: v(),
            steering: v(),
            setpoint: v(),
        }
    }

    /// Every sample at `start` (position 0, 0: rollouts are relative to the start); the unobserved steering
    /// setpoint is taken to be where the wheels are.
    pub fn reset(&mut self, start: &VehicleState) {
        let (s, c) = start.yaw.sin_cos();
        self.x.fill(0.0);
        self.y.fill(0.0);
        self.cos.fill(c as f32);
        self.sin.fill(s as f32);
        self.speed.fill(start.speed as f32);
        self.steering.fill(start.steering as f32);
        self.setpoint.fill(start.steering as f32);
    }

    /// One step of every sample under the (already clamped) commands `speed_cmd`, `steering_cmd`.
    #[inline]
    pub fn step(&mut self, m: &Bicycle, speed_cmd: &[f32], steering_cmd: &[f32]) {
        let n = self.x.len();
        let (speed_cmd, steering_cmd) = (&speed_cmd[..n], &steering_cmd[..n]);
        let (x, y) = (&mut self.x[..n], &mut self.y[..n]);
        let (cos, sin) = (&mut self.cos[..n], &mut self.sin[..n]);
        let (speed, steering, setpoint) = (
            &mut self.speed[..n],
            &mut self.steering[..n],
            &mut self.setpoint[..n],
        );
        for i in 0..n {
            let sp = setpoint[i]
                + (steering_cmd[i] - setpoint[i]).clamp(-m.steering_step, m.steering_step);
            let st = steering[i] + m.steering_alpha * (sp - steering[i]);
            let v0 = speed[i];
            let dv = m.speed_alpha * (speed_cmd[i] - v0);
            // Braking when the change opposes the motion.
            let limit = if dv * v0 < 0.0 {
                m.brake_step
            } else {
                m.accel_step
            };
            let v = v0 + dv.clamp(-limit, limit);

            let ds = v * m.dt;
            let half = 0.5 * ds * tan(st) * m.inv_wheelbase;
            let h2 = half * half;
            // sin(h)/h, cos(h) and sin(h) to O(h^6): exact in f32 for |h| < 0.15.
            let sinc = 1.0 - h2 * (1.0 / 6.0) + h2 * h2 * (1.0 / 120.0);
            let (ch, sh) = (1.0 - 0.5 * h2 + h2 * h2 * (1.0 / 24.0), half * sinc);
            // The chord of the arc points along the heading at its middle.
            let (c0, s0) = (cos[i], sin[i]);
            let (cm, sm) = (c0 * ch - s0 * sh, s0 * ch + c0 * sh);
            let chord = ds * sinc;
            x[i] += chord * cm;
            y[i] += chord * sm;
            cos[i] = cm * ch - sm * sh;
            sin[i] = sm * ch + cm * sh;
            speed[i] = v;
            steering[i] = st;
            setpoint[i] = sp;
        }
    }
}

/// tan(x) by its [5/4] Padé approximant: relative error below 1e-7 for |x| <= 0.6 rad, and no libm call, so
/// the step loop vectorises.
#[inline]
pub fn tan(x: f32) -> f32 {
    let x2 = x * x;
    x * (945.0 - 105.0 * x2 + x2 * x2) / (945.0 - 420.0 * x2 + 15.0 * x2 * x2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pade_tangent_matches_the_library_tangent_over_the_steering_range() {
        for i in -600..=600 {
            let x = i as f64 * 1e-3;
            let err = (f64::from(tan(x as f32)) - x.tan()).abs();
            assert!(err <= 2e-7 * x.tan().abs().max(1e-3), "tan({x}): {err}");
        }
    }

    /// With the wheels already at δ and the speed already at v, a rollout is an arc of radius L / tan δ
    /// around (0, R) in the start frame, v·t along it.
    #[test]
    fn constant_steering_drives_the_closed_form_circle() {
        let vehicle = VehicleModel::default();
        let model = Bicycle::new(&vehicle, 0.1);
        let (v, delta) = (5.0, 0.3);
        let mut batch = BatchState::with_len(3);
        batch.reset(&VehicleState {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
            speed: v,
            steering: delta,
        });
        let radius = vehicle.wheelbase_m / delta.tan();
        let (speed_cmd, steering_cmd) = ([v as f32; 3], [delta as f32; 3]);
        for step in 1..=60 {
            batch.step(&model, &speed_cmd, &steering_cmd);
            let t = step as f64 * 0.1;
            let angle = v * t / radius;
            let (x, y) = (radius * angle.sin(), radius * (1.0 - angle.cos()));
            for i in 0..3 {
                let (bx, by) = (f64::from(batch.x[i]), f64::from(batch.y[i]));
                assert!(
                    (bx - x).hypot(by - y) < 2e-4,
                    "step {step}: ({bx}, {by}) vs ({x}, {y})"
                );
                let yaw = f64::from(batch.sin[i]).atan2(f64::from(batch.cos[i]));
                let expected = (angle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                assert!((yaw - expected).abs() < 1e-4, "step {step}: yaw {yaw}");
            }
        }
    }

    #[test]
    fn steering_is_rate_limited_and_speed_lags_and_is_capped() {
        let vehicle = VehicleModel {
            steering_time_constant_s: 0.0,
            ..Default::default()
        };
        let model = Bicycle::new(&vehicle, 0.1);
        let mut batch = BatchState::with_len(1);
        batch.reset(&VehicleState {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
            speed: 0.0,
            steering: 0.0,
        });
        let (speed, steering) = model.clamp(10.0, 1.0);
        assert_eq!((speed, steering), (6.0, 0.52));
        batch.step(&model, &[speed], &[steering]);
        // 0.45 rad/s for 0.1 s; without a lag the wheels are at the setpoint.
        assert!((batch.steering[0] - 0.045).abs() < 1e-6);
        // The lag asks for (1 - e^-0.2)·6 = 1.09 m/s, the 3 m/s² limit allows 0.3.
        assert!((batch.speed[0] - 0.3).abs() < 1e-6);
    }
}
