# oracle_frontiers (evaluation only): the TRUE frontier heading scores of each camera frame on
# /oracle/heading_scores, in affordance_head's layout, for the closed loop's "true frontiers" oracle row
# (frontier_selector remapped from /affordance/heading_scores onto it).
/**/oracle_frontiers:
  ros__parameters:
    course: ""                    # required: the course file viking_sim drives (its world is the truth)
    # The label parameters of `cargo xtask dataset` (crates/xtask/src/dataset.rs), which `farsight eval` reads
    # back from each dataset.json: goals on a circle of radius_m, planned on cell_m cells.
    radius_m: 150.0               # R of the goal circle [m]
    cell_m: 1.0                   # cell of the planning crop [m]
    goals: 256                    # goals on the circle, at fixed angles from the vehicle's heading
    min_distance_m: 5.0           # frontiers nearer than this say nothing about a heading [m]
    heading_bins: 128             # K bins over [heading_min, heading_max) in base_link [rad], as affordance_head's
    heading_min: -1.5707963267948966
    heading_max: 1.5707963267948966
    camera_mount:                 # camera_link orientation in base_link [rad]: the simulated Viking's camera
      roll: 0.0
      pitch: 0.1
      yaw: 0.0
    # The VFM's input [px] and fit, as radio_features runs them in sim.launch.yaml: the field of view is the
    # part of the image the model sees.
    input_width: 224
    input_height: 126
    fit: crop                     # crop or pad
    odom_max_age_s: 0.2           # a frame whose newest odometry at or before it is older than this gets no scores [s]
    odom_frame: odom              # the simulator's odom is its world's ENU frame (= map)
    base_frame: base_link         # frame of the scores and of the odometry's child
