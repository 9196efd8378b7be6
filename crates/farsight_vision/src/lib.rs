//! Camera images into model tensors, shared by the perception nodes (radio_features, affordance_head).
//!
//! - [`frame`]: sensor_msgs/Image (rgb8, bgr8, mono8) and CompressedImage (jpeg, png) as borrowed pixels.
//! - [`geometry`]: where the model's input lies in the image (centre crop or pad to the model's aspect) and the
//!   CameraInfo that describes what the model saw.
//! - [`preprocess`]: bilinear resize (fast_image_resize, PIL's convolution) and normalisation into NCHW f32.
//! - [`model`]: ONNX Runtime sessions through ort (load-dynamic), with execution providers that fall back.

pub mod frame;
pub mod geometry;
pub mod model;
pub mod preprocess;

pub use frame::{Frame, FrameError, Pixels};
pub use geometry::{Fit, Placement};
pub use model::{Model, ModelError, Provider, environment};
pub use preprocess::{Normalize, Preprocessor};
