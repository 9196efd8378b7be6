name: course_1
world:
  procedural:
    seed: 1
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
  x: -10.6
  "y": 45.7
  yaw: -1.618
goal:
  x: 32.6
  "y": -132.7
time_limit_s: 230.0
goal_tolerance_m: 5.0
