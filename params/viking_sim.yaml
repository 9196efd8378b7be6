# viking_sim: the simulated Yamaha Viking and its sensors.
/**/viking_sim:
  ros__parameters:
    course: ""              # a course file (world, start, goal); empty: procedural world_seed, start on a trail
    world_seed: 7
    time_mode: realtime     # realtime | fast (speed_factor x real time, 0 = flat out) | lockstep
    speed_factor: 1.0
    step_hz: 100            # physics step; every rate below must divide it
    imu_hz: 100
    odom_hz: 50
    gps_hz: 10
    camera_hz: 10
    lidar_hz: 10
    camera: 512x272         # 1024x544 (TartanDrive 2.0) | 512x272 | 256x136
    lockstep_timeout_s: 10.0
    noise_seed: 1
    report_dir: episodes    # a course's episode report goes here: <course>.json and <course>.png
    report_every_s: 0.0     # the report's track keeps a pose every this many seconds (0: every pose)
    exit_after_episode: true  # end the node when a course's episode is over
    true_costmap: false       # evaluation only: the true cost around the vehicle on /oracle/costmap (a course)
