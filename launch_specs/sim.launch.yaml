# The whole graph on the simulated Viking: viking_sim and the five nodes, all on the simulator's /clock.
#   farsight launch launch_specs/sim.launch.yaml course:=courses/course_1.yaml
# When the course's episode is over, viking_sim writes its report (<report_dir>/<course>.json and .png) and
# ends, and with it the launch (on_exit: shutdown).
launch:
- arg:
    name: course
    default: courses/course_1.yaml
    description: the course to drive (world, start, goal)
- arg:
    name: time_mode
    default: lockstep
    description: realtime, fast or lockstep (the world waits for each camera frame's command)
- arg:
    name: lockstep
    default: "true"
    description: the nodes answer each camera frame once, from that frame (with time_mode lockstep a drive is causal and repeatable); false, they run on their timers
- arg:
    name: camera
    default: 512x272
    description: camera resolution, 1024x544, 512x272 or 256x136
- arg:
    name: report_dir
    default: episodes
    description: where the episode report goes
- arg:
    name: report_every_s
    default: "0.0"
    description: the report's track keeps a pose every this many seconds (0.0 every pose; cargo xtask closed-loop uses 0.5)
- arg:
    name: model_path
    default: $(find-pkg-share farsight)/.cache/models/dinov2_vits14_backbone.onnx
    description: the VFM as ONNX (default the DINOv2-S/14 backbone made by `cargo xtask setup`)
- arg:
    name: vfm_width
    default: "224"
    description: VFM input width [px], a multiple of the patch size (448 on a GPU)
- arg:
    name: vfm_height
    default: "126"
    description: VFM input height [px], a multiple of the patch size (252 on a GPU)
- arg:
    name: decoder_path
    default: crates/farsight_decoder/trained/affordance_decoder_dinov2_vits14.onnx
    description: affordance_head's decoder (default the trained one; `cargo xtask closed-loop` swaps LRN's, DOS's)
- arg:
    name: noise_seed
    default: "1"
    description: seed of the simulator's sensor noise (the same seeds for every method in a comparison)
- arg:
    name: true_costmap
    default: "false"
    description: evaluation only — viking_sim publishes the true cost around the vehicle on /oracle/costmap
- arg:
    name: costmap_topic
    default: /salon/costmap
    description: the cost map mppi_controller drives on (/oracle/costmap with true_costmap:=true, the oracle rows)
- arg:
    name: salon_lidar_topic
    default: /lidar/points
    description: where salon_costmap reads the LiDAR (a topic nobody publishes stands for a dead LiDAR, in tests)
- arg:
    name: salon_features_topic
    default: /radio/features
    description: where salon_costmap reads the VFM features (likewise, a dead radio_features)
- arg:
    name: true_frontiers
    default: "false"
    description: evaluation only — oracle_frontiers publishes each frame's true frontiers in affordance_head's place
- arg:
    name: perception
    default: "true"
    description: false runs neither radio_features nor salon_costmap — only for the oracle rows that drive on /oracle/costmap and need no features
- arg:
    name: vehicle
    default: "true"
    description: false runs the driving graph alone, for a vehicle elsewhere on the network (the ATV's drivers and bridge, or viking_sim on another host); the launch then runs until SIGINT
- arg:
    name: use_frontiers
    default: "true"
    description: false is the paper's NFE baseline (the waypoint always along the goal heading)
- node:
    pkg: viking_sim
    exec: viking_sim
    name: viking_sim
    if: $(var vehicle)
    on_exit: shutdown
    param:
    - from: params/viking_sim.yaml
    - name: course
      value: $(var course)
    - name: time_mode
      value: $(var time_mode)
    - name: camera
      value: $(var camera)
    - name: report_dir
      value: $(var report_dir)
    - name: report_every_s
      value: $(var report_every_s)
    - name: noise_seed
      value: $(var noise_seed)
    - name: true_costmap
      value: $(var true_costmap)
- node:
    pkg: radio_features
    exec: radio_features
    name: radio_features
    if: $(var perception)
    respawn: "true"
    respawn_delay: 2.0
    param:
    - from: params/radio_features.yaml
    - name: use_sim_time
      value: true
    - name: model_path
      value: $(var model_path)
    - name: input_width
      value: $(var vfm_width)
    - name: input_height
      value: $(var vfm_height)
    - name: threads
      value: 2
- node:
    pkg: affordance_head
    exec: affordance_head
    name: affordance_head
    unless: $(var true_frontiers)
    respawn: "true"
    respawn_delay: 2.0
    param:
    - from: params/affordance_head.yaml
    - name: use_sim_time
      value: true
    - name: camera_mount.pitch
      value: 0.1
    - name: decoder_path
      value: $(var decoder_path)
- node:
    pkg: oracle_frontiers
    exec: oracle_frontiers
    name: oracle_frontiers
    if: $(var true_frontiers)
    respawn: "true"
    respawn_delay: 2.0
    param:
    - from: params/oracle_frontiers.yaml
    - name: use_sim_time
      value: true
    - name: course
      value: $(var course)
    remap:
    - from: /oracle/heading_scores
      to: /affordance/heading_scores
- node:
    pkg: salon_costmap
    exec: salon_costmap
    name: salon_costmap
    if: $(var perception)
    respawn: "true"
    respawn_delay: 1.0
    param:
    - from: params/salon_costmap.yaml
    - name: use_sim_time
      value: true
    - name: lockstep
      value: $(var lockstep)
    remap:
    - from: /lidar/points
      to: $(var salon_lidar_topic)
    - from: /radio/features
      to: $(var salon_features_topic)
- node:
    pkg: frontier_selector
    exec: frontier_selector
    name: frontier_selector
    respawn: "true"
    respawn_delay: 1.0
    param:
    - from: params/frontier_selector.yaml
    - name: use_sim_time
      value: true
    - name: lockstep
      value: $(var lockstep)
    - name: use_frontiers
      value: $(var use_frontiers)
- node:
    pkg: mppi_controller
    exec: mppi_controller
    name: mppi_controller
    respawn: "true"
    respawn_delay: 1.0
    param:
    - from: params/mppi_controller.yaml
    - name: use_sim_time
      value: true
    - name: lockstep
      value: $(var lockstep)
    remap:
    - from: /salon/costmap
      to: $(var costmap_topic)
