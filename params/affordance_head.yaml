# affordance_head: FeatureMap → decoder heatmap → heading scores (eq. 8 of the paper).
affordance_head:
  ros__parameters:
    # UNTRAINED placeholder until the training pipeline exists: `cargo run -p farsight_decoder --example
    # export_decoder -- .cache/models/affordance_decoder_untrained.onnx` writes it (seeded weights, 384 channels).
    decoder_path: .cache/models/affordance_decoder_untrained.onnx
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
