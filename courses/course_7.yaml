name: course_7
world:
  procedural:
    seed: 32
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
  x: 82.2
  "y": 20.4
  yaw: -2.371
goal:
  x: -46.3
  "y": -163.5
time_limit_s: 290.0
goal_tolerance_m: 5.0
