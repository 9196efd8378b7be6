# trail_60m.yaml with a 10 s limit, for the dead-sensor graph tests (tests/dead_sensor_sim.rs): a vehicle
# that must not move ends its episode quickly.
name: trail_60m_10s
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
time_limit_s: 10.0
goal_tolerance_m: 5.0

