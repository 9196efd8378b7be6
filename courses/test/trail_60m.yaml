# A short course for the end-to-end graph test: 60 m along a nearly straight trail (seed 7), written by
#   cargo run --release -p farsight_courses --example trail_course -- trail_60m 7 60
name: trail_60m
world:
  procedural:
    seed: 7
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
  x: 157.2
  "y": 48.6
  yaw: -1.66
goal:
  x: 151.9
  "y": -11.1
time_limit_s: 90.0
goal_tolerance_m: 5.0

