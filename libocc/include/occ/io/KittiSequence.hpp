#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "occ/io/PointCloudIo.hpp"
#include "occ/io/PoseIo.hpp"

namespace occ::io {

namespace fs = std::filesystem;

/// A scan with its point labels (labels empty when the sequence has none, e.g. the test split).
struct LabeledScan {
    int index = 0;
    PointMatrix points;
    std::vector<std::uint32_t> labels;
};

/// One SemanticKITTI sequence directory (ROOT/sequences/XX). Opening validates the layout: scans
/// velodyne/000000.bin .. contiguous, labels/ (if present) with one file per scan, poses.txt with
/// one line per scan, calib.txt with Tr, times.txt (if present) with one line per scan. Loading a
/// scan validates its file (size, finite values) and its labels (one per point). Immutable after
/// Open; Load* are safe to call from several threads.
class KittiSequence {
  public:
    /// Throws occ::Error naming the file and the problem.
    static KittiSequence Open(const fs::path& dir);

    const fs::path& Dir() const { return dir_; }
    /// The directory name, e.g. "08".
    std::string Name() const;
    int NumScans() const { return num_scans_; }
    /// What tells this sequence from another, by content (a copy or a renamed directory is the
    /// same sequence): "4071 scans, poses.txt sha256 0123456789abcdef". Outputs record it, and
    /// commands that combine voxels with scans compare it.
    const std::string& Identity() const { return identity_; }
    bool HasLabels() const { return has_labels_; }
    bool HasTimes() const { return !times_.empty(); }
    /// SSC voxel frames: 0, stride, 2*stride, ..., up to the last scan.
    std::vector<int> VoxelFrames(int stride = 5) const;

    const Calib& GetCalib() const { return calib_; }
    /// The full 3x4 P2 of calib.txt (left colour camera, image_2). Throws occ::Error naming
    /// calib.txt when it has no P2 line.
    const Matrix34f& P2() const;
    /// Whether the sequence has an image_2/ directory (camera images; SemanticKITTI ships them in
    /// a separate download, so a sequence may lack them).
    bool HasImages() const { return has_images_; }
    /// ROOT/sequences/XX/image_2/NNNNNN.png.
    fs::path ImagePath(int scan) const;
    /// cam0 pose of a scan as in poses.txt (float32).
    const Eigen::Matrix4f& CameraPose(int scan) const {
        return camera_poses_.at(CheckedIndex(scan));
    }
    /// Velodyne-frame pose inv(Tr) * P * Tr (float32): maps scan points into scan 0's velodyne
    /// frame.
    const Eigen::Matrix4f& Pose(int scan) const { return poses_.at(CheckedIndex(scan)); }
    double Time(int scan) const { return times_.at(CheckedIndex(scan)); }

    fs::path ScanPath(int scan) const;
    fs::path LabelPath(int scan) const;
    /// ROOT/sequences/XX/voxels/NNNNNN.EXT (ext without the dot).
    fs::path VoxelPath(int frame, const std::string& ext) const;

    PointMatrix LoadScan(int scan) const;
    /// Labels checked against the scan's point count (throws if the sequence has no labels).
    std::vector<std::uint32_t> LoadLabels(int scan, long num_points) const;
    LabeledScan Load(int scan) const;

  private:
    std::size_t CheckedIndex(int scan) const;

    fs::path dir_;
    std::string identity_;
    int num_scans_ = 0;
    bool has_labels_ = false;
    bool has_images_ = false;
    Calib calib_;
    std::vector<Eigen::Matrix4f> camera_poses_;
    std::vector<Eigen::Matrix4f> poses_;
    std::vector<double> times_;
};

/// A sequence's directory name: "8" -> "08"; throws occ::Error for anything but 1-2 digits.
std::string NormalizeSequence(const std::string& name);

}  // namespace occ::io
