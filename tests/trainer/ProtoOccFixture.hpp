#pragma once

// The camera model (ProtoOcc) at a tiny width for the trainer's tests: 160 x 64 images, the
// pack test grid coarsened 2x (64 x 64 x 8; the splat at 32 x 32 x 4), four training frames.
#include <string>

namespace occ::test {

/// A training configuration of it on `variant`, with `method_section` (YAML, may be empty)
/// appended.
inline std::string TinyProtoOccYaml(const std::string& variant, const std::string& method_section) {
    return "name: p\n"
           "model: {name: protoocc}\n"
           "data: {train_variant: " +
           variant +
           ", train_sequences: [0], valid_sequences: [8], downsample: 2,\n"
           "       workers: 2, max_train_frames: 4, max_valid_frames: 1}\n"
           "train: {epochs: 2, batch_size: 2, lr: 0.001, grad_clip: 35, threads: 2}\n"
           "loss: {class_weights: none, ce_weight: 10, sem_scal: true, geo_scal: true}\n"
           "camera: {enabled: true, width: 160, height: 64}\n"
           "protoocc: {image_backbone: resnet18, image_width: 8, neck_channels: 16, context: 8,\n"
           "           voxel_channels: 16, proto_dims: 8, convnext_blocks: 1, query_points: "
           "512}\n" +
           method_section;
}

}  // namespace occ::test
