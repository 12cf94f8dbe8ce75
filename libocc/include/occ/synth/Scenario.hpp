#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "occ/io/PoseIo.hpp"
#include "occ/synth/Camera.hpp"
#include "occ/synth/Lidar.hpp"
#include "occ/synth/Street.hpp"
#include "occ/synth/SynthConfig.hpp"
#include "occ/synth/World.hpp"

namespace occ::synth {

/// The true box of one object at one scan.
struct TruthBox {
    int scan = 0;
    std::uint16_t instance = 0;
    std::uint16_t semantic = 0;  ///< raw id its points carry at this scan (moving id while moving)
    bool moving = false;
    Eigen::Vector3d half = Eigen::Vector3d::Zero();  ///< half extents (length, width, height) / 2
    /// Box frame (origin at the box centre, x along its length, z up) -> the scan's velodyne frame.
    Eigen::Isometry3d box_to_sensor = Eigen::Isometry3d::Identity();

    /// Whether a velodyne-frame point of this scan lies in the box grown by `margin` metres.
    bool Contains(const Eigen::Vector3d& p, double margin = 0.0) const;
};

/// A complete synthetic drive: world, ego trajectory, calibration, times and the LiDAR. Everything
/// is a pure function of (config, seed, scans). Immutable; Scan() and Truth() are thread-safe.
class Scenario {
  public:
    Scenario(const SynthConfig& config, std::uint64_t seed, int num_scans);

    int NumScans() const { return num_scans_; }
    std::uint64_t Seed() const { return seed_; }
    const SynthConfig& Config() const { return config_; }
    const World& GetWorld() const { return world_; }
    const LidarSimulator& Lidar() const { return lidar_; }

    /// Timestamp of scan i (seconds from the first scan).
    double Time(int i) const { return times_.at(static_cast<std::size_t>(i)); }
    const std::vector<double>& Times() const { return times_; }
    /// Velodyne frame of scan i -> world.
    Eigen::Isometry3d SensorToWorld(int i) const;
    /// Velodyne frame of scan i -> velodyne frame of scan 0 (the T_i of the spec).
    Eigen::Isometry3d PoseInFirst(int i) const;
    /// cam0 pose as written to poses.txt: Tr * T_i * inv(Tr).
    Eigen::Matrix4d CameraPose(int i) const;
    /// KITTI-like calib.txt content (P0..P3, Tr).
    const Calib& GetCalib() const { return calib_; }
    /// Tr (velodyne -> cam0), double precision.
    const Eigen::Matrix4d& Tr() const { return tr_; }

    SimulatedScan Scan(int i, CastMode mode = CastMode::kBinned) const;
    /// The left colour camera: P2 of calib.txt, Tr, the preset's image size.
    camera::Pinhole Camera() const;
    /// The photograph of scan i's instant (image_2/NNNNNN.png) with its class and depth buffers.
    CameraFrame Photograph(int i) const;
    /// Boxes of every object whose centre is within the LiDAR's range at scan i.
    std::vector<TruthBox> Truth(int i) const;

  private:
    SynthConfig config_;
    std::uint64_t seed_;
    int num_scans_;
    std::vector<double> times_;
    Street street_;
    World world_;
    LidarSimulator lidar_;
    CameraRenderer camera_;
    Calib calib_;
    Eigen::Matrix4d tr_;
};

/// `config` with the sensor's firings per revolution scaled so that scan 0 of the scenario (seed)
/// has about `points` points: the count is close to linear in the firings (every firing of a beam
/// that hits something returns one point). Throws occ::Error if the preset's first scan is empty.
SynthConfig WithPointsPerScan(SynthConfig config, std::uint64_t seed, int points);

/// truth/boxes.txt: one line per (scan, object): `scan instance semantic moving hx hy hz` and the
/// 3x4 row-major box -> velodyne transform.
void WriteTruthBoxes(const std::filesystem::path& path, const std::vector<TruthBox>& boxes);
std::vector<TruthBox> ReadTruthBoxes(const std::filesystem::path& path);

}  // namespace occ::synth
