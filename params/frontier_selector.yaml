# frontier_selector: V_k = A_k·D_k over the heading bins, the best heading, a waypoint at distance H (paper IV-D).
/**/frontier_selector:
  ros__parameters:
    horizon_m: 20.0              # H: waypoint distance along the chosen heading [m]
    costmap_half_width_m: 50.0   # half the local costmap's side; horizon_m must be below it [m]
    goal_sigma_rad: 0.5          # σ of the Gaussian D_k around the goal heading [rad]
    scores_timeout_s: 1.0        # heading scores older than this (stamp vs ROS time) are stale: goal heading
    use_frontiers: true          # false: always the goal heading (the paper's NFE baseline)
    rate_hz: 10.0                # most outputs per second, on odometry stamps [Hz]
    lockstep: false              # viking_sim lockstep: one output per heading scores, from that frame
    fallback_bins: 72            # bins of V_k = D_k over the full circle when no scores are used
    map_to_odom:                 # tf map -> odom: odom's origin [m] and yaw [rad] in map (identity in the simulator)
      x: 0.0
      y: 0.0
      yaw: 0.0
    enu_origin:                  # geodetic ENU origin of the map frame, for GPS goals on /goal_fix
      latitude_deg: 40.465
      longitude_deg: -79.787
      altitude_m: 300.0          # above the WGS84 ellipsoid [m]
    odom_frame: odom
    map_frame: map
    base_frame: base_link        # frame of the heading scores and of the odometry's child
