# The `tiny` synthetic preset for unit tests and quick demos: the `dense-traffic` street canyon seen
# by a sparse 16-beam sensor (a few thousand points per scan), with less traffic. Keys as in
# standard.yaml.
name: tiny
scans: 30
lidar:
  beams: 16
  azimuth_steps: 360
  elevation_max_deg: 2.0
  elevation_min_deg: -24.8
  height: 1.73
  max_range: 80.0
  min_range: 0.9
  range_noise: 0.02
  dropout: 0.02
  far_dropout: 0.45
  outlier_rate: 0.002
  rate_hz: 10.0
street:
  layout: city              # the unit tests need traffic in 30 scans: the dense-traffic world
  straight_before: 30.0
  turn_radius: 35.0
  turn_angle_deg: 80.0
  margin: 90.0
ego:
  start_s: 15.0
  speed: 8.0
  speed_wobble: 1.0
  wobble_period: 20.0
  pitch_deg: 0.5
  roll_deg: 0.3
traffic:
  same_speed_cars: 2
  overtaking_cars: 1
  oncoming_cars: 2
  starting_cars: 1
  trucks: 1
  buses: 1
  other_vehicles: 1
  persons: 4
  bicyclists: 1
scenery:
  parked_car_spacing: 7.0
  parked_car_prob: 0.7
  tree_spacing: 16.0
  pole_spacing: 27.0
  sign_prob: 0.45
  building_gap_prob: 0.3
  other_object_spacing: 35.0
default_reflectivity: 0.25
reflectivity:
  road: 0.12
  lane-marking: 0.65
  traffic-sign: 0.9
  vegetation: 0.4
camera:                     # a quarter of KITTI's left colour camera (1241 x 376 / 4)
  enabled: true
  width: 310
  height: 94
  focal: 179.714
  cx: 151.798
  cy: 46.304
