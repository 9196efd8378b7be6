# Perception: camera images to VFM features on /radio/features, and those to heading scores on
# /affordance/heading_scores (+ the heatmap on /affordance/heatmap).
#   farsight launch launch_specs/perception.launch.yaml threads:=4
# Camera topics: /camera/image_raw (or /camera/image_raw/compressed) and /camera/camera_info, e.g. from
# viking_sim.launch.yaml or a camera driver.
launch:
- arg:
    name: model_path
    default: $(find-pkg-share farsight)/.cache/models/dinov2_vits14_backbone.onnx
    description: the VFM as ONNX (default the DINOv2-S/14 backbone made by `cargo xtask setup`)
- arg:
    name: threads
    default: "2"
    description: ONNX Runtime intra-op threads
- node:
    pkg: radio_features
    exec: radio_features
    name: radio_features
    respawn: "true"
    respawn_delay: 2.0
    param:
    - from: params/radio_features.yaml
    - name: model_path
      value: $(var model_path)
    - name: threads
      value: $(var threads)
- node:
    pkg: affordance_head
    exec: affordance_head
    name: affordance_head
    respawn: "true"
    respawn_delay: 2.0
    param:
    - from: params/affordance_head.yaml
