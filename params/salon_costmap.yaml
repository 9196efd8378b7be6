# salon_costmap: SALON local traversability costmap (BEV VFM features + vibration-labelled exact GP).
/**/salon_costmap:
  ros__parameters:
    publish_hz: 5.0               # /salon/costmap and /salon/occupancy, wall clock [Hz]
    lockstep: false               # viking_sim lockstep: publish once per FeatureMap instead
    map_cells: 200                # map_cells x map_cells cells around the vehicle, in odom_frame
    resolution: 0.5               # [m]
    odom_frame: odom
    camera_mount:                 # camera_link in base_link (the simulator's): xyz [m], rpy [rad]
      x: 1.5
      y: 0.0
      z: 1.6
      roll: 0.0
      pitch: 0.1
      yaw: 0.0
    lidar_mount:                  # lidar_link in base_link (the simulator's)
      x: 1.0
      y: 0.0
      z: 1.95
      roll: 0.0
      pitch: 0.0
      yaw: 0.0
    ema_alpha: 0.3                # weight of a scan's mean descriptor in a cell's EMA
    max_feature_age_s: 0.25       # a FeatureMap serves scans at most this far from its stamp [s]
    pose_buffer_s: 2.0            # odometry kept for pose look-ups [s]
    max_pose_gap_s: 0.1           # nearest odometry must be this close to a stamp [s]
    clearance_height_m: 2.5       # points higher above base_link are canopy: ignored [m]
    step_threshold_m: 0.5         # LiDAR height span (max - min) in a cell above this is lethal [m]
    clusters: 16                  # cosine k-means centres = descriptor length
    kmeans_samples: 2048          # features (under LiDAR points) collected before the one fit
    kmeans_iterations: 30
    kmeans_seed: 7
    imu_rate_hz: 100.0
    imu_window_s: 1.0             # Welch window [s]
    welch_nperseg: 50             # Hann segments of 50 samples, 25 overlap (scipy defaults otherwise)
    vibration_scale: 3.0          # cost = min(1, sqrt(sum weight * band power) / scale) [m/s^2 RMS]
    min_label_speed: 0.3          # tyre cells are labelled above this speed [m/s]
    label_period_s: 0.5           # one label (and GP refit) per period while driving [s]
    wheelbase_m: 3.0              # base_link at the rear axle
    track_m: 1.44
    buffer_size: 400              # GP training samples
    gp_lengthscale: 0.3           # RBF lengthscale, descriptor units
    gp_signal_variance: 0.1
    gp_noise_variance: 0.005
    gp_min_samples: 10            # fewer samples: known cells get unknown_cost
    predict_budget: 1500          # cells re-predicted per update at most (changed ones first)
    risk: 0.5                     # known cell cost = mean + risk * std
    unknown_cost: -1.0            # cost without features, [0,1]; negative = NaN (unknown)
