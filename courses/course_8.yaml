name: course_8
world:
  procedural:
    seed: 33
    size_m:
    - 512.0
    - 512.0
    resolution_m: 0.5
    origin:
      latitude_deg: 40.465
      longitude_deg: -79.787
      altitude_m: 300.0
    forest_density: 0.4
    water: 0.5
    hills_amplitude_m: 9.0
    rock_outcrops: 0.5
    lethal_slope_rad: 0.44
    trail_width_m: 3.0
start:
  x: 135.7
  "y": 12.3
  yaw: -2.914
goal:
  x: -59.6
  "y": -175.7
time_limit_s: 370.0
goal_tolerance_m: 5.0
