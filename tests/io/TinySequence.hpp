#pragma once

#include "TestUtil.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/PointCloudIo.hpp"
#include "occ/io/PoseIo.hpp"

namespace occ::test {

/// Writes a small valid sequence in the SemanticKITTI layout: `scans` scans of `points` points
/// (scan s moves 1 m forward per scan), labels (raw 40, or 252 with instance 7 for odd points),
/// KITTI-like calib, poses and times.
inline void WriteTinySequence(const fs::path& dir, int scans, int points) {
    fs::create_directories(dir / "velodyne");
    fs::create_directories(dir / "labels");
    std::vector<Eigen::Matrix4d> poses;
    std::vector<double> times;
    for (int s = 0; s < scans; ++s) {
        PointMatrix p(points, 4);
        std::vector<std::uint32_t> labels;
        for (int n = 0; n < points; ++n) {
            p.row(n) << 5.0f + static_cast<float>(n), 1.0f, -1.5f, 0.5f;
            labels.push_back(n % 2 == 1 ? MakeLabel(252, 7) : MakeLabel(40, 0));
        }
        io::WriteVelodyne(dir / "velodyne" / (io::FrameName(s) + ".bin"), p);
        io::WritePointLabels(dir / "labels" / (io::FrameName(s) + ".label"), labels);
        Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
        pose(2, 3) = s;  // forward along cam z
        poses.push_back(pose);
        times.push_back(0.1 * s);
    }
    io::WritePoses(dir / "poses.txt", poses);
    io::WriteTimes(dir / "times.txt", times);
    WriteText(dir / "calib.txt",
              "P0: 7.188560e+02 0 6.071928e+02 0 0 7.188560e+02 1.852157e+02 0 0 0 1 0\n"
              "Tr: 0 -1 0 0 0 0 -1 -0.08 1 0 0 -0.27\n");
}

}  // namespace occ::test
