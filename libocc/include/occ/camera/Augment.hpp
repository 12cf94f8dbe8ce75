#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "occ/camera/Pinhole.hpp"
#include "occ/core/GridSpec.hpp"
#include "occ/io/Png.hpp"

namespace occ::camera {

/// ProtoOcc's image augmentation for SemanticKITTI (BEVDet's sample_augmentation and
/// img_transform), as data. Keys of the trainer's `camera:` section.
struct ImageAugConfig {
    int width = 1280;          ///< final input width W
    int height = 384;          ///< final input height H
    double resize_lo = -0.06;  ///< training: scale = W / width_in + U(resize_lo, resize_hi)
    double resize_hi = 0.11;
    double crop_h_lo = 0.0;   ///< training: rows cropped = int((1 - U(lo, hi)) * new_h) - H
    double crop_h_hi = 0.0;   ///< (0, 0): the bottom H rows
    double rotate_deg = 5.4;  ///< training: rotation U(-rotate_deg, rotate_deg) degrees
    bool flip = true;         ///< training: horizontal flip with probability 0.5
};

/// One draw of the image augmentation and the 2-D transform it makes: a pixel coordinate q of the
/// input image goes to post_rot * q + post_tran in the augmented image (3x3 and 3-vector as in
/// BEVDet, their third row / entry the identity), so the augmented camera is
/// post_rot * P2 * Tr with post_tran added after the division.
struct ImageAug {
    double resize = 1.0;
    int resize_w = 0, resize_h = 0;  ///< int(width_in * resize), int(height_in * resize)
    int crop_x = 0, crop_y = 0;      ///< top-left corner of the crop in the resized image
    bool flip = false;
    double rotate_deg = 0.0;
    Eigen::Matrix3d post_rot = Eigen::Matrix3d::Identity();
    Eigen::Vector3d post_tran = Eigen::Vector3d::Zero();

    /// Where input pixel coordinates q land.
    Eigen::Vector2d Apply(const Eigen::Vector2d& q) const;
};

/// The augmentation of one sample. Training draws resize, crop offset, flip and rotation from
/// counter-based randomness on `key` (pure: the same key gives the same draw on every thread);
/// evaluation (train false) resizes to W, crops the bottom rows (crop_h mean) and centres the
/// columns, without flip or rotation.
ImageAug SampleImageAug(const ImageAugConfig& config, int width_in, int height_in, bool train,
                        std::uint64_t key);
/// The transform of given parameters (resize, crop, flip, rotate already set; final size W x H).
void ComposeImageAug(ImageAug& aug, int width, int height);

/// The augmented image, W x H: each output pixel samples the input bilinearly at the inverse of
/// the transform; outside the input it is black (as PIL's crop and rotate fill).
io::RgbImage WarpImage(const io::RgbImage& input, const ImageAug& aug, int width, int height);
/// The same warp of a label image (one byte a pixel) by nearest neighbour; `fill` outside.
std::vector<std::uint8_t> WarpLabels(const std::vector<std::uint8_t>& labels, int width_in,
                                     int height_in, const ImageAug& aug, int width, int height,
                                     std::uint8_t fill = 255);

/// Bird's-eye-view augmentation of the voxel grid (ProtoOcc's bda for SemanticKITTI): flips of
/// x, y and z, each with probability 0.5, about the grid's centre. `matrix` maps a velodyne point
/// into the flipped grid's frame (it transforms the camera frustum, never the image), and the
/// labels are flipped to match with FlipVoxels.
struct BdaAug {
    bool flip_x = false, flip_y = false, flip_z = false;
    Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
};
/// Training: three counter-based coin flips on `key`; evaluation: the identity.
BdaAug SampleBda(const GridSpec& grid, bool train, std::uint64_t key);
/// The matrix of given flips: T(c) * diag(+-1) * T(-c), c the grid's centre.
Eigen::Matrix4d BdaMatrix(const GridSpec& grid, bool flip_x, bool flip_y, bool flip_z);
/// Labels of `grid` (file order) flipped as `bda` flips the grid.
std::vector<std::uint8_t> FlipVoxels(const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                                     const BdaAug& bda);

/// LiDAR depth supervision (BEVDet's points2depthmap and get_downsampled_gt_depth): the frame's
/// own scan projected through the augmented camera, rounded to the nearest pixel (half to even),
/// kept inside the W x H image with depth in [d_min, d_max); the minimum depth per patch x patch
/// block; then the bin trunc((d - (d_min - target_offset step)) / step) - 1 in 0..bins-1, or -1
/// for a block with no point (or none in range). Row-major (H / patch) x (W / patch).
struct DepthBins {
    double d_min = 2.0, d_max = 58.0, step = 0.5;
    /// Where the targets' bin edges sit, in steps below d_min: 0.5 for ProtoOcc on SemanticKITTI
    /// (its view transformer's get_downsampled_gt_depth uses dbound[2] / 2: bin k covers
    /// [2.25 + 0.5 k, 2.75 + 0.5 k) m, and depths in [2, 2.25) m give no target), 1 for BEVDet's.
    double target_offset = 0.5;
    int patch = 16;
    int Bins() const;
};
std::vector<std::int16_t> DepthTargets(
    const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>& points, const Pinhole& camera,
    const ImageAug& aug, int width, int height, const DepthBins& bins = {});

}  // namespace occ::camera
