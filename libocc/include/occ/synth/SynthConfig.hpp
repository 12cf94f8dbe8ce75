#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

namespace occ::synth {

/// The simulated spinning LiDAR (HDL-64E-like).
struct LidarConfig {
    int beams = 64;                    ///< vertical channels, evenly spaced in elevation
    int azimuth_steps = 2083;          ///< firings per revolution (0.17 deg)
    double elevation_max_deg = 2.0;    ///< top beam, degrees above horizontal
    double elevation_min_deg = -24.8;  ///< bottom beam
    double height = 1.73;              ///< sensor above the road, metres
    double max_range = 80.0;           ///< metres; farther hits give no return
    double min_range = 0.9;            ///< metres; closer hits give no return
    double range_noise = 0.02;         ///< standard deviation of the range error, metres
    double dropout = 0.02;             ///< probability that any return is lost
    double far_dropout = 0.45;     ///< extra loss probability at max range, growing as (r/max)^2
    double outlier_rate = 0.0005;  ///< returns replaced by a spurious short range (raw id 1)
    double rate_hz = 10.0;         ///< scans per second
};

/// The street: a straight, a left turn of constant radius, another straight, and what lines it.
struct StreetConfig {
    /// "suburb": a residential street as SemanticKITTI's (one lane each way, parking bays and
    /// grass verges with trees, sidewalks, hedges and fences along front gardens, houses set
    /// back); "city": a four-lane street canyon (parking strips, wide sidewalks, buildings from
    /// 14 m), the `dense-traffic` preset's. docs/synthetic.md has both cross-sections.
    std::string layout = "suburb";
    double straight_before = 60.0;  ///< metres of straight road before the turn starts
    double turn_radius = 35.0;      ///< metres, centreline radius of the turn
    double turn_angle_deg = 80.0;   ///< left turn
    double margin = 110.0;          ///< the world extends this far beyond the ego path at both ends
};

/// The ego vehicle's drive (it stays in the right lane of the street).
struct EgoConfig {
    double start_s = 15.0;        ///< metres along the centreline at scan 0
    double speed = 8.0;           ///< mean speed, m/s
    double speed_wobble = 3.0;    ///< amplitude (m) of a slow sinusoidal lead / lag on the mean
    double wobble_period = 20.0;  ///< seconds
    double pitch_deg = 0.5;       ///< amplitude of the body pitch oscillation
    double roll_deg = 0.3;        ///< amplitude of the body roll oscillation
};

/// Moving traffic: counts per kind.
struct TrafficConfig {
    int same_speed_cars = 0;  ///< in the ego lane at the ego's speed (one ahead, one behind...)
    int overtaking_cars = 0;  ///< in the left lane of the ego's direction (city layout only)
    int oncoming_cars = 1;    ///< in the opposite lanes
    int starting_cars = 0;    ///< parked (raw 10), then drive off (raw 252) part-way through
    int trucks = 0;           ///< oncoming moving-truck
    int buses = 0;            ///< moving-bus
    int other_vehicles = 0;   ///< moving-other-vehicle
    int persons = 2;          ///< on the sidewalks: walking (city: every fourth standing)
    int bicyclists = 1;       ///< riding at the right edge of the road
};

/// Static scenery density.
struct SceneryConfig {
    double parked_car_spacing = 6.0;  ///< metres between parking slots
    double parked_car_prob = 0.8;     ///< probability a slot holds a car
    double tree_spacing = 28.0;       ///< mean metres between (street) trees on each side
    double pole_spacing = 30.0;       ///< mean metres between poles on each side
    double sign_prob = 0.4;           ///< probability a pole carries a traffic sign
    double building_gap_prob =
        0.3;  ///< city: probability of a gap (fence or bushes) between buildings
    double other_object_spacing = 18.0;  ///< mean metres between other-objects (bins, raw 99)
    // The suburb layout's plots (the city layout ignores these):
    double hedge_prob = 0.65;  ///< share of plots fronted by a hedge, not a fence
    double house_prob = 0.85;  ///< share of plots that hold a house (else a garden)
    double shrub_prob = 0.6;   ///< probability of a shrub every 2.5-5 m of a grass verge
    /// What stands in each 5 m stretch of a front garden: a tree with this probability, else a
    /// shed labelled unlabeled (raw 0, as SemanticKITTI leaves such clutter) with
    /// `unlabeled_prob`, else a bush. The two sum to at most 1.
    double garden_tree_prob = 0.2;
    double unlabeled_prob = 0.35;
};

/// The left colour camera (image_2): a KITTI-like pinhole whose P2 is written to calib.txt, and
/// how its pixels are shaded. The defaults are the real camera's: 1241 x 376, focal 718.856 px.
struct CameraConfig {
    bool enabled = true;  ///< false: no image_2/ (calib.txt keeps its P2)
    int width = 1241;     ///< pixels
    int height = 376;
    double focal = 718.856;  ///< px (fx = fy)
    double cx = 607.1928;    ///< principal point, px
    double cy = 185.2157;
    double sun_azimuth_deg = 140.0;   ///< world frame, from +x towards +y
    double sun_elevation_deg = 38.0;  ///< above the horizon
    double ambient = 0.38;     ///< share of light that reaches shadowed and back-facing surfaces
    double texture = 0.22;     ///< amplitude of the per-surface texture noise (0: flat colours)
    double max_range = 160.0;  ///< metres; farther rays see the sky
    /// Base colour (sRGB 0..255) per raw semantic id; ids not listed use the built-in table.
    std::map<std::uint16_t, std::array<int, 3>> albedo;
};

/// A synthetic sequence: everything `occnl synth` needs besides the seed. Presets are data files
/// (libocc/data/synth/*.yaml).
struct SynthConfig {
    std::string name = "standard";  ///< preset name, recorded in truth/scenario.yaml
    int scans = 200;                ///< default number of scans
    LidarConfig lidar;
    StreetConfig street;
    EgoConfig ego;
    TrafficConfig traffic;
    SceneryConfig scenery;
    CameraConfig camera;
    /// Base reflectivity (remission 0..1) per raw semantic id; ids not listed use
    /// `default_reflectivity`.
    std::map<std::uint16_t, double> reflectivity;
    double default_reflectivity = 0.25;

    /// Throws occ::Error naming the field on values that make no sense.
    void Validate() const;
};

/// Loads a preset: a name (`tiny`, `standard`: libocc/data/synth/NAME.yaml) or a path to a YAML
/// file. Unknown or ill-typed keys throw occ::Error naming the file and the key.
SynthConfig LoadSynthPreset(const std::string& name_or_path);

}  // namespace occ::synth
