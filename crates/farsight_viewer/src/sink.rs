//! The Rerun side: each [`Visual`] as its archetype, logged on the `ros_time` timeline.

use farsight_vision::Pixels;
use rerun::components::{Colormap, ImageFormat, Radius};
use rerun::{
    ChannelDatatype, ColorModel, DepthImage, GridMap, Image, LineStrips3D, Pinhole, Points3D,
    Quaternion, RecordingStream, Scalars, TimeCell, Transform3D, ViewCoordinates,
};

use crate::convert::{Converter, Logged, Pose, ViewerConfig, Visual};
use crate::input::Input;
use farsight_node::Problems;

/// The timeline every message is logged on, at its header stamp.
pub const TIMELINE: &str = "ros_time";

const LINE_RADIUS_UI: f32 = 1.5;
const POINT_RADIUS_UI: f32 = 6.0;

/// Messages in, a Rerun recording out; malformed messages are skipped with one warning per topic and
/// problem.
pub struct Viewer {
    rec: RecordingStream,
    converter: Converter,
    problems: Problems,
}

impl Viewer {
    /// Logs the static part of the scene (up axis, map = odom, camera mount) to `rec`.
    pub fn new(rec: RecordingStream, config: ViewerConfig) -> Self {
        let converter = Converter::new(config);
        for item in converter.statics() {
            let path = item.path;
            if let Err(e) = log(&rec, item, true) {
                tracing::warn!("{path} not logged: {e}");
            }
        }
        Self {
            rec,
            converter,
            problems: Problems::default(),
        }
    }

    /// Shows one message that arrived on `topic` at `received_ns` (ROS time, used where the header has no
    /// stamp); `input` is `Err` for a message that did not decode. True when it was shown.
    pub fn show(&mut self, topic: &str, input: Result<Input, String>, received_ns: i64) -> bool {
        let update = input.and_then(|input| self.converter.convert(&input, received_ns));
        let Some(update) = self.problems.outcome(topic, update) else {
            return false;
        };
        self.rec.set_time(
            TIMELINE,
            TimeCell::from_timestamp_nanos_since_epoch(update.stamp_ns),
        );
        for item in update.items {
            let path = item.path;
            if let Err(e) = log(&self.rec, item, false) {
                tracing::warn!("{path} from {topic} not logged: {e}");
            }
        }
        true
    }

    /// Waits until everything logged so far is in the sink (file, viewer).
    pub fn flush(&self) -> Result<(), rerun::sink::SinkFlushError> {
        self.rec.flush_blocking()
    }
}

fn log(rec: &RecordingStream, item: Logged, static_: bool) -> rerun::RecordingStreamResult<()> {
    let path = item.path;
    let log = |archetype: &dyn rerun::AsComponents| {
        if static_ {
            rec.log_static(path, archetype)
        } else {
            rec.log(path, archetype)
        }
    };
    match item.visual {
        Visual::ZUp => log(&ViewCoordinates::RIGHT_HAND_Z_UP()),
        Visual::Transform(pose) => log(&transform(&pose)),
        Visual::LineStrips { strips, colour } => log(&LineStrips3D::new(strips)
            .with_colors([colour])
            .with_radii([Radius::new_ui_points(LINE_RADIUS_UI)])),
        Visual::Points { points, colour } => log(&Points3D::new(points)
            .with_colors([colour])
            .with_radii([Radius::new_ui_points(POINT_RADIUS_UI)])),
        Visual::Pinhole {
            focal: [fx, fy],
            principal: [cx, cy],
            resolution,
        } => log(
            &Pinhole::new([[fx, 0.0, 0.0], [0.0, fy, 0.0], [cx, cy, 1.0]])
                .with_resolution(resolution.map(|r| r as f32))
                .with_camera_xyz(rerun::components::ViewCoordinates::FLU),
        ),
        Visual::Image {
            width,
            height,
            pixels,
            data,
        } => {
            let model = match pixels {
                Pixels::Rgb => ColorModel::RGB,
                Pixels::Bgr => ColorModel::BGR,
                Pixels::Mono => ColorModel::L,
            };
            log(&Image::from_color_model_and_bytes(
                data,
                [width, height],
                model,
                ChannelDatatype::U8,
            ))
        }
        Visual::Heatmap {
            width,
            height,
            values,
        } => {
            let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
            log(
                &DepthImage::from_data_type_and_bytes(bytes, [width, height], ChannelDatatype::F32)
                    .with_meter(1.0)
                    .with_colormap(Colormap::Viridis)
                    .with_depth_range([0.0, 1.0]),
            )
        }
        Visual::Grid {
            width,
            height,
            cell_size,
            origin,
            rgba,
        } => log(&GridMap::new(
            rgba,
            ImageFormat::from_color_model([width, height], ColorModel::RGBA, ChannelDatatype::U8),
            cell_size,
        )
        .with_translation(origin.translation)
        .with_quaternion(Quaternion::from_xyzw(origin.rotation_xyzw))),
        Visual::Scalar(value) => log(&Scalars::single(value)),
    }
}

fn transform(pose: &Pose) -> Transform3D {
    Transform3D::from_translation_rotation(
        pose.translation,
        Quaternion::from_xyzw(pose.rotation_xyzw),
    )
}
