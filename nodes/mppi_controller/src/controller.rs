//! The node's core: keeps the newest odometry, cost map and waypoint, and on every tick either commands a
//! stop (an input missing, stale or silent, the waypoint reached, no safe trajectory, a non-finite solution)
//! or runs MPPI and commands the first step of the chosen sequence. When no trajectory tried is safe for
//! `recovery.after_s`, or the vehicle has stalled while driving (less than `recovery.stall_distance_m` in
//! `recovery.stall_s`), it backs up straight over ground the cost map calls passable, then plans again.

use farsight_msgs::{
    CostMap,
    ackermann_msgs::msg::{AckermannDrive, AckermannDriveStamped},
    diagnostic_msgs::msg::{DiagnosticStatus, KeyValue},
    geometry_msgs::msg::{Point, Pose, PoseStamped, Quaternion},
    nav_msgs::msg::{Odometry, Path},
    std_msgs::msg::Header,
    time_of_ns,
};

use crate::critics::Scene;
use crate::grid::Grid;
use crate::inputs::{self, Goal, InputError, Odom, stamp_ns};
use crate::model::VehicleState;
use crate::mppi::Mppi;
use crate::params::MppiParams;

/// Below this speed the steering cannot be told from the yaw rate; the last command stands in for it [m/s].
const STEERING_FROM_YAW_RATE_MIN_SPEED: f64 = 0.5;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    Odometry,
    CostMap,
    Waypoint,
}

impl std::fmt::Display for Input {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Input::Odometry => "odometry",
            Input::CostMap => "costmap",
            Input::Waypoint => "waypoint",
        })
    }
}

/// Why the controller commands a stop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StopReason {
    #[error("no {0} received yet")]
    Missing(Input),
    #[error("{input} is {age_s:.2} s old (deadline {limit_s:.2} s)")]
    Stale {
        input: Input,
        age_s: f64,
        limit_s: f64,
    },
    #[error("{input} last received {since_s:.2} s ago on the wall clock (limit {limit_s:.2} s)")]
    Silent {
        input: Input,
        since_s: f64,
        limit_s: f64,
    },
    #[error("{}", match age_s {
        Some(age) => format!("costmap evidence (LiDAR and features) is {age:.2} s old (deadline {limit_s:.2} s)"),
        None => "the costmap has no LiDAR scan and features behind it yet".to_owned(),
    })]
    StaleEvidence { age_s: Option<f64>, limit_s: f64 },
    #[error("waypoint reached ({distance_m:.2} m away)")]
    WaypointReached { distance_m: f64 },
    #[error("every trajectory tried crosses lethal ground (best cost {cost:.3e})")]
    NoSafePath { cost: f32 },
    #[error("the optimiser produced a non-finite command")]
    NonFinite,
}

impl StopReason {
    /// The input this stop is about, if any.
    pub fn input(&self) -> Option<Input> {
        match self {
            StopReason::Missing(i) => Some(*i),
            StopReason::Stale { input, .. } | StopReason::Silent { input, .. } => Some(*input),
            StopReason::StaleEvidence { .. } => Some(Input::CostMap),
            _ => None,
        }
    }
}

/// What the last tick did.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Driving {
        /// Critic cost of the chosen trajectory.
        cost: f32,
        /// The softmax mean crossed lethal ground and the best sample was driven instead.
        fell_back_to_best: bool,
    },
    Stopped(StopReason),
    /// Backing up: no trajectory tried was safe for `recovery.after_s`, or the vehicle stalled.
    Recovering {
        /// How far it has backed up so far [m].
        backed_m: f64,
        /// Why: it stalled (true), or no trajectory tried was safe.
        stalled: bool,
    },
}

/// A back-up in progress: where it began, and when (ROS time).
#[derive(Debug, Clone, Copy)]
struct Backing {
    from: (f64, f64),
    started_ns: i64,
    stalled: bool,
}

/// One tick's messages.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    pub command: AckermannDriveStamped,
    /// The chosen trajectory, in odom; `None` when stopped.
    pub path: Option<Path>,
}

/// A kept input: its value, its stamp (ROS time) and when it was received (wall clock).
#[derive(Debug, Clone)]
struct Kept<T> {
    value: T,
    stamp_ns: i64,
    received_ns: i64,
}

pub struct Controller {
    params: MppiParams,
    mppi: Mppi,
    odom: Option<Kept<Odom>>,
    costmap: Option<Kept<Grid>>,
    waypoint: Option<Kept<Goal>>,
    /// The command sent last (speed, steering); a stop keeps its steering.
    last_speed: f32,
    last_steering: f32,
    /// ROS time of the last solve, for shifting the warm start.
    last_solve_ns: Option<i64>,
    status: Status,
    /// Since when (ROS time) no trajectory tried has been safe.
    blocked_since_ns: Option<i64>,
    backing: Option<Backing>,
    /// Where and when (ROS time) the vehicle last was `recovery.stall_distance_m` from here while driving.
    progress: Option<(f64, f64, i64)>,
    /// Lockstep: the newest stamp answered, and the stamp waiting for an answer with when (wall clock) it
    /// first arrived.
    answered_ns: i64,
    pending: Option<(i64, i64)>,
}

fn ns_to_s(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

/// The command for `speed` and `steering` at `now_ns`, in `base_frame`.
fn command_message(
    params: &MppiParams,
    now_ns: i64,
    speed: f32,
    steering: f32,
) -> AckermannDriveStamped {
    AckermannDriveStamped {
        header: Header {
            stamp: time_of_ns(now_ns),
            frame_id: params.base_frame.clone(),
        },
        drive: AckermannDrive {
            steering_angle: steering,
            // The rates the model plans with.
            steering_angle_velocity: params.vehicle.max_steering_rate_rad_s as f32,
            speed,
            acceleration: 0.0,
            jerk: 0.0,
        },
    }
}

/// A stop with the wheels straight, built without a controller: what a panicking mppi_controller sends,
/// when its controller's lock may be held.
pub fn stop_command(params: &MppiParams, now_ns: i64) -> AckermannDriveStamped {
    command_message(params, now_ns, 0.0, 0.0)
}

impl Controller {
    /// `params` must have passed `validate()`.
    pub fn new(params: &MppiParams) -> Self {
        Self {
            mppi: Mppi::new(params),
            params: params.clone(),
            odom: None,
            costmap: None,
            waypoint: None,
            last_speed: 0.0,
            last_steering: 0.0,
            last_solve_ns: None,
            status: Status::Stopped(StopReason::Missing(Input::Odometry)),
            blocked_since_ns: None,
            backing: None,
            progress: None,
            answered_ns: i64::MIN,
            pending: None,
        }
    }

    pub fn status(&self) -> &Status {
        &self.status
    }

    /// Odometry received at wall time `received_ns`; a rejected message leaves the kept one as it was.
    pub fn on_odometry(&mut self, msg: &Odometry, received_ns: i64) -> Result<(), InputError> {
        let value = inputs::odometry(msg, &self.params.odom_frame)?;
        self.odom = Some(Kept {
            value,
            stamp_ns: stamp_ns(&msg.header.stamp),
            received_ns,
        });
        Ok(())
    }

    pub fn on_costmap(&mut self, msg: &CostMap, received_ns: i64) -> Result<(), InputError> {
        let value = inputs::costmap(msg, &self.params.odom_frame)?;
        let stamp_ns = stamp_ns(&msg.header.stamp);
        self.costmap = Some(Kept {
            value,
            stamp_ns,
            received_ns,
        });
        self.await_answer(stamp_ns, received_ns);
        Ok(())
    }

    pub fn on_waypoint(&mut self, msg: &PoseStamped, received_ns: i64) -> Result<(), InputError> {
        let value = inputs::waypoint(msg, &self.params.odom_frame)?;
        let stamp_ns = stamp_ns(&msg.header.stamp);
        self.waypoint = Some(Kept {
            value,
            stamp_ns,
            received_ns,
        });
        self.await_answer(stamp_ns, received_ns);
        Ok(())
    }

    /// Lockstep: a cost map or waypoint newer than every answer so far opens (or moves on) the question.
    fn await_answer(&mut self, stamp_ns: i64, received_ns: i64) {
        if stamp_ns > self.answered_ns {
            let since = self.pending.map_or(received_ns, |(_, since)| since);
            let stamp = self.pending.map_or(stamp_ns, |(s, _)| s.max(stamp_ns));
            self.pending = Some((stamp, since));
        }
    }

    /// Lockstep: the command for the pending stamp, once odometry, cost map and waypoint are all at least
    /// that new or `lockstep_wait_s` has passed since it arrived (then what is there decides, and a missing
    /// or stale input gives a stop); the command is stamped with it. `None` while nothing is due.
    pub fn answer(&mut self, wall_ns: i64) -> Option<Output> {
        let (stamp, since) = self.pending?;
        let caught_up = |k: Option<i64>| k.is_some_and(|s| s >= stamp);
        let all_in = caught_up(self.odom.as_ref().map(|k| k.stamp_ns))
            && caught_up(self.costmap.as_ref().map(|k| k.stamp_ns))
            && caught_up(self.waypoint.as_ref().map(|k| k.stamp_ns));
        let waited_s = ns_to_s(wall_ns - since);
        if !all_in && waited_s < self.params.lockstep_wait_s {
            return None;
        }
        self.pending = None;
        self.answered_ns = stamp;
        // Inputs that caught up with the frame are not silent, however long the graph took over it (the
        // world waits meanwhile, so nothing newer is sent).
        Some(self.step(stamp, (!all_in).then_some(wall_ns)))
    }

    /// One control step at ROS time `now_ns` and wall time `wall_ns`: the command to send (stamped `now_ns`)
    /// and the chosen trajectory.
    pub fn tick(&mut self, now_ns: i64, wall_ns: i64) -> Output {
        self.step(now_ns, Some(wall_ns))
    }

    /// A control step; without `wall_ns` the inputs' wall-clock silence is not judged.
    fn step(&mut self, now_ns: i64, wall_ns: Option<i64>) -> Output {
        match self.drive(now_ns, wall_ns) {
            Ok(out) => out,
            Err(reason) => {
                // Standing still on purpose is not a stall.
                self.progress = None;
                self.status = Status::Stopped(reason);
                self.command(now_ns, 0.0, self.last_steering)
            }
        }
    }

    fn drive(&mut self, now_ns: i64, wall_ns: Option<i64>) -> Result<Output, StopReason> {
        let p = &self.params;
        let odom = *fresh(
            &self.odom,
            Input::Odometry,
            p.odom_timeout_s,
            p,
            now_ns,
            wall_ns,
        )?;
        let grid = fresh(
            &self.costmap,
            Input::CostMap,
            p.costmap_timeout_s,
            p,
            now_ns,
            wall_ns,
        )?;
        let evidence_age_s = (grid.evidence_ns > 0).then(|| ns_to_s(now_ns - grid.evidence_ns));
        if evidence_age_s.is_none_or(|age| age.abs() > p.costmap_evidence_timeout_s) {
            return Err(StopReason::StaleEvidence {
                age_s: evidence_age_s,
                limit_s: p.costmap_evidence_timeout_s,
            });
        }
        let goal = *fresh(
            &self.waypoint,
            Input::Waypoint,
            p.waypoint_timeout_s,
            p,
            now_ns,
            wall_ns,
        )?;
        let distance_m = (goal.x - odom.x).hypot(goal.y - odom.y);
        if distance_m < p.goal_tolerance_m {
            return Err(StopReason::WaypointReached { distance_m });
        }
        let r = &p.recovery;
        if let Some(b) = self.backing {
            let backed_m = (odom.x - b.from.0).hypot(odom.y - b.from.1);
            // Three times the time the distance takes: a vehicle that does not move back gives up.
            let within_time = ns_to_s(now_ns - b.started_ns) <= 3.0 * r.distance_m / r.speed_m_s;
            let way_back = r.distance_m - backed_m + r.rear_clearance_m;
            if backed_m < r.distance_m
                && within_time
                && clear_behind(grid, &odom, way_back, r.half_width_m, p)
            {
                return Ok(self.back_up(now_ns, backed_m));
            }
            self.backing = None;
            self.blocked_since_ns = None;
            self.last_solve_ns = None;
        }
        let start = VehicleState {
            x: odom.x,
            y: odom.y,
            yaw: odom.yaw,
            speed: odom.speed,
            steering: self.steering_estimate(&odom),
        };
        match self.last_solve_ns {
            Some(t) => self.mppi.shift(ns_to_s(now_ns - t)),
            None => self.mppi.reset(),
        }
        let (goal_sin, goal_cos) = goal.yaw.sin_cos();
        let scene = Scene {
            grid: grid.view(odom.x, odom.y),
            goal_x: (goal.x - odom.x) as f32,
            goal_y: (goal.y - odom.y) as f32,
            goal_cos: goal_cos as f32,
            goal_sin: goal_sin as f32,
            last_speed_cmd: self.last_speed,
            last_steering_cmd: self.last_steering,
            dt: p.dt_s as f32,
        };
        let solution = self.mppi.solve(&start, &scene);
        self.last_solve_ns = Some(now_ns);
        let path = self.path(now_ns, &start);
        if !(solution.speed.is_finite() && solution.steering.is_finite()) || path.is_none() {
            self.mppi.reset();
            return Err(StopReason::NonFinite);
        }
        let r = &self.params.recovery;
        let way_back_clear = || {
            clear_behind(
                grid,
                &odom,
                r.distance_m + r.rear_clearance_m,
                r.half_width_m,
                &self.params,
            )
        };
        if solution.collides {
            let since_ns = *self.blocked_since_ns.get_or_insert(now_ns);
            if r.after_s > 0.0 && ns_to_s(now_ns - since_ns) >= r.after_s && way_back_clear() {
                return Ok(self.start_backing(&odom, now_ns, false));
            }
            return Err(StopReason::NoSafePath {
                cost: solution.best_sample_cost,
            });
        }
        self.blocked_since_ns = None;
        let anchor = *self.progress.get_or_insert((odom.x, odom.y, now_ns));
        if (odom.x - anchor.0).hypot(odom.y - anchor.1) >= r.stall_distance_m {
            self.progress = Some((odom.x, odom.y, now_ns));
        } else if r.stall_s > 0.0 && ns_to_s(now_ns - anchor.2) >= r.stall_s && way_back_clear() {
            self.progress = None;
            return Ok(self.start_backing(&odom, now_ns, true));
        }
        self.status = Status::Driving {
            cost: solution.cost,
            fell_back_to_best: solution.fell_back_to_best,
        };
        let mut out = self.command(now_ns, solution.speed, solution.steering);
        out.path = path;
        Ok(out)
    }

    /// The last command before the node exits: speed 0, the steering kept.
    pub fn final_stop(&mut self, now_ns: i64) -> Output {
        self.command(now_ns, 0.0, self.last_steering)
    }

    /// Begins backing up from where the vehicle is, because it stalled or because nothing was safe.
    fn start_backing(&mut self, odom: &Odom, now_ns: i64, stalled: bool) -> Output {
        self.backing = Some(Backing {
            from: (odom.x, odom.y),
            started_ns: now_ns,
            stalled,
        });
        self.back_up(now_ns, 0.0)
    }

    /// Straight back at the recovery speed; the plan is void once the vehicle has moved.
    fn back_up(&mut self, now_ns: i64, backed_m: f64) -> Output {
        let stalled = self.backing.is_some_and(|b| b.stalled);
        self.status = Status::Recovering { backed_m, stalled };
        self.mppi.reset();
        let speed = -(self.params.recovery.speed_m_s as f32);
        self.command(now_ns, speed, 0.0)
    }

    /// The front wheel angle the yaw rate implies when moving; else the last command's.
    fn steering_estimate(&self, odom: &Odom) -> f64 {
        let max = self.params.vehicle.max_steering_rad;
        if odom.speed.abs() >= STEERING_FROM_YAW_RATE_MIN_SPEED {
            (odom.yaw_rate * self.params.vehicle.wheelbase_m / odom.speed)
                .atan()
                .clamp(-max, max)
        } else {
            f64::from(self.last_steering)
        }
    }

    /// The chosen trajectory in odom, one pose per step stamped at its time; `None` if any value is not
    /// finite.
    fn path(&self, now_ns: i64, start: &VehicleState) -> Option<Path> {
        let dt_ns = (self.params.dt_s * 1e9).round() as i64;
        let frame = &self.params.odom_frame;
        let mut poses = Vec::with_capacity(self.params.steps as usize);
        for (t, (x, y, c, s)) in self.mppi.path().enumerate() {
            let yaw = f64::from(s).atan2(f64::from(c));
            let (x, y) = (start.x + f64::from(x), start.y + f64::from(y));
            if !(x.is_finite() && y.is_finite() && yaw.is_finite()) {
                return None;
            }
            poses.push(PoseStamped {
                header: Header {
                    stamp: time_of_ns(now_ns + (t as i64 + 1) * dt_ns),
                    frame_id: frame.clone(),
                },
                pose: Pose {
                    position: Point { x, y, z: 0.0 },
                    orientation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: (0.5 * yaw).sin(),
                        w: (0.5 * yaw).cos(),
                    },
                },
            });
        }
        Some(Path {
            header: Header {
                stamp: time_of_ns(now_ns),
                frame_id: frame.clone(),
            },
            poses,
        })
    }

    fn command(&mut self, now_ns: i64, speed: f32, steering: f32) -> Output {
        self.last_speed = speed;
        self.last_steering = steering;
        Output {
            command: command_message(&self.params, now_ns, speed, steering),
            path: None,
        }
    }

    /// The controller's state for /diagnostics: OK while driving or at the waypoint, WARN when stopped for
    /// an input (named by `topic`) or for want of a safe trajectory.
    pub fn diagnostic(
        &self,
        node: &str,
        now_ns: i64,
        topic: impl Fn(Input) -> String,
    ) -> DiagnosticStatus {
        let kv = |key: &str, value: String| KeyValue {
            key: key.into(),
            value,
        };
        let mut values = Vec::new();
        for (input, stamp) in [
            (Input::Odometry, self.odom.as_ref().map(|k| k.stamp_ns)),
            (Input::CostMap, self.costmap.as_ref().map(|k| k.stamp_ns)),
            (Input::Waypoint, self.waypoint.as_ref().map(|k| k.stamp_ns)),
        ] {
            let age = stamp.map_or("never received".into(), |s| {
                format!("{:.3}", ns_to_s(now_ns - s))
            });
            values.push(kv(&format!("{input}_age_s"), age));
        }
        let (level, message) = match &self.status {
            Status::Driving {
                cost,
                fell_back_to_best,
            } => {
                values.push(kv("cost", format!("{cost:.4}")));
                values.push(kv("fell_back_to_best", fell_back_to_best.to_string()));
                (0, "driving".to_owned())
            }
            Status::Recovering { backed_m, stalled } => {
                values.push(kv("backed_m", format!("{backed_m:.2}")));
                let why = if *stalled {
                    "no progress while driving"
                } else {
                    "no safe trajectory"
                };
                (1, format!("backing up: {why}"))
            }
            Status::Stopped(reason) => {
                let level = if matches!(reason, StopReason::WaypointReached { .. }) {
                    0
                } else {
                    1
                };
                let message = match reason.input() {
                    Some(input) => format!("stopped: {reason} on {}", topic(input)),
                    None => format!("stopped: {reason}"),
                };
                (level, message)
            }
        };
        DiagnosticStatus {
            level,
            name: format!("{node}: control"),
            message,
            hardware_id: node.into(),
            values,
        }
    }
}

/// Whether the strip `length` metres straight behind base_link, `half_width` to either side of the centre
/// line, is on the map and free of lethal cells (unknown cells count as free: the vehicle came that way).
fn clear_behind(grid: &Grid, odom: &Odom, length: f64, half_width: f64, p: &MppiParams) -> bool {
    let view = grid.view(odom.x, odom.y);
    let (sin, cos) = odom.yaw.sin_cos();
    let step = 0.5 * grid.resolution;
    let steps = (length / step).ceil() as usize;
    let lethal = p.costmap_critic.lethal_threshold as f32;
    (1..=steps).all(|i| {
        let back = -(i as f64 * step).min(length);
        [-half_width, 0.0, half_width].iter().all(|&side| {
            let x = back * cos - side * sin;
            let y = back * sin + side * cos;
            view.at(x as f32, y as f32)
                .is_some_and(|c| c.is_nan() || c < lethal)
        })
    })
}

/// The kept input when it is there, its stamp within `limit_s` of `now_ns` (either way: a stamp from the
/// future is as suspect as an old one) and it was received within `receive_timeout_s` of `wall_ns` (when
/// given).
fn fresh<'a, T>(
    kept: &'a Option<Kept<T>>,
    input: Input,
    limit_s: f64,
    p: &MppiParams,
    now_ns: i64,
    wall_ns: Option<i64>,
) -> Result<&'a T, StopReason> {
    let k = kept.as_ref().ok_or(StopReason::Missing(input))?;
    let age_s = ns_to_s(now_ns - k.stamp_ns);
    if age_s.abs() > limit_s {
        return Err(StopReason::Stale {
            input,
            age_s,
            limit_s,
        });
    }
    let since_s = wall_ns.map_or(0.0, |wall| ns_to_s(wall - k.received_ns));
    if since_s > p.receive_timeout_s {
        return Err(StopReason::Silent {
            input,
            since_s,
            limit_s: p.receive_timeout_s,
        });
    }
    Ok(&k.value)
}
