#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "occ/core/GridSpec.hpp"
#include "occ/io/PoseIo.hpp"

namespace occ::camera {

/// Where a point lands in the image: continuous pixel coordinates (the centre of pixel (x, y) is
/// at (x, y), as OpenCV and KITTI's devkit use them) and the depth along the optical axis (metres).
struct Projection {
    Eigen::Vector2d uv;
    double depth = 0.0;
};

/// KITTI's camera model: a velodyne point p goes to the image as P2 * Tr * [p; 1], where Tr is
/// calib.txt's velodyne -> rectified cam0 transform and P2 the full 3x4 projection of the left
/// colour camera (its 4th column holds the cam0 -> cam2 offset). Double precision throughout.
class Pinhole {
  public:
    Pinhole(const Matrix34f& p2, const Eigen::Matrix4f& tr, int width, int height);
    Pinhole(const Eigen::Matrix<double, 3, 4>& p2, const Eigen::Matrix4d& tr, int width,
            int height);

    int Width() const { return width_; }
    int Height() const { return height_; }
    const Eigen::Matrix<double, 3, 4>& P2() const { return p2_; }
    const Eigen::Matrix4d& Tr() const { return tr_; }
    /// P2 * Tr: velodyne -> image, homogeneous.
    const Eigen::Matrix<double, 3, 4>& VeloToImage() const { return velo_to_image_; }

    /// The projection of a velodyne-frame point; nullopt behind the camera (depth <= 1e-6).
    std::optional<Projection> Project(const Eigen::Vector3d& p_velo) const;
    /// The camera's centre (the point P2 * Tr maps to zero) in the velodyne frame.
    const Eigen::Vector3d& CentreVelo() const { return centre_velo_; }
    /// Unit direction (velodyne frame) of the ray through pixel coordinates (u, v).
    Eigen::Vector3d RayVelo(double u, double v) const;

  private:
    Eigen::Matrix<double, 3, 4> p2_;
    Eigen::Matrix4d tr_;
    Eigen::Matrix<double, 3, 4> velo_to_image_;
    Eigen::Matrix3d inv_m_;  // inverse of the left 3x3 of P2 * Tr
    Eigen::Vector3d centre_velo_;
    int width_;
    int height_;
};

/// What the camera sees of a voxel frame: per pixel (row-major, width x height) the train id of
/// the first voxel along its ray that holds a class (1..19), or 255 where the ray meets none
/// before leaving the grid. Voxels with train id 0 (empty) or 255 (ignored) are transparent, so
/// occluded voxels never show. Rays are traversed voxel by voxel (Amanatides and Woo), which is
/// an exact z-buffer of the voxel cubes.
std::vector<std::uint8_t> VisibleVoxelClasses(const std::vector<std::uint8_t>& train_ids,
                                              const GridSpec& grid, const Pinhole& camera);

}  // namespace occ::camera
