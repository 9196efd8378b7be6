//! The paper's evaluation protocol around a drive on a course: interventions put the vehicle back on the
//! right route as the operator did, and the episode ends with a JSON report and a top-down PNG.
//! It reads the true cost map, which only evaluation may.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use farsight_courses::agreement::{Agreement, LocalMap, agreement};
use farsight_courses::{
    Course, EpisodeRecorder, EpisodeReport, Intervention, Latency, Outcome, ProtocolParams,
    Referee, Step, render,
};
use farsight_msgs::{CostMap, nav_msgs::msg::MapMetaData, std_msgs::msg::Header};
use farsight_world::{Grid, Pose2, World, truth::true_cost};

#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    #[error("course {course}: no route from the start to the goal on the true map: {reason}")]
    Unplannable { course: String, reason: String },
    #[error("episode report {}: {reason}", path.display())]
    Write { path: PathBuf, reason: String },
}

/// What a pose meant for the episode.
#[derive(Debug, Clone, PartialEq)]
pub enum Judgement {
    Continue,
    /// Put the vehicle at `reset_to` now.
    Intervention(Intervention),
    /// The episode ended; its report was written to these files.
    Finished(Outcome, Vec<PathBuf>),
}

pub struct Episode {
    world: Arc<World>,
    recorder: EpisodeRecorder<Arc<Referee>>,
    true_cost: Grid<f32>,
    report_dir: PathBuf,
    /// The report's track keeps a pose every this many seconds (0: every pose).
    report_every_s: f64,
    written: bool,
    /// The graph's cost map against the truth, every [`AGREEMENT_PERIOD_S`] of episode time.
    agreement: Vec<Agreement>,
    /// Lockstep: each camera frame's wall time to its answer [s].
    answer_latency_s: Vec<f64>,
}

/// How often the cost map's agreement with the true cost is sampled [s of episode time].
const AGREEMENT_PERIOD_S: f64 = 10.0;

/// The oracle's local map is laid out as salon_costmap's by default (`params/salon_costmap.yaml`): this many
/// cells a side, of this size [m], around the vehicle.
pub const TRUE_MAP_CELLS: u32 = 200;
pub const TRUE_MAP_RESOLUTION_M: f64 = 0.5;

impl Episode {
    pub fn new(
        course: &Course,
        world: Arc<World>,
        report_dir: &Path,
        report_every_s: f64,
    ) -> Result<Self, EpisodeError> {
        let cost = true_cost(&world, course.lethal_slope_rad());
        let referee = Referee::new(course, &cost, ProtocolParams::default()).map_err(|e| {
            EpisodeError::Unplannable {
                course: course.name.clone(),
                reason: e.to_string(),
            }
        })?;
        Ok(Self {
            world,
            recorder: EpisodeRecorder::new(Arc::new(referee), "viking_sim"),
            true_cost: cost,
            report_dir: report_dir.to_owned(),
            report_every_s,
            written: false,
            agreement: Vec::new(),
            answer_latency_s: Vec::new(),
        })
    }

    /// Judges the vehicle's pose at simulation time `t_s`.
    pub fn judge(&mut self, t_s: f64, pose: Pose2) -> Result<Judgement, EpisodeError> {
        match self.recorder.record(t_s, pose) {
            Step::Continue => Ok(Judgement::Continue),
            Step::Intervention(i) => Ok(Judgement::Intervention(i)),
            Step::Finished(_) if self.written => Ok(Judgement::Continue),
            Step::Finished(outcome) => Ok(Judgement::Finished(outcome, self.write()?)),
        }
    }

    pub fn referee(&self) -> &Referee {
        self.recorder.referee()
    }

    pub fn report(&self) -> EpisodeReport {
        let report = EpisodeReport {
            costmap_agreement: self.agreement.clone(),
            answer_latency: Latency::of(&self.answer_latency_s),
            ..self.recorder.report()
        };
        if self.report_every_s > 0.0 {
            report.thinned(self.report_every_s)
        } else {
            report
        }
    }

    /// Lockstep: the graph answered a camera frame `seconds` (wall clock) after it was sent.
    pub fn observe_answer(&mut self, seconds: f64) {
        self.answer_latency_s.push(seconds);
    }

    /// Compares the graph's cost map with the true cost (evaluation only: the result goes into the report,
    /// never back into the graph), at most once per [`AGREEMENT_PERIOD_S`].
    pub fn observe_costmap(&mut self, t_s: f64, map: &CostMap) {
        let t = self.recorder.episode_time(t_s);
        if self
            .agreement
            .last()
            .is_some_and(|a| t - a.time_s < AGREEMENT_PERIOD_S)
        {
            return;
        }
        let info = &map.info;
        let local = LocalMap {
            origin: [info.origin.position.x, info.origin.position.y],
            resolution: f64::from(info.resolution),
            width: info.width as usize,
            height: info.height as usize,
            cost: &map.cost,
        };
        if map.cost.len() != local.width * local.height {
            return;
        }
        if let Some(a) = agreement(&local, &self.true_cost, t) {
            self.agreement.push(a);
        }
    }

    /// The true cost around `(x, y)` (odom is the world's frame in the simulator) as a CostMap stamped
    /// `header`: [`TRUE_MAP_CELLS`]² cells, the origin on a multiple of the cell size as salon's; off the world
    /// lethal (1), as the true cost's edge is.
    pub fn true_local_map(&self, x: f64, y: f64, header: Header) -> CostMap {
        let (n, res) = (TRUE_MAP_CELLS, TRUE_MAP_RESOLUTION_M);
        let half = 0.5 * f64::from(n) * res;
        let ox = ((x - half) / res).floor() * res;
        let oy = ((y - half) / res).floor() * res;
        let cost = (0..n)
            .flat_map(|row| (0..n).map(move |col| (row, col)))
            .map(|(row, col)| {
                let cx = ox + (f64::from(col) + 0.5) * res;
                let cy = oy + (f64::from(row) + 0.5) * res;
                self.true_cost.at(cx, cy).copied().unwrap_or(1.0)
            })
            .collect();
        let mut info = MapMetaData {
            map_load_time: header.stamp.clone(),
            resolution: res as f32,
            width: n,
            height: n,
            ..Default::default()
        };
        info.origin.position.x = ox;
        info.origin.position.y = oy;
        info.origin.orientation.w = 1.0;
        CostMap { header, info, cost }
    }

    /// Writes `<course>.json` and `<course>.png` (the driven path, interventions and the optimal path over
    /// the true cost) into the report folder, once.
    pub fn write(&mut self) -> Result<Vec<PathBuf>, EpisodeError> {
        let report = self.report();
        let fail = |path: &Path, e: &dyn std::fmt::Display| EpisodeError::Write {
            path: path.to_owned(),
            reason: e.to_string(),
        };
        std::fs::create_dir_all(&self.report_dir).map_err(|e| fail(&self.report_dir, &e))?;
        let json = self.report_dir.join(format!("{}.json", report.course));
        std::fs::write(&json, report.to_json()).map_err(|e| fail(&json, &e))?;
        let png = self.report_dir.join(format!("{}.png", report.course));
        render::episode_figure(
            &self.world,
            &self.true_cost,
            self.recorder.referee(),
            &[&report],
            0.5,
        )
        .save(&png)
        .map_err(|e| fail(&png, &e))?;
        self.written = true;
        Ok(vec![json, png])
    }
}

impl Drop for Episode {
    /// A node stopped mid-episode still leaves its (unfinished) report: nothing is lost silently.
    fn drop(&mut self) {
        if !self.written {
            match self.write() {
                Ok(files) => tracing::info!("unfinished episode written to {}", files[0].display()),
                Err(e) => tracing::error!("{e}"),
            }
        }
    }
}
