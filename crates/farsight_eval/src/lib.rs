//! The offline metrics of the paper's evaluation, as a pure library (no I/O but what the caller asks for):
//!
//! - **Table I** (image-space affordance classification) and the classification half of **Table II**
//!   (heading bins): [`roc_auc`], [`average_precision`] and [`Confusion`] (precision, recall, F1), each equal
//!   to scikit-learn's function on the same arrays. A split's numbers pool all its pixels or heading bins
//!   (micro-averaging): concatenate the scores, or add up the [`Confusion`]s of the samples.
//! - **Table II**, goal-conditioned: [`LocalPlanner`] plans over the traversability map cropped to the disc of
//!   radius H around the start, to the boundary point at the predicted frontier heading; [`heading_error`]
//!   compares that path with the privileged global path where each leaves the disc, and
//!   [`modified_hausdorff`] compares the two after [`truncate_to_radius`].
//! - [`Table`] renders such tables as Markdown (best value per row in bold) and one metric of them as a PNG bar
//!   chart.
//!
//! Positions are metres in the map's frame (x along columns, y along rows, cell (col, row) at (col·dx, row·dx)
//! as in `farsight_fmm`); headings are radians from +x towards +y.

mod chart;
mod classify;
mod path;
mod planner;
mod table;

pub use classify::{Confusion, MetricError, average_precision, roc_auc};
pub use path::{
    PathError, REACH_TOLERANCE, Truncated, heading_error, modified_hausdorff, truncate_to_radius,
};
pub use planner::{LocalPlan, LocalPlanner, PlanError, TargetChoice};
pub use table::{Better, Table, TableError};
