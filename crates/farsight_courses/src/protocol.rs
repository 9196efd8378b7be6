//! The paper's evaluation protocol, judged with the privileged cost-to-go on the true map.
//!
//! An episode ends when the vehicle is within the goal tolerance, or when the time limit is spent (operator time
//! included). An intervention is counted when
//! - **lethal**: the vehicle's footprint (a disc of [`ProtocolParams::vehicle_radius_m`]) touches a lethal cell of
//!   the true map, or it leaves the map; or
//! - **dead end**: it has committed to a route with no continuation to the goal that does not double back. With
//!   `V` the cost-to-go and `a` the pose since the last reset where `V` was lowest (the best point it reached, i.e.
//!   the last decision point it passed correctly), this is when `V(now) − V(a)` exceeds
//!   [`ProtocolParams::commit_rise`] *and* the vehicle has driven at least [`ProtocolParams::commit_distance_m`]
//!   since `a`. Along any route that still leads on to the goal `V` keeps falling (going on is cheaper than coming
//!   back), so a rising `V` means the cheapest way on is back the way it came: a cul-de-sac, or a main trail
//!   followed past its turn-off. The distance condition ignores wiggles; the rise threshold ignores short
//!   detours.
//!
//! Either way the operator drives the vehicle back along its own track to `a` and then `reset_past_m` along the
//! optimal path from `a` (just past the wrong decision, on the right route) and hands it back; that drive at
//! [`ProtocolParams::operator_speed_mps`] plus [`ProtocolParams::operator_overhead_s`] is added to the episode
//! time, as the paper counts the operator's time.

use serde::{Deserialize, Serialize};

use farsight_world::Grid;

use crate::course::{Course, Pose2};
use crate::planner::{self, CostToGo, Path, PlanError};

/// The protocol's knobs; the defaults are what the default courses were chosen with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProtocolParams {
    /// Lethal cells are grown by this much so that a point vehicle stands for the whole ATV (a Viking is 1.6 m
    /// wide).
    pub vehicle_radius_m: f64,
    /// The planner's ε (see [`planner::DEFAULT_EPSILON`]).
    pub epsilon: f64,
    /// Metres driven past the decision point before a rising cost-to-go counts as a commitment.
    pub commit_distance_m: f64,
    /// Rise of the cost-to-go above its best value that counts as a commitment [cost·m]: 2.0 is about 13 m of
    /// trail or 7 m of short grass to be driven back.
    pub commit_rise: f64,
    /// How far past the decision point along the optimal path the operator puts the vehicle [m].
    pub reset_past_m: f64,
    pub operator_speed_mps: f64,
    /// Taking over and handing back [s].
    pub operator_overhead_s: f64,
}

impl Default for ProtocolParams {
    fn default() -> Self {
        Self {
            vehicle_radius_m: 0.8,
            epsilon: planner::DEFAULT_EPSILON,
            commit_distance_m: 10.0,
            commit_rise: 2.0,
            reset_past_m: 5.0,
            operator_speed_mps: 2.0,
            operator_overhead_s: 10.0,
        }
    }
}

/// A course made ready for judging: the inflated true cost, the cost-to-go from its goal and the optimal path.
#[derive(Debug, Clone)]
pub struct Referee {
    pub course: Course,
    pub params: ProtocolParams,
    pub field: CostToGo,
    pub optimal: Path,
}

impl Referee {
    /// `true_cost` is `farsight_world::truth::true_cost` of the course's world.
    pub fn new(
        course: &Course,
        true_cost: &Grid<f32>,
        params: ProtocolParams,
    ) -> Result<Self, PlanError> {
        let inflated = planner::inflate_lethal(true_cost, params.vehicle_radius_m);
        let field = CostToGo::from_goal(&inflated, [course.goal.x, course.goal.y], params.epsilon)?;
        let start = course.start.xy();
        let optimal = field
            .path_from(start)
            .ok_or(PlanError::Unreachable(start[0], start[1]))?;
        Ok(Self {
            course: course.clone(),
            params,
            field,
            optimal,
        })
    }

    /// The point `reset_past_m` along the optimal path from `from`, heading along that path.
    fn reset_pose(&self, from: [f64; 2]) -> Pose2 {
        let path = self
            .field
            .path_from(from)
            .expect("the decision point reaches the goal: its cost-to-go is finite");
        // The heading over the next few metres, not of one grid step, which is a multiple of 45°.
        let ([x, y], _) = path.point_at(self.params.reset_past_m);
        let ([ax, ay], _) = path.point_at(self.params.reset_past_m + 3.0);
        let yaw = if (ax, ay) == (x, y) {
            path.point_at(self.params.reset_past_m).1
        } else {
            (ay - y).atan2(ax - x)
        };
        Pose2 { x, y, yaw }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// The footprint touched lethal terrain.
    Lethal,
    /// The vehicle left the map.
    OffMap,
    /// Committed to a route that leads on to the goal only by doubling back.
    DeadEnd,
}

/// One operator intervention.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Intervention {
    /// Simulation time of the pose that triggered it [s].
    pub t_s: f64,
    /// Episode time at that moment, earlier operator time included [s].
    pub episode_s: f64,
    pub position: [f64; 2],
    pub reason: Reason,
    /// Where the vehicle should have decided differently (the best pose since the last reset).
    pub decision_point: [f64; 2],
    /// Where the operator hands the vehicle back; the caller must put it there.
    pub reset_to: Pose2,
    /// Operator time added to the episode [s].
    pub lost_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Goal,
    TimeLimit,
    /// Recording stopped before either.
    Unfinished,
}

/// What one recorded pose meant.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    Continue,
    /// Put the vehicle at `reset_to` before the next pose.
    Intervention(Intervention),
    Finished(Outcome),
}

/// The JSON report of one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeReport {
    pub course: String,
    pub driver: String,
    pub outcome: Outcome,
    /// Episode time, operator time included [s].
    pub time_s: f64,
    pub interventions: Vec<Intervention>,
    /// Distance the vehicle drove itself (not the operator) [m].
    pub distance_m: f64,
    /// The driven track as `[t, x, y]`, one leg per stretch between interventions.
    pub legs: Vec<Vec<[f64; 3]>>,
    pub optimal_length_m: f64,
    pub optimal_mean_cost: f64,
    pub optimal_path: Vec<[f64; 2]>,
    pub start: Pose2,
    pub goal: [f64; 2],
    /// The local cost map's rank agreement with the true cost, sampled through the episode (a simulator that
    /// listens to the graph's cost map fills it in).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub costmap_agreement: Vec<crate::agreement::Agreement>,
    /// Lockstep only: how long (wall clock) the graph took from each camera frame to its command.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub answer_latency: Option<Latency>,
}

/// A latency distribution: how many samples, the median, the 95th percentile and the largest [s].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Latency {
    pub samples: usize,
    pub p50_s: f64,
    pub p95_s: f64,
    pub max_s: f64,
}

impl Latency {
    /// Nearest-rank percentiles of `samples`; `None` without any.
    pub fn of(samples: &[f64]) -> Option<Self> {
        if samples.is_empty() {
            return None;
        }
        let mut sorted = samples.to_vec();
        sorted.sort_by(f64::total_cmp);
        let rank =
            |p: f64| sorted[((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1];
        Some(Self {
            samples: sorted.len(),
            p50_s: rank(0.5),
            p95_s: rank(0.95),
            max_s: sorted[sorted.len() - 1],
        })
    }
}

impl EpisodeReport {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a report always serialises")
    }

    pub fn from_json(text: &str) -> serde_json::Result<Self> {
        serde_json::from_str(text)
    }

    /// The report with its tracks thinned to a pose every `every_s` of simulation time (each leg keeps its first
    /// and last pose) and positions rounded to centimetres: small enough to keep every drive of a table in git,
    /// and still the same picture. Counts, times and distances are the full report's.
    pub fn thinned(&self, every_s: f64) -> Self {
        let cm = |v: f64| (v * 100.0).round() / 100.0;
        let legs = self
            .legs
            .iter()
            .map(|leg| {
                let mut kept: Vec<[f64; 3]> = Vec::new();
                for (i, &[t, x, y]) in leg.iter().enumerate() {
                    let due = kept.last().is_none_or(|&[t0, ..]| t - t0 >= every_s);
                    if due || i + 1 == leg.len() {
                        kept.push([cm(t), cm(x), cm(y)]);
                    }
                }
                kept
            })
            .collect();
        Self {
            legs,
            optimal_path: self
                .optimal_path
                .iter()
                .map(|&[x, y]| [cm(x), cm(y)])
                .collect(),
            ..self.clone()
        }
    }
}

/// Judges one episode pose by pose; see the module documentation for the rules. `R` is `&Referee` for a
/// recorder next to its referee, or `Arc<Referee>` for one that must own it (a simulator's episode).
#[derive(Debug)]
pub struct EpisodeRecorder<R> {
    referee: R,
    driver: String,
    t0: Option<f64>,
    operator_s: f64,
    distance_m: f64,
    legs: Vec<Vec<[f64; 3]>>,
    /// Distance driven in the current leg at each of its samples.
    leg_distance: Vec<f64>,
    /// Index in the current leg of the lowest cost-to-go, and that value.
    best: Option<(usize, f64)>,
    interventions: Vec<Intervention>,
    outcome: Option<Outcome>,
    last_t: f64,
}

impl<R: std::ops::Deref<Target = Referee>> EpisodeRecorder<R> {
    pub fn new(referee: R, driver: &str) -> Self {
        Self {
            referee,
            driver: driver.to_owned(),
            t0: None,
            operator_s: 0.0,
            distance_m: 0.0,
            legs: vec![Vec::new()],
            leg_distance: Vec::new(),
            best: None,
            interventions: Vec::new(),
            outcome: None,
            last_t: 0.0,
        }
    }

    /// The referee judging this episode (its course, optimal path and cost-to-go).
    pub fn referee(&self) -> &Referee {
        &self.referee
    }

    /// Episode time at simulation time `t`: time since the first pose plus operator time.
    pub fn episode_time(&self, t: f64) -> f64 {
        t - self.t0.unwrap_or(t) + self.operator_s
    }

    /// Feeds the pose at simulation time `t` (non-decreasing). After [`Step::Finished`] further poses are
    /// ignored and answered with the same outcome.
    pub fn record(&mut self, t: f64, pose: Pose2) -> Step {
        if let Some(outcome) = self.outcome {
            return Step::Finished(outcome);
        }
        self.t0.get_or_insert(t);
        self.last_t = t;
        let leg = self.legs.last_mut().expect("there is always a leg");
        let prev = leg.last().map(|&[_, x, y]| [x, y]);
        let step = prev.map_or(0.0, |[x, y]| (pose.x - x).hypot(pose.y - y));
        self.distance_m += step;
        let driven = self.leg_distance.last().map_or(0.0, |d| d + step);
        leg.push([t, pose.x, pose.y]);
        self.leg_distance.push(driven);
        let index = leg.len() - 1;

        let course = &self.referee.course;
        if (pose.x - course.goal.x).hypot(pose.y - course.goal.y) <= course.goal_tolerance_m {
            return self.finish(Outcome::Goal);
        }
        if let Some((at, reason)) = self.first_lethal(prev, pose.xy()) {
            return self.intervene(t, at, reason);
        }
        let v = self.referee.field.value_at(pose.x, pose.y);
        let params = &self.referee.params;
        let reason = match self.best {
            Some((at, best)) if v >= best => {
                let committed = driven - self.leg_distance[at] >= params.commit_distance_m;
                (committed && v - best > params.commit_rise).then_some(Reason::DeadEnd)
            }
            _ => {
                if v.is_finite() {
                    self.best = Some((index, v));
                }
                None
            }
        };
        if let Some(reason) = reason {
            return self.intervene(t, pose.xy(), reason);
        }
        if self.episode_time(t) >= self.referee.course.time_limit_s {
            return self.finish(Outcome::TimeLimit);
        }
        Step::Continue
    }

    fn finish(&mut self, outcome: Outcome) -> Step {
        self.outcome = Some(outcome);
        Step::Finished(outcome)
    }

    /// The first point from `from` to `to` (checked every half cell, so that a coarse pose rate cannot step
    /// over a thin obstacle) that is lethal or off the map.
    fn first_lethal(&self, from: Option<[f64; 2]>, to: [f64; 2]) -> Option<([f64; 2], Reason)> {
        let cost = self.referee.field.cost();
        let from = from.unwrap_or(to);
        let len = (to[0] - from[0]).hypot(to[1] - from[1]);
        let n = (2.0 * len / cost.resolution).ceil().max(1.0) as usize;
        (1..=n).find_map(|i| {
            let f = i as f64 / n as f64;
            let p = [
                from[0] + f * (to[0] - from[0]),
                from[1] + f * (to[1] - from[1]),
            ];
            match cost.at(p[0], p[1]) {
                None => Some((p, Reason::OffMap)),
                Some(&c) if planner::is_lethal(c) => Some((p, Reason::Lethal)),
                Some(_) => None,
            }
        })
    }

    fn intervene(&mut self, t: f64, position: [f64; 2], reason: Reason) -> Step {
        let params = &self.referee.params;
        let leg = self.legs.last().expect("there is always a leg");
        // With no pose in this leg that reaches the goal (it began off the course) the operator starts over.
        let (at, decision) = match self.best {
            Some((at, _)) => (at, [leg[at][1], leg[at][2]]),
            None => (0, self.referee.course.start.xy()),
        };
        let reset_to = self.referee.reset_pose(decision);
        let retrace =
            self.leg_distance.last().expect("the leg has this pose") - self.leg_distance[at];
        let lost_s = (retrace + params.reset_past_m) / params.operator_speed_mps
            + params.operator_overhead_s;
        let intervention = Intervention {
            t_s: t,
            episode_s: self.episode_time(t),
            position,
            reason,
            decision_point: decision,
            reset_to,
            lost_s,
        };
        self.operator_s += lost_s;
        self.interventions.push(intervention.clone());
        self.legs.push(vec![[t, reset_to.x, reset_to.y]]);
        self.leg_distance = vec![0.0];
        self.best = Some((0, self.referee.field.value_at(reset_to.x, reset_to.y)));
        if self.episode_time(t) >= self.referee.course.time_limit_s {
            self.outcome = Some(Outcome::TimeLimit);
        }
        Step::Intervention(intervention)
    }

    /// Whether the episode has ended.
    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }

    pub fn interventions(&self) -> &[Intervention] {
        &self.interventions
    }

    /// The report so far ([`Outcome::Unfinished`] while the episode runs).
    pub fn report(&self) -> EpisodeReport {
        let optimal = &self.referee.optimal;
        EpisodeReport {
            course: self.referee.course.name.clone(),
            driver: self.driver.clone(),
            outcome: self.outcome.unwrap_or(Outcome::Unfinished),
            time_s: self.episode_time(self.last_t),
            interventions: self.interventions.clone(),
            distance_m: self.distance_m,
            legs: self
                .legs
                .iter()
                .filter(|l| !l.is_empty())
                .cloned()
                .collect(),
            optimal_length_m: optimal.length_m,
            optimal_mean_cost: optimal.mean_cost,
            optimal_path: optimal.points.clone(),
            start: self.referee.course.start,
            goal: [self.referee.course.goal.x, self.referee.course.goal.y],
            costmap_agreement: Vec::new(),
            answer_latency: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latency_percentiles_are_nearest_rank() {
        let samples: Vec<f64> = (1..=20).rev().map(f64::from).collect();
        let l = Latency::of(&samples).unwrap();
        // Ranks ceil(0.5·20) = 10 and ceil(0.95·20) = 19 of 1..=20.
        assert_eq!(
            (l.samples, l.p50_s, l.p95_s, l.max_s),
            (20, 10.0, 19.0, 20.0)
        );
        assert_eq!(Latency::of(&[0.25]).unwrap().p95_s, 0.25);
        assert!(Latency::of(&[]).is_none());
    }
    use crate::fixtures::{FORK, GOAL, POND, SOUTH_TRAIL_Y, START, referee};

    const SPEED: f64 = 4.0;
    const DT: f64 = 0.25;

    /// Drives the polyline at 4 m/s from `*t`, until the recorder says anything but [`Step::Continue`].
    fn drive(
        rec: &mut EpisodeRecorder<&Referee>,
        referee: &Referee,
        t: &mut f64,
        points: &[[f64; 2]],
    ) -> Step {
        let path = Path::new(points.to_vec(), referee.field.cost());
        let mut s = 0.0;
        loop {
            let (p, yaw) = path.point_at(s);
            let step = rec.record(
                *t,
                Pose2 {
                    x: p[0],
                    y: p[1],
                    yaw,
                },
            );
            if step != Step::Continue || s >= path.length_m {
                return step;
            }
            s += SPEED * DT;
            *t += DT;
        }
    }

    #[test]
    fn a_perfect_drive_has_no_intervention() {
        let referee = referee();
        let mut rec = EpisodeRecorder::new(&referee, "optimal");
        let mut t = 0.0;
        let step = drive(&mut rec, &referee, &mut t, &referee.optimal.points);
        assert_eq!(step, Step::Finished(Outcome::Goal));
        let report = rec.report();
        assert!(report.interventions.is_empty());
        // It stops 5 m short of the goal (on a straight last stretch), at 4 m/s; the recorded distance is the
        // sum of 1 m chords, a little shorter than the grid path's staircase.
        let (arc, d) = (referee.optimal.length_m - 5.0, report.distance_m);
        assert!(d <= arc + SPEED * DT && d >= 0.99 * arc, "{d} vs {arc}");
        assert!(
            (arc / SPEED..arc / SPEED + DT).contains(&report.time_s),
            "{}",
            report.time_s
        );
        // The right route is the southern trail round the lake.
        assert!(
            referee
                .optimal
                .points
                .iter()
                .any(|p| (p[1] - SOUTH_TRAIL_Y).abs() <= 1.5)
        );
    }

    #[test]
    fn a_cul_de_sac_costs_one_intervention_at_the_fork() {
        let referee = referee();
        let mut rec = EpisodeRecorder::new(&referee, "scripted");
        let mut t = 0.0;
        let Step::Intervention(i) =
            drive(&mut rec, &referee, &mut t, &[START, FORK, [100.0, 50.0]])
        else {
            panic!("driving into the causeway must be stopped")
        };
        assert_eq!(i.reason, Reason::DeadEnd);
        let near = |a: [f64; 2], b: [f64; 2], d: f64| (a[0] - b[0]).hypot(a[1] - b[1]) <= d;
        assert!(near(i.decision_point, FORK, 2.0), "{:?}", i.decision_point);
        // Committed at the first 1 m step whose cost-to-go is 2.0 cost·m (13.3 m of trail) above the decision
        // point's, at least 10 m past it.
        let field = &referee.field;
        let v = |p: [f64; 2]| field.value_at(p[0], p[1]);
        let rise = v(i.position) - v(i.decision_point);
        assert!((i.position[1] - 50.0).abs() < 1e-9);
        assert!(rise > 2.0 && v([i.position[0] - 1.0, 50.0]) - v(i.decision_point) <= 2.0);
        assert!((64.0..68.0).contains(&i.position[0]), "{:?}", i.position);
        // Handed back just past the fork on the south-east branch, heading down it.
        let reset = i.reset_to;
        assert!(reset.y < FORK[1] - 3.0 && reset.x > FORK[0], "{reset:?}");
        assert!(field.value_at(reset.x, reset.y) < field.value_at(FORK[0], FORK[1]));
        assert!(
            (reset.yaw - (-35.0f64).atan2(10.0)).abs() < 0.3,
            "{reset:?}"
        );
        let retrace = i.position[0] - i.decision_point[0];
        assert!(
            (i.lost_s - ((retrace + 5.0) / 2.0 + 10.0)).abs() < 0.5,
            "{}",
            i.lost_s
        );

        let rest = field.path_from(reset.xy()).unwrap();
        assert_eq!(
            drive(&mut rec, &referee, &mut t, &rest.points),
            Step::Finished(Outcome::Goal)
        );
        let report = rec.report();
        assert_eq!(report.interventions.len(), 1);
        assert_eq!(report.legs.len(), 2);
        assert!((report.time_s - (t + i.lost_s)).abs() < 1e-9);
    }

    #[test]
    fn driving_into_the_pond_costs_one_intervention() {
        let referee = referee();
        let mut rec = EpisodeRecorder::new(&referee, "scripted");
        let mut t = 0.0;
        let veer = [
            START,
            FORK,
            [60.0, SOUTH_TRAIL_Y],
            [100.0, SOUTH_TRAIL_Y],
            [105.0, 24.0],
        ];
        let Step::Intervention(i) = drive(&mut rec, &referee, &mut t, &veer) else {
            panic!("the pond must stop it")
        };
        assert_eq!(i.reason, Reason::Lethal);
        // The footprint (0.8 m) touches the water's first cell row (y = 19).
        let [x, y] = i.position;
        assert!((POND[0][0] - 1.0..POND[1][0]).contains(&x), "{x}");
        assert!((POND[0][1] - 1.3..POND[0][1]).contains(&y), "{y}");
        assert!(
            (i.reset_to.y - SOUTH_TRAIL_Y).abs() < 2.0,
            "{:?}",
            i.reset_to
        );
        assert!(i.reset_to.x > i.decision_point[0], "{i:?}");
        let rest = referee.field.path_from(i.reset_to.xy()).unwrap();
        assert_eq!(
            drive(&mut rec, &referee, &mut t, &rest.points),
            Step::Finished(Outcome::Goal)
        );
        assert_eq!(rec.interventions().len(), 1);
    }

    #[test]
    fn standing_still_runs_out_of_time_and_the_report_round_trips() {
        let referee = referee();
        let mut rec = EpisodeRecorder::new(&referee, "parked");
        let mut t = 10.0;
        while rec.record(t, referee.course.start) == Step::Continue {
            t += 1.0;
        }
        assert_eq!(rec.outcome(), Some(Outcome::TimeLimit));
        assert_eq!(t, 10.0 + referee.course.time_limit_s);
        assert_eq!(
            rec.record(t + 1.0, referee.course.start),
            Step::Finished(Outcome::TimeLimit)
        );
        let report = rec.report();
        assert_eq!(report.distance_m, 0.0);
        assert_eq!(report.goal, GOAL);
        assert_eq!(EpisodeReport::from_json(&report.to_json()).unwrap(), report);
    }

    #[test]
    fn a_report_with_interventions_round_trips() {
        let referee = referee();
        let mut rec = EpisodeRecorder::new(&referee, "scripted");
        let mut t = 0.0;
        drive(&mut rec, &referee, &mut t, &[START, [60.0, 90.0]]);
        let report = rec.report();
        assert_eq!(report.interventions.len(), 1);
        assert_eq!(report.outcome, Outcome::Unfinished);
        let json = report.to_json();
        assert!(json.contains("\"reason\": \"dead_end\""), "{json}");
        assert_eq!(EpisodeReport::from_json(&json).unwrap(), report);
    }

    #[test]
    fn a_thinned_report_keeps_every_legs_ends_and_one_pose_per_interval() {
        let referee = referee();
        let mut rec = EpisodeRecorder::new(&referee, "scripted");
        let mut t = 0.0;
        drive(&mut rec, &referee, &mut t, &[START, [60.0, 90.0]]);
        let full = rec.report();
        let thin = full.thinned(2.0);
        assert_eq!(thin.legs.len(), full.legs.len());
        for (thin_leg, full_leg) in thin.legs.iter().zip(&full.legs) {
            let ends = |l: &Vec<[f64; 3]>| [l[0], l[l.len() - 1]];
            for (a, b) in ends(thin_leg).iter().zip(ends(full_leg)) {
                for k in 0..3 {
                    assert!((a[k] - b[k]).abs() <= 0.005, "{a:?} vs {b:?}");
                }
            }
            // Interior poses are at least 2 s apart; only the last may follow its neighbour sooner.
            for pair in thin_leg[..thin_leg.len() - 1].windows(2) {
                assert!(pair[1][0] - pair[0][0] >= 2.0 - 0.01, "{pair:?}");
            }
            let span = full_leg[full_leg.len() - 1][0] - full_leg[0][0];
            assert!(thin_leg.len() <= (span / 2.0).floor() as usize + 2);
        }
        assert!(
            thin.legs.iter().map(Vec::len).sum::<usize>() < full.legs.iter().map(Vec::len).sum()
        );
        assert_eq!(
            (
                thin.interventions.clone(),
                thin.time_s,
                thin.distance_m,
                thin.outcome
            ),
            (
                full.interventions.clone(),
                full.time_s,
                full.distance_m,
                full.outcome
            )
        );
        assert_eq!(EpisodeReport::from_json(&thin.to_json()).unwrap(), thin);
    }
}
