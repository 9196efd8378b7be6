//! The Viking as a kinematic bicycle behind a drive-by-wire bridge: commands are clamped, rate-limited and lagged
//! like the real actuators, a watchdog brakes to a stop when the commands stop, and the body follows the ground.
//!
//! Time advances on a fixed grid of substeps from the start time (integer nanoseconds), and a command takes effect
//! at the first substep that starts at or after its arrival. So the state depends only on the commands and their
//! times, never on how the caller slices `advance_to`: the lockstep test's bit-identical replays rest on that.

use crate::params::{Checker, InvalidParams};
pub use farsight_world::Pose2;
use farsight_world::{Material, World};
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::f64::consts::PI;
use std::time::Duration;

/// How far from where a map edge stopped it the vehicle must get before another `MapEdge` is reported [m].
const MAP_EDGE_CLEARANCE_M: f64 = 0.5;

/// Standard gravity [m/s²].
pub const GRAVITY: f64 = 9.806_65;

/// Vehicle parameters; the defaults are the Viking's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Rear axle to front axle [m]. `base_link` is the middle of the rear axle, on the ground.
    pub wheelbase_m: f64,
    /// Between the left and right wheel contacts [m].
    pub track_m: f64,
    /// Front wheel angle limit, either side [rad].
    pub max_steering_rad: f64,
    /// Steering actuator rate limit [rad/s].
    pub max_steering_rate_rad_s: f64,
    /// First-order lag of the steering actuator behind its rate-limited setpoint [s].
    pub steering_time_constant_s: f64,
    /// Forward speed limit [m/s].
    pub max_speed_m_s: f64,
    /// Reverse speed limit, as a magnitude [m/s].
    pub max_reverse_speed_m_s: f64,
    /// First-order lag of the speed behind the commanded speed [s].
    pub speed_time_constant_s: f64,
    /// Most speed gained per second [m/s²].
    pub max_acceleration_m_s2: f64,
    /// Most speed lost per second, also what the watchdog brakes with [m/s²].
    pub max_braking_m_s2: f64,
    /// The watchdog brakes to a stop when no command came for this long [s].
    pub command_timeout_s: f64,
    /// Integration step [s]; rounded to whole nanoseconds.
    pub substep_s: f64,
    /// Ground steeper than this under the wheels is lethal [rad].
    pub lethal_slope_rad: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            wheelbase_m: 3.0,
            track_m: 1.44,
            max_steering_rad: 0.52,
            max_steering_rate_rad_s: 0.45,
            steering_time_constant_s: 0.1,
            max_speed_m_s: 6.0,
            max_reverse_speed_m_s: 2.0,
            speed_time_constant_s: 0.5,
            max_acceleration_m_s2: 3.0,
            max_braking_m_s2: 5.0,
            command_timeout_s: 0.25,
            substep_s: 0.001,
            lethal_slope_rad: farsight_world::truth::DEFAULT_LETHAL_SLOPE_RAD,
        }
    }
}

impl VehicleParams {
    pub fn validate(&self) -> Result<(), InvalidParams> {
        let mut c = Checker::default();
        c.positive("wheelbase_m", self.wheelbase_m);
        c.positive("track_m", self.track_m);
        c.range("max_steering_rad", self.max_steering_rad, 1e-3, 1.5);
        c.positive("max_steering_rate_rad_s", self.max_steering_rate_rad_s);
        c.non_negative("steering_time_constant_s", self.steering_time_constant_s);
        c.positive("max_speed_m_s", self.max_speed_m_s);
        c.non_negative("max_reverse_speed_m_s", self.max_reverse_speed_m_s);
        c.non_negative("speed_time_constant_s", self.speed_time_constant_s);
        c.positive("max_acceleration_m_s2", self.max_acceleration_m_s2);
        c.positive("max_braking_m_s2", self.max_braking_m_s2);
        c.positive("command_timeout_s", self.command_timeout_s);
        c.range("substep_s", self.substep_s, 1e-4, 0.01);
        c.range("lethal_slope_rad", self.lethal_slope_rad, 0.0, PI / 2.0);
        c.finish()
    }
}

/// What `ackermann_msgs/AckermannDrive` asks for (jerk is not modelled, so it is not here).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveCommand {
    /// Front wheel angle, left positive [rad].
    pub steering_angle: f64,
    /// Steering rate magnitude [rad/s]; 0 means as fast as the actuator allows.
    pub steering_angle_velocity: f64,
    /// Forward speed, negative to reverse [m/s].
    pub speed: f64,
    /// Acceleration magnitude (speeding up or braking) [m/s²]; 0 means the actuator's limits.
    pub acceleration: f64,
}

/// Why the ground under the wheels is lethal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lethal {
    Material(Material),
    /// The slope of the ground plane under the wheels [rad].
    Slope(f64),
}

/// Something the caller must see and may act on (an intervention, a reset, a diagnostic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind {
    /// No command for `command_timeout_s`: the bridge brakes to a stop and ignores stale commands.
    WatchdogTripped,
    /// A command arrived after a watchdog stop.
    WatchdogCleared,
    /// The next step would have put a wheel off the map: the vehicle stopped at the edge (it may creep up to it
    /// or turn or back away; the event comes again only after it got half a metre away).
    MapEdge,
    /// A wheel is on lethal ground. The vehicle keeps going: the caller decides what that costs.
    EnteredLethal(Lethal),
    LeftLethal,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleEvent {
    /// Start of the substep where it happened.
    pub time: Duration,
    pub kind: EventKind,
}

/// The vehicle's true state (the `base_link` pose in the world's ENU frame and what the actuators do).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    pub time: Duration,
    pub x: f64,
    pub y: f64,
    /// Ground height under the rear axle [m].
    pub z: f64,
    /// REP 103 angles, applied yaw, then pitch, then roll [rad]; pitch is positive nose down.
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
    /// Along base_link x [m/s].
    pub speed: f64,
    /// Actual front wheel angle [rad].
    pub steering: f64,
    /// Rate of change of `speed` over the last substep [m/s²].
    pub acceleration: f64,
    /// Euler angle rates over the last substep [rad/s].
    pub roll_rate: f64,
    pub pitch_rate: f64,
    pub yaw_rate: f64,
    /// Mean `Material::roughness_m` under the four wheels [m].
    pub roughness_m: f64,
    pub watchdog_tripped: bool,
    pub lethal: Option<Lethal>,
    /// Stopped by a map edge and not yet away from it.
    pub at_map_edge: bool,
}

impl VehicleState {
    /// base_link in the world (ENU) frame.
    pub fn orientation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_euler_angles(self.roll, self.pitch, self.yaw)
    }

    /// Angular velocity in base_link [rad/s], from the Euler rates.
    pub fn angular_velocity(&self) -> Vector3<f64> {
        let (sr, cr) = self.roll.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vector3::new(
            self.roll_rate - sp * self.yaw_rate,
            cr * self.pitch_rate + sr * cp * self.yaw_rate,
            -sr * self.pitch_rate + cr * cp * self.yaw_rate,
        )
    }

    /// What an ideal accelerometer at base_link reads [m/s²]: the kinematic acceleration (along the track and
    /// centripetal) minus gravity, so +g up at rest on flat ground. Vibration is the IMU's business.
    pub fn specific_force(&self) -> Vector3<f64> {
        let (sy, cy) = self.yaw.sin_cos();
        let centripetal = self.speed * self.pitch.cos() * self.yaw_rate;
        let world = Vector3::new(-sy * centripetal, cy * centripetal, GRAVITY);
        Vector3::new(self.acceleration, 0.0, 0.0)
            + self.orientation().inverse_transform_vector(&world)
    }
}

/// Why a vehicle could not be made or placed, or a command was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    #[error("invalid vehicle parameters:\n{0}")]
    Params(#[from] InvalidParams),
    #[error("a wheel of the vehicle at ({x}, {y}) would be off the map")]
    OffMap { x: f64, y: f64 },
    #[error("drive command has a non-finite field: {0:?}")]
    NonFinite(DriveCommand),
}

/// The ground under the four wheels, fitted with a plane.
struct Contact {
    z: f64,
    roll: f64,
    pitch: f64,
    roughness_m: f64,
    lethal: Option<Lethal>,
}

/// The simulated vehicle. Pure: the world, commands and times in; state and events out.
#[derive(Debug, Clone)]
pub struct Vehicle {
    params: VehicleParams,
    dt: Duration,
    dt_s: f64,
    /// Fraction of the remaining gap that each first-order lag closes in one substep (exact discretisation).
    speed_alpha: f64,
    steering_alpha: f64,
    /// Steering target after the rate limit, before the actuator lag.
    steering_setpoint: f64,
    /// Where the last `MapEdge` stopped the vehicle; cleared once it is `MAP_EDGE_CLEARANCE_M` away, so that
    /// creeping along the edge does not repeat the event.
    edge_stop: Option<(f64, f64)>,
    /// Commands not yet due, by arrival time.
    pending: VecDeque<(Duration, DriveCommand)>,
    /// The command in force and when it arrived.
    active: Option<(Duration, DriveCommand)>,
    state: VehicleState,
}

impl Vehicle {
    /// A vehicle at rest at `pose` at `time`, watchdog tripped until the first command.
    pub fn new(
        params: VehicleParams,
        world: &World,
        pose: Pose2,
        time: Duration,
    ) -> Result<Self, VehicleError> {
        params.validate()?;
        let dt = Duration::from_nanos((params.substep_s * 1e9).round() as u64);
        let dt_s = dt.as_secs_f64();
        let alpha = |tau: f64| {
            if tau > 0.0 {
                1.0 - (-dt_s / tau).exp()
            } else {
                1.0
            }
        };
        let mut vehicle = Self {
            speed_alpha: alpha(params.speed_time_constant_s),
            steering_alpha: alpha(params.steering_time_constant_s),
            params,
            dt,
            dt_s,
            steering_setpoint: 0.0,
            edge_stop: None,
            pending: VecDeque::new(),
            active: None,
            state: VehicleState {
                time,
                x: 0.0,
                y: 0.0,
                z: 0.0,
                roll: 0.0,
                pitch: 0.0,
                yaw: 0.0,
                speed: 0.0,
                steering: 0.0,
                acceleration: 0.0,
                roll_rate: 0.0,
                pitch_rate: 0.0,
                yaw_rate: 0.0,
                roughness_m: 0.0,
                watchdog_tripped: true,
                lethal: None,
                at_map_edge: false,
            },
        };
        vehicle.place(world, pose)?;
        Ok(vehicle)
    }

    /// Puts the vehicle at rest at `pose` (the operator's reset after an intervention); the clock, the commands
    /// and the watchdog carry on.
    pub fn place(&mut self, world: &World, pose: Pose2) -> Result<(), VehicleError> {
        let c = self
            .contact(world, pose.x, pose.y, pose.yaw)
            .ok_or(VehicleError::OffMap {
                x: pose.x,
                y: pose.y,
            })?;
        self.steering_setpoint = 0.0;
        self.edge_stop = None;
        self.state = VehicleState {
            x: pose.x,
            y: pose.y,
            z: c.z,
            roll: c.roll,
            pitch: c.pitch,
            yaw: wrap_angle(pose.yaw),
            speed: 0.0,
            steering: 0.0,
            acceleration: 0.0,
            roll_rate: 0.0,
            pitch_rate: 0.0,
            yaw_rate: 0.0,
            roughness_m: c.roughness_m,
            lethal: c.lethal,
            at_map_edge: false,
            ..self.state
        };
        Ok(())
    }

    /// Queues a command that arrived at `arrival`; it takes effect at the first substep starting at or after it
    /// (at once if it is already past). Out-of-range values are clamped, as the bridge does; NaN is refused.
    pub fn command(&mut self, cmd: DriveCommand, arrival: Duration) -> Result<(), VehicleError> {
        let fields = [
            cmd.steering_angle,
            cmd.steering_angle_velocity,
            cmd.speed,
            cmd.acceleration,
        ];
        if !fields.iter().all(|v| v.is_finite()) {
            return Err(VehicleError::NonFinite(cmd));
        }
        let at = self.pending.partition_point(|(t, _)| *t <= arrival);
        self.pending.insert(at, (arrival, cmd));
        Ok(())
    }

    /// Integrates every whole substep that ends at or before `until`; returns what happened on the way.
    /// The state's time is then the last substep boundary, at most one substep before `until`.
    pub fn advance_to(&mut self, world: &World, until: Duration) -> Vec<VehicleEvent> {
        let mut events = Vec::new();
        while self.state.time + self.dt <= until {
            self.step_once(world, &mut events);
        }
        events
    }

    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// The fixed integration step.
    pub fn substep(&self) -> Duration {
        self.dt
    }

    fn step_once(&mut self, world: &World, events: &mut Vec<VehicleEvent>) {
        let p = &self.params;
        let t = self.state.time;
        let mut event = |kind| events.push(VehicleEvent { time: t, kind });
        while let Some(&due) = self.pending.front().filter(|(at, _)| *at <= t) {
            self.active = Some(due);
            self.pending.pop_front();
        }
        let command = self
            .active
            .filter(|(at, _)| t.saturating_sub(*at).as_secs_f64() < p.command_timeout_s)
            .map(|(_, cmd)| cmd);
        if command.is_none() != self.state.watchdog_tripped {
            event(if command.is_none() {
                EventKind::WatchdogTripped
            } else {
                EventKind::WatchdogCleared
            });
        }

        let v0 = self.state.speed;
        let speed = match command {
            Some(cmd) => {
                let target = cmd
                    .steering_angle
                    .clamp(-p.max_steering_rad, p.max_steering_rad);
                let rate = limit(cmd.steering_angle_velocity, p.max_steering_rate_rad_s);
                let step = rate * self.dt_s;
                self.steering_setpoint += (target - self.steering_setpoint).clamp(-step, step);

                let target = cmd.speed.clamp(-p.max_reverse_speed_m_s, p.max_speed_m_s);
                let dv = self.speed_alpha * (target - v0);
                let braking = v0 != 0.0 && dv.signum() != v0.signum();
                let actuator = if braking {
                    p.max_braking_m_s2
                } else {
                    p.max_acceleration_m_s2
                };
                let max_dv = limit(cmd.acceleration, actuator) * self.dt_s;
                v0 + dv.clamp(-max_dv, max_dv)
            }
            // Brake to a stop, steering held where it is.
            None => {
                let dv = p.max_braking_m_s2 * self.dt_s;
                if v0 > 0.0 {
                    (v0 - dv).max(0.0)
                } else {
                    (v0 + dv).min(0.0)
                }
            }
        };
        let steering = self.state.steering
            + self.steering_alpha * (self.steering_setpoint - self.state.steering);

        // Exact arc of the rear axle at constant speed and steering over the substep.
        let s = speed * self.dt_s * self.state.pitch.cos();
        let curvature = steering.tan() / p.wheelbase_m;
        let turn = s * curvature;
        let half = 0.5 * turn;
        let chord = if half == 0.0 {
            s
        } else {
            s * half.sin() / half
        };
        let heading = self.state.yaw + half;
        let (x, y, yaw) = (
            self.state.x + chord * heading.cos(),
            self.state.y + chord * heading.sin(),
            wrap_angle(self.state.yaw + turn),
        );

        let contact = self.contact(world, x, y, yaw);
        let st = &mut self.state;
        match contact {
            Some(c) => {
                if c.lethal.is_some() != st.lethal.is_some() {
                    event(match c.lethal {
                        Some(l) => EventKind::EnteredLethal(l),
                        None => EventKind::LeftLethal,
                    });
                }
                st.roll_rate = (c.roll - st.roll) / self.dt_s;
                st.pitch_rate = (c.pitch - st.pitch) / self.dt_s;
                st.yaw_rate = turn / self.dt_s;
                st.acceleration = (speed - v0) / self.dt_s;
                (st.x, st.y, st.z, st.yaw) = (x, y, c.z, yaw);
                (st.roll, st.pitch) = (c.roll, c.pitch);
                (st.speed, st.roughness_m, st.lethal) = (speed, c.roughness_m, c.lethal);
                self.edge_stop = self
                    .edge_stop
                    .filter(|&(ex, ey)| (x - ex).hypot(y - ey) < MAP_EDGE_CLEARANCE_M);
            }
            None => {
                if self.edge_stop.is_none() {
                    event(EventKind::MapEdge);
                    self.edge_stop = Some((st.x, st.y));
                }
                st.acceleration = -v0 / self.dt_s;
                (st.roll_rate, st.pitch_rate, st.yaw_rate) = (0.0, 0.0, 0.0);
                st.speed = 0.0;
            }
        }
        let st = &mut self.state;
        st.at_map_edge = self.edge_stop.is_some();
        st.steering = steering;
        st.watchdog_tripped = command.is_none();
        st.time = t + self.dt;
    }

    /// Samples the ground under the four wheels (rear axle at (x, y)); `None` if any is off the map.
    fn contact(&self, world: &World, x: f64, y: f64, yaw: f64) -> Option<Contact> {
        let (l, w) = (self.params.wheelbase_m, self.params.track_m);
        let (sy, cy) = yaw.sin_cos();
        // Rear-left, rear-right, front-left, front-right.
        let wheels = [(0.0, 0.5 * w), (0.0, -0.5 * w), (l, 0.5 * w), (l, -0.5 * w)];
        let mut h = [0.0; 4];
        let mut roughness = 0.0;
        let mut lethal_material = None;
        for (i, (fwd, left)) in wheels.into_iter().enumerate() {
            let (wx, wy) = (x + fwd * cy - left * sy, y + fwd * sy + left * cy);
            h[i] = world.height_at(wx, wy)?;
            let m = world.material_at(wx, wy)?;
            roughness += 0.25 * m.roughness_m();
            if m.is_lethal() && lethal_material.is_none() {
                lethal_material = Some(m);
            }
        }
        // Least-squares plane through the four contacts: height gained per metre forward and per metre left.
        let forward = ((h[2] + h[3]) - (h[0] + h[1])) / (2.0 * l);
        let leftward = ((h[0] + h[2]) - (h[1] + h[3])) / (2.0 * w);
        let slope = forward.hypot(leftward).atan();
        let lethal = match lethal_material {
            Some(m) => Some(Lethal::Material(m)),
            None => (slope > self.params.lethal_slope_rad).then_some(Lethal::Slope(slope)),
        };
        Some(Contact {
            z: 0.5 * (h[0] + h[1]),
            // The body z axis is the plane's normal, with yaw kept: see `VehicleState` for the angle order.
            roll: (leftward / (1.0 + forward * forward + leftward * leftward).sqrt()).asin(),
            pitch: -forward.atan(),
            roughness_m: roughness,
            lethal,
        })
    }
}

/// A requested magnitude capped by the actuator's; 0 asks for the actuator's.
fn limit(requested: f64, actuator: f64) -> f64 {
    if requested == 0.0 {
        actuator
    } else {
        requested.abs().min(actuator)
    }
}

/// Into (-π, π]; angles already there are returned bit for bit.
fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        a
    } else {
        PI - (PI - a).rem_euclid(2.0 * PI)
    }
}
