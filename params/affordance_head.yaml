# affordance_head: FeatureMap → decoder heatmap → heading scores (eq. 8 of the paper).
affordance_head:
  ros__parameters:
    # The default decoder, trained by `cargo xtask dataset && cargo xtask evaluate` (ours, eq. 9) on DINOv2-S/14
    # features at 224×126 (README, "Training and evaluation"); relative to the working directory.
    decoder_path: crates/farsight_decoder/trained/affordance_decoder_dinov2_vits14.onnx
    onnxruntime_library: ""       # empty: $ORT_DYLIB_PATH
    threads: 1
    heading_bins: 128             # K bins over [heading_min, heading_max) in base_link [rad]
    heading_min: -1.5707963267948966
    heading_max: 1.5707963267948966
    camera_mount:                 # camera_link orientation in base_link [rad] (static transform rpy)
      roll: 0.0
      pitch: 0.0
      yaw: 0.0
    base_frame: base_link
