# The `dense-traffic` synthetic preset: the `standard` sensor on a four-lane street canyon full of
# traffic (11-15 % of the points on moving objects, about 50 times SemanticKITTI's share), for stress
# tests of trailing. It was the `standard` preset until issue #31 and writes the same bytes as it
# did. Every key is optional (defaults in libocc/include/occ/synth/SynthConfig.hpp); unknown keys
# are errors.
name: dense-traffic
scans: 200                  # default number of scans (20 s at 10 Hz); --scans overrides
lidar:
  beams: 64
  azimuth_steps: 2083       # 0.17 deg, as the HDL-64E at 10 Hz
  elevation_max_deg: 2.0
  elevation_min_deg: -24.8
  height: 1.73              # m above the road
  max_range: 80.0
  min_range: 0.9
  range_noise: 0.02         # m, standard deviation
  dropout: 0.02
  far_dropout: 0.45         # extra loss at max range, growing as (r / max_range)^2
  outlier_rate: 0.0005      # spurious short returns, labelled outlier (raw 1)
  rate_hz: 10.0
street:
  layout: city
  straight_before: 60.0     # m of straight road before the left turn
  turn_radius: 35.0
  turn_angle_deg: 80.0
  margin: 110.0             # world beyond both ends of the ego path
ego:
  start_s: 15.0
  speed: 8.0                # m/s
  speed_wobble: 3.0         # m of slow lead / lag
  wobble_period: 20.0       # s
  pitch_deg: 0.5
  roll_deg: 0.3
traffic:
  same_speed_cars: 2        # ego lane, ego speed: the longest trails when fused
  overtaking_cars: 2
  oncoming_cars: 4
  starting_cars: 1          # parked, then drives off (raw 10, then 252)
  trucks: 1
  buses: 1
  other_vehicles: 1
  persons: 8
  bicyclists: 2
scenery:
  parked_car_spacing: 7.0
  parked_car_prob: 0.7
  tree_spacing: 16.0
  pole_spacing: 27.0
  sign_prob: 0.45
  building_gap_prob: 0.3
  other_object_spacing: 35.0
camera:                     # the left colour camera, image_2 (KITTI's: 1241 x 376, sequence 00's P2)
  enabled: true             # false: no image_2/ (calib.txt keeps P2)
  width: 1241
  height: 376
  focal: 718.856            # px
  cx: 607.1928
  cy: 185.2157
  sun_azimuth_deg: 140.0    # world frame
  sun_elevation_deg: 38.0
  ambient: 0.38             # light in shadow
  texture: 0.22             # surface noise amplitude
  max_range: 160.0          # m; farther rays see the sky
# albedo: {car: [150, 40, 40]}   # base colours per class (sRGB); see docs/synthetic.md
default_reflectivity: 0.25
reflectivity:               # base remission per class (0..1)
  road: 0.12
  lane-marking: 0.65
  parking: 0.15
  sidewalk: 0.22
  other-ground: 0.2
  terrain: 0.3
  building: 0.28
  fence: 0.35
  vegetation: 0.4
  trunk: 0.3
  pole: 0.45
  traffic-sign: 0.9
  car: 0.35
  moving-car: 0.35
  person: 0.3
  moving-person: 0.3
