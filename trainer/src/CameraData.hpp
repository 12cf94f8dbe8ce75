#pragma once

// The camera data path of ProtoOcc-style models: for each frame of a pack variant, the left colour
// image (ROOT/sequences/XX/image_2) with ProtoOcc's augmentation, the camera geometry the view
// transformer needs to undo it, a bird's-eye-view flip of the voxel grid, LiDAR depth targets
// and the frame's labels. The geometry and the image operations are occ::camera's (LibTorch-free);
// this file only turns them into tensors.
#include <torch/torch.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "Config.hpp"
#include "occ/camera/Augment.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/Png.hpp"
#include "occ/pack/Pack.hpp"

namespace occ::train {

/// One sample. Shapes for an H x W input and a pack grid X x Y x Z.
struct CameraSample {
    torch::Tensor image;      ///< [3, H, W] float: (rgb - mean) / std
    torch::Tensor p2;         ///< [3, 4] float64: calib.txt's P2
    torch::Tensor lidar2cam;  ///< [4, 4] float64: Tr (velodyne -> rectified cam0)
    torch::Tensor post_rot;   ///< [3, 3] float64: input pixel -> augmented pixel
    torch::Tensor post_tran;  ///< [3] float64
    torch::Tensor bda;        ///< [4, 4] float64: velodyne point -> the flipped grid's frame
    torch::Tensor depth;      ///< [H / patch, W / patch] int64: depth bin, -1 = no point
    torch::Tensor labels;     ///< [X, Y, Z] int64 train ids (255 ignored), flipped as bda
};

/// Samples stacked along a new first dimension.
struct CameraBatch {
    torch::Tensor image, p2, lidar2cam, post_rot, post_tran, bda, depth, labels;
    std::int64_t Size() const { return image.size(0); }
};
CameraBatch Collate(const std::vector<CameraSample>& samples);

/// The frames of a pack variant with their images; thread-safe. Opening checks that every frame's
/// image_2 file exists and that the sequence's calib.txt has P2, naming the first that does not.
class CameraFrameSource {
  public:
    CameraFrameSource(std::shared_ptr<const pack::Pack> pack, std::string variant,
                      const std::vector<std::string>& sequences,
                      const std::filesystem::path& kitti_root, CameraDataConfig config,
                      int max_frames = 0);
    std::size_t Size() const { return frames_.size(); }
    const std::pair<std::string, int>& Frame(std::size_t i) const { return frames_.at(i); }
    const CameraDataConfig& Config() const { return config_; }

    /// Frame i; `train` draws the augmentation from `key` (CameraKey), else evaluation's.
    CameraSample Load(std::size_t i, bool train, std::uint64_t key) const;

  private:
    std::shared_ptr<const pack::Pack> pack_;
    std::string variant_;
    CameraDataConfig config_;
    std::vector<std::pair<std::string, int>> frames_;
    std::map<std::string, io::KittiSequence> sequences_;
};

/// [3, H, W] float: (rgb - mean) / std per channel.
torch::Tensor NormaliseImage(const io::RgbImage& image, const CameraDataConfig& config);

/// The augmentation key of the sample at `position` of `epoch`: a pure function, so that samples
/// do not depend on threads, workers or processes.
std::uint64_t CameraKey(std::uint64_t seed, int epoch, std::size_t position);

}  // namespace occ::train
