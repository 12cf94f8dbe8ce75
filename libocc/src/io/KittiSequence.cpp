#include "occ/io/KittiSequence.hpp"

#include <algorithm>
#include <cctype>

#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/io/Files.hpp"

namespace occ::io {

namespace {

// Collects NNNNNN.ext files of a directory and checks they are 000000 .. N-1 without gaps.
int CountFrames(const fs::path& dir, const std::string& ext) {
    const std::vector<int> indices = ListFrames(dir, ext);
    for (std::size_t n = 0; n < indices.size(); ++n) {
        if (indices[n] != static_cast<int>(n)) {
            Fail(ShortPath(dir / (FrameName(static_cast<int>(n)) + ext)),
                 ": missing (the directory has ", indices.size(), " ", ext, " files up to ",
                 FrameName(indices.back()), ext, ")");
        }
    }
    return static_cast<int>(indices.size());
}

}  // namespace

KittiSequence KittiSequence::Open(const fs::path& dir) {
    KittiSequence seq;
    seq.dir_ = dir;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) Fail(dir.string(), ": not a directory");
    if (!fs::is_directory(dir / "velodyne", ec)) {
        Fail(ShortPath(dir / "velodyne"), ": missing (expected ROOT/sequences/XX/velodyne/*.bin)");
    }
    seq.num_scans_ = CountFrames(dir / "velodyne", ".bin");
    if (seq.num_scans_ == 0) Fail(ShortPath(dir / "velodyne"), ": no scans");
    if (fs::is_directory(dir / "labels", ec)) {
        const int labels = CountFrames(dir / "labels", ".label");
        if (labels != seq.num_scans_) {
            Fail(ShortPath(dir / "labels"), ": ", labels, " label files but velodyne/ has ",
                 seq.num_scans_, " scans");
        }
        seq.has_labels_ = true;
    }
    seq.has_images_ = fs::is_directory(dir / "image_2", ec);
    const fs::path calib = dir / "calib.txt";
    if (!fs::is_regular_file(calib, ec)) Fail(ShortPath(calib), ": missing");
    seq.calib_ = ReadCalib(calib);
    const fs::path poses = dir / "poses.txt";
    if (!fs::is_regular_file(poses, ec))
        Fail(ShortPath(poses), ": missing (one pose per scan is needed)");
    seq.camera_poses_ = ReadPoses(poses);
    {
        const std::vector<std::uint8_t> bytes = ReadBytes(poses);
        seq.identity_ = std::to_string(seq.num_scans_) + " scans, poses.txt sha256 " +
                        Sha256::Hex(bytes.data(), bytes.size()).substr(0, 16);
    }
    if (static_cast<int>(seq.camera_poses_.size()) != seq.num_scans_) {
        Fail(ShortPath(poses), ": ", seq.camera_poses_.size(), " poses but velodyne/ has ",
             seq.num_scans_, " scans");
    }
    const Eigen::Matrix4f tr = seq.calib_.Tr();
    seq.poses_.reserve(seq.camera_poses_.size());
    for (const Eigen::Matrix4f& p : seq.camera_poses_) seq.poses_.push_back(VelodynePose(p, tr));
    const fs::path times = dir / "times.txt";
    if (fs::is_regular_file(times, ec)) {
        seq.times_ = ReadTimes(times);
        if (static_cast<int>(seq.times_.size()) != seq.num_scans_) {
            Fail(ShortPath(times), ": ", seq.times_.size(), " times but velodyne/ has ",
                 seq.num_scans_, " scans");
        }
    }
    return seq;
}

std::string KittiSequence::Name() const {
    const fs::path clean = dir_.filename().empty() ? dir_.parent_path() : dir_;
    return clean.filename().string();
}

std::vector<int> KittiSequence::VoxelFrames(int stride) const {
    if (stride <= 0) Fail("voxel frame stride must be positive, got ", stride);
    std::vector<int> frames;
    for (int f = 0; f < num_scans_; f += stride) frames.push_back(f);
    return frames;
}

std::size_t KittiSequence::CheckedIndex(int scan) const {
    if (scan < 0 || scan >= num_scans_) {
        Fail(Name(), ": scan ", scan, " is outside 0..", num_scans_ - 1);
    }
    return static_cast<std::size_t>(scan);
}

fs::path KittiSequence::ScanPath(int scan) const {
    return dir_ / "velodyne" / (FrameName(static_cast<int>(CheckedIndex(scan))) + ".bin");
}

fs::path KittiSequence::LabelPath(int scan) const {
    return dir_ / "labels" / (FrameName(static_cast<int>(CheckedIndex(scan))) + ".label");
}

const Matrix34f& KittiSequence::P2() const {
    const auto it = calib_.matrices.find("P2");
    if (it == calib_.matrices.end())
        Fail(ShortPath(dir_ / "calib.txt"), ": no P2 line (the left colour camera's projection)");
    return it->second;
}

fs::path KittiSequence::ImagePath(int scan) const {
    return dir_ / "image_2" / (FrameName(static_cast<int>(CheckedIndex(scan))) + ".png");
}

fs::path KittiSequence::VoxelPath(int frame, const std::string& ext) const {
    return dir_ / "voxels" / (FrameName(static_cast<int>(CheckedIndex(frame))) + "." + ext);
}

PointMatrix KittiSequence::LoadScan(int scan) const { return ReadVelodyne(ScanPath(scan)); }

std::vector<std::uint32_t> KittiSequence::LoadLabels(int scan, long num_points) const {
    if (!has_labels_)
        Fail(ShortPath(dir_ / "labels"), ": missing (this sequence has no point labels)");
    return ReadPointLabels(LabelPath(scan), num_points, ScanPath(scan));
}

LabeledScan KittiSequence::Load(int scan) const {
    LabeledScan out;
    out.index = scan;
    out.points = LoadScan(scan);
    if (has_labels_) out.labels = LoadLabels(scan, static_cast<long>(out.points.rows()));
    return out;
}

std::string NormalizeSequence(const std::string& name) {
    const bool digits =
        !name.empty() && name.size() <= 2 && std::all_of(name.begin(), name.end(), [](char c) {
            return std::isdigit(static_cast<unsigned char>(c)) != 0;
        });
    if (!digits) Fail("sequence \"", name, "\": expected a number such as 08");
    return name.size() == 1 ? "0" + name : name;
}

}  // namespace occ::io
