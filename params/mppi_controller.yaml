# mppi_controller: MPPI on the Viking's kinematic bicycle, driving to /frontier/waypoint over /salon/costmap.
/**/mppi_controller:
  ros__parameters:
    control_hz: 20.0              # /viking/cmd rate (wall clock) [Hz]
    samples: 2048                 # K control sequences per iteration
    steps: 50                     # T steps per sequence
    dt_s: 0.1                     # rollout step [s] (horizon T·dt = 5 s)
    iterations: 1                 # MPPI iterations per command
    temperature: 1.0              # λ of the softmax over trajectory costs
    speed_std_m_s: 1.0            # Gaussian noise on the speed command [m/s]
    steering_std_rad: 0.3         # Gaussian noise on the steering command [rad]
    noise_correlation: 0.9        # AR(1) step-to-step correlation of the noise, [0, 1)
    seed: 0                       # ChaCha8 noise seed: same seed and inputs, same commands
    threads: 1                    # rollout and critic threads; 1 = on the control thread
    odom_frame: odom              # frame of odometry, cost map and waypoint (others are rejected)
    base_frame: base_link         # frame of the commands
    goal_tolerance_m: 1.0         # stop closer than this to the waypoint [m]
    odom_timeout_s: 0.3           # stop when the odometry stamp is older than this (ROS time) [s]
    costmap_timeout_s: 0.5        # ... the cost map stamp [s]
    waypoint_timeout_s: 1.0       # ... the waypoint stamp [s]
    costmap_evidence_timeout_s: 1.0  # ... the cost map's evidence (info.map_load_time: its LiDAR and features) [s]
    receive_timeout_s: 2.0        # stop when any input was last received longer ago (wall clock) [s]
    lockstep: false               # viking_sim lockstep: one command per frame, from that frame's inputs
    lockstep_wait_s: 2.0          # ... a new stamp waits this long (wall) for the other inputs [s]
    vehicle:                      # the bicycle the rollouts drive (the Viking's values)
      wheelbase_m: 3.0
      max_steering_rad: 0.52
      max_steering_rate_rad_s: 0.45
      steering_time_constant_s: 0.1
      max_speed_m_s: 6.0
      max_reverse_speed_m_s: 0.0  # 0: the controller never plans in reverse
      speed_time_constant_s: 0.5
      max_acceleration_m_s2: 3.0
      max_braking_m_s2: 5.0
    costmap_critic:               # weight × cell cost × metres driven, averaged over body points
      weight: 2.0
      unknown_cost: 0.5           # cost of unknown (NaN) cells
      off_map_cost: 0.8           # cost outside the map
      lethal_threshold: 1.0       # cells at or above are lethal
      lethal_cost: 1000000.0      # per step with a body point on a lethal cell
      body_points_m: [0.0, 1.5, 3.0]  # forward offsets from base_link where the cost is read [m]
      half_width_m: 0.75          # ... on the centre line and this far to either side: the Viking's footprint [m]
    goal_critic:                  # weight × mean distance to the waypoint
      weight: 1.0
    goal_angle_critic:            # weight × (1 - cos(terminal yaw - waypoint yaw)) near the waypoint
      weight: 4.0
      activation_distance_m: 5.0
    smoothness_critic:            # Σ weight × (command change per step)²
      speed_weight: 0.05
      steering_weight: 0.5
    speed_critic:                 # weight × mean (speed - target)², target ramping to 0 at the waypoint
      weight: 0.5
      target_speed_m_s: 4.0
      slow_down_distance_m: 8.0
    recovery:                     # when every trajectory tried is lethal, or stalled: back up straight, then plan again
      after_s: 1.0                # no safe trajectory this long first (ROS time); 0 = never back up [s]
      distance_m: 3.0
      speed_m_s: 1.0
      rear_clearance_m: 1.0       # the way back is read this far beyond distance_m behind the rear axle [m]
      half_width_m: 0.75          # ... on the centre line and this far to either side [m]
      stall_s: 10.0               # also back up after driving this long (ROS time) without moving ... [s]; 0 = never
      stall_distance_m: 0.5       # ... this far [m] (Nav2's progress checker)
