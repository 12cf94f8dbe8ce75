#pragma once

// ProtoOcc (shared/spec/protoocc.md) as an SscBackbone: image_2 -> ResNet -> FPN neck -> the
// camera-aware depth net -> LSS lift and splat into the voxel grid at half the training grid ->
// dual-branch encoder -> voxel head (logits and 32-d features: what the methods supervise and
// DPR-Occ's prototypes use) -> prototype query decoder -> class scores at the training grid.
// Its own loss terms (Lovasz, the scal terms as released, the query set losses of every group,
// the depth BCE) are in BaseLossOf, with the method's semantic loss in place of every CE.
#include <memory>

#include "Config.hpp"
#include "Model.hpp"
#include "occ/core/GridSpec.hpp"

namespace occ::train {

struct ProtoOccModelOptions {
    ProtoOccConfig config;
    CameraDataConfig camera;  ///< the input image size and the depth bins
    GridSpec grid;            ///< the training grid (the output's); the splat's is half of it
    std::int64_t classes = 20;
};

/// The model; occ::Error when the sizes do not fit (the training grid's x and y must be
/// multiples of 16 and z of 8, the image's sides multiples of 32).
std::shared_ptr<SscBackbone> MakeProtoOcc(const ProtoOccModelOptions& options);

/// Loads torchvision ResNet weights (a plain dict, scripts/export_resnet50.py) into a ProtoOcc
/// model's image backbone; returns the file's SHA-256. occ::Error when `model` is not ProtoOcc
/// or the file does not fit (LoadStateDict's checks).
std::string LoadImageWeights(SscBackbone& model, const std::filesystem::path& file);

}  // namespace occ::train
