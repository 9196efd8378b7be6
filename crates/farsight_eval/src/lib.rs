//! The offline metrics of the paper's evaluation, as a pure library (no I/O but what the caller asks for):
//!
//! - **Table I** (image-space affordance classification) and the classification half of **Table II**
//!   (heading bins): [`roc_auc`], [`average_precision`] and [`Confusion`] (precision, recall, F1), each equal
//!   to scikit-learn's function on the same arrays, and [`Tolerant`] precision and recall of bins matched within
//!   a few bins. A split's numbers pool all its pixels or heading bins (micro-averaging): concatenate the scores
//!   (each sample's [`scale_to_max`]), or add up the counts of the samples. [`MethodTally`] does both per
//!   sample; [`ground_truth_mask`] gives the pixels' truth from the renderer's hits.
//! - **Table II**, goal-conditioned: [`LocalPlanner`] plans over the traversability map cropped to the disc of
//!   radius H around the start, to the boundary point at the predicted frontier heading; [`heading_error`]
//!   compares that path with the privileged global path where each leaves the disc, and
//!   [`modified_hausdorff`] compares the two after [`truncate_to_radius`]; [`GoalTask`] does it for one sample,
//!   and [`SplitTally`] keeps the samples where every method has both.
//! - **Table III** (closed loop): [`closed_loop::table_iii`] from the drives' episode reports.
//! - [`Table`] renders such tables as Markdown (best value per row in bold) and one metric of them as a PNG bar
//!   chart; [`Report`] makes Tables I and II, `metrics.json` and the charts from the tallies.
//!
//! Positions are metres in the map's frame (x along columns, y along rows, cell (col, row) at (col·dx, row·dx)
//! as in `farsight_fmm`); headings are radians from +x towards +y.

mod chart;
mod classify;
pub mod closed_loop;
mod goal;
mod mask;
mod path;
mod planner;
pub mod prior_quality;
mod report;
mod table;
mod tally;
mod tolerant;

pub use classify::{Confusion, MetricError, average_precision, roc_auc};
pub use goal::{GoalTask, PathOutcome};
pub use mask::{PathRaster, PixelTruth, ground_truth_mask};
pub use path::{
    PathError, REACH_TOLERANCE, Truncated, heading_error, modified_hausdorff, truncate_to_radius,
};
pub use planner::{LocalPlan, LocalPlanner, PlanError, TargetChoice};
pub use report::{Report, Settings};
pub use table::{Better, Table, TableError};
pub use tally::{MethodTally, Pooled, SplitTally, Summary, scale_to_max};
pub use tolerant::Tolerant;
