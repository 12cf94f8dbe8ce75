#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace occ {

/// A 3x4 row-major matrix as stored on one line of poses.txt or calib.txt.
using Matrix34f = Eigen::Matrix<float, 3, 4, Eigen::RowMajor>;

/// calib.txt of a KITTI odometry sequence.
struct Calib {
    std::vector<std::string> keys;              ///< keys in file order ("P0", ..., "Tr")
    std::map<std::string, Matrix34f> matrices;  ///< every 3x4 matrix of the file
    /// Tr (velodyne -> cam0) completed with the row [0 0 0 1].
    Eigen::Matrix4f Tr() const;
};

/// Completes a 3x4 [R|t] with the row [0 0 0 1].
Eigen::Matrix4f Homogeneous(const Matrix34f& m);

/// The velodyne-frame pose of a scan: inv(Tr) * P * Tr, in float32 as the official voxelizer does.
/// P is the cam0 pose from poses.txt, Tr the velodyne -> cam0 calibration.
Eigen::Matrix4f VelodynePose(const Eigen::Matrix4f& P, const Eigen::Matrix4f& Tr);

}  // namespace occ

namespace occ::io {

namespace fs = std::filesystem;

/// How far a rotation may be from orthonormal: max |R^T R - I| and |det R - 1|. SemanticKITTI's
/// poses and calibrations are orthonormal to about 1e-6 (printed digits); a scaled, sheared or
/// mirrored matrix is far beyond this.
inline constexpr double kRigidTolerance = 1e-3;
/// Throws occ::Error("WHAT line N: the rotation is not orthonormal (...)") beyond kRigidTolerance.
void CheckRigid(const Eigen::Matrix3f& rotation, const std::string& what, int line);

/// poses.txt: one line of 12 numbers (row-major 3x4) per scan, parsed as float32.
/// Throws occ::Error naming the line on a wrong count, a token that is not a finite number, or a
/// rotation that is not rigid (CheckRigid).
std::vector<Eigen::Matrix4f> ReadPoses(const fs::path& path);
/// Writes poses (only the top 3x4 of each), 9 significant digits past float32 precision.
void WritePoses(const fs::path& path, const std::vector<Eigen::Matrix4d>& poses);

/// calib.txt: lines "KEY: 12 numbers". Tr is required and must be rigid (CheckRigid).
Calib ReadCalib(const fs::path& path);
/// The message for a calib.txt without Tr, saying where a calib.txt with it comes from.
extern const char* const kNoTrLine;
void WriteCalib(const fs::path& path, const Calib& calib);

/// times.txt: one non-negative, non-decreasing timestamp (seconds) per line.
std::vector<double> ReadTimes(const fs::path& path);
void WriteTimes(const fs::path& path, const std::vector<double>& times);

}  // namespace occ::io
