#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "methods/MethodConfig.hpp"
#include "occ/camera/Augment.hpp"

namespace occ::train {

/// The `camera:` section: the image input of camera models (CameraData.hpp). Written to
/// config.yaml only when enabled, so that LiDAR configurations keep their text and run ids.
struct CameraDataConfig {
    bool enabled = false;          ///< the model reads ROOT/sequences/XX/image_2
    camera::ImageAugConfig image;  ///< input size and ProtoOcc's augmentation ranges
    bool bda_flip = true;          ///< training: flip x, y, z of the voxel grid, each p 0.5
    camera::DepthBins depth;       ///< 112 bins of 0.5 m over [2, 58) m, per 16 x 16 patch
    std::vector<double> mean = {123.675, 116.28, 103.53};  ///< ImageNet, RGB, 0..255
    std::vector<double> std = {58.395, 57.12, 57.375};
};

/// The `protoocc:` section (model.name protoocc; written only then): the camera model's widths,
/// the released SemanticKITTI ones the defaults (shared/spec/protoocc.md), and its own loss
/// weights. The voxel head's CE weight is loss.ce_weight (10 as released) and its scal terms
/// loss.geo_scal / sem_scal.
struct ProtoOccConfig {
    std::string image_backbone = "resnet50";  ///< resnet18 | resnet34 | resnet50 | resnet101
    int image_width = 64;                     ///< the ResNet's stem channels (64 in torchvision)
    int neck_channels = 512;                  ///< FPN 1024 / 2048 -> 512 (stride 16)
    int context = 80;                         ///< numC_Trans: the splatted voxel features
    int voxel_channels = 80;                  ///< voxel_out_channels: encoder out, query width
    int proto_dims = 32;                      ///< the voxel head's features (the prototypes)
    int convnext_blocks = 2;                  ///< per BEV stage of the dual-branch encoder
    int noisy_groups = 2;                     ///< robust prototype learning's query groups
    double lovasz_weight = 10.0;
    double query_class_weight = 2.0, mask_weight = 5.0, dice_weight = 5.0;
    double depth_weight = 1.0;
    int query_points = 12544 * 4;  ///< sampled points per mask (at most the labelled voxels)
    std::string image_weights;     ///< torchvision ResNet weights (scripts/export_resnet50.py)
    std::string init_from;         ///< an occnl-train checkpoint whose model starts this run
};

/// A training configuration (trainer/configs/*.yaml). Every field is recorded in the run.
struct TrainConfig {
    std::string name;
    // model
    std::string model = "lmscnet";
    bool multi_scale = false;  ///< LMSCNet's heads at 1/2, 1/4, 1/8 too (their CE terms averaged)
    int head_width = 8;        ///< channels of the 3D heads (the features DPR-Occ's prototypes use)
    // data
    std::string train_variant = "refined";  ///< pack variant of the training targets
    std::vector<std::string> train_sequences;
    std::string valid_variant = "refined";
    std::vector<std::string> valid_sequences;
    int downsample = 1;  ///< train on the pack grid coarsened by this factor (1 = full resolution)
    /// How labels are coarsened (training grid and multi-scale targets): lmscnet | monoscene.
    std::string label_downscale = "lmscnet";
    bool flip = true;          ///< random x / y flips
    int workers = 1;           ///< data loader threads
    int max_train_frames = 0;  ///< 0 = all
    int max_valid_frames = 0;
    // optimisation
    int epochs = 20;
    int batch_size = 16;  ///< per process
    /// Batches whose gradients are averaged before each optimizer step (gradient accumulation):
    /// one step sees batch_size x accumulate x processes samples.
    int accumulate = 1;
    double lr = 4e-4;
    double weight_decay = 0.0;
    std::vector<int> lr_steps = {18};  ///< epochs (1-based) from which lr is multiplied by lr_gamma
    double lr_gamma = 0.1;
    double grad_clip = 0.0;       ///< global gradient-norm clip (0 = off)
    double ema_momentum = 0.999;  ///< d: ema = d_t * ema + (1 - d_t) * model, every iteration
    bool ema_ramp = false;        ///< true: d_t = min(d, 1 - 1 / (t + 1)) (Mean Teacher); false: d
    /// > 0: d = 1 - 1 / (horizon x steps per epoch), the teacher's averaging horizon in epochs
    /// (so that it scales with a profile's epochs); 0: ema_momentum per step.
    double ema_horizon_epochs = 0.0;
    /// The teacher's BatchNorm statistics: copy (the student's, every update) | average (EMA'd
    /// with the weights: the behaviour before issue #28, which carries the initial statistics).
    std::string ema_buffers = "copy";
    std::uint64_t seed = 1;
    /// Automatic mixed precision of the forward pass and the losses: off | bf16 (CPU or CUDA) |
    /// fp16 (CUDA, with a dynamic loss scale).
    std::string amp = "off";
    int validate_every = 1;  ///< epochs; 0 = never
    int threads = 0;         ///< intra-op threads (0 = LibTorch's default)
    // loss
    std::string class_weights =
        "pack";  ///< pack: 1/ln(count + 0.001) of the training variant; none
    bool sem_scal = false;
    bool geo_scal = false;
    /// Weight of the semantic (CE) term of L_base, or of the robust loss that replaces it
    /// (ProtoOcc's voxel CE: 10); the scal terms keep weight 1.
    double ce_weight = 1.0;
    // method (DPR-Occ, the baselines; `base` is L_base alone)
    MethodConfig method;
    CameraDataConfig camera;
    ProtoOccConfig protoocc;
    std::string source;  ///< the file it came from

    /// d_t after `step` optimizer steps (1 = the first step's update), with `steps_per_epoch`
    /// optimizer steps an epoch (used by ema_horizon_epochs).
    double EmaMomentum(std::int64_t step, std::int64_t steps_per_epoch = 1) const;
    /// Learning rate of epoch e (1-based).
    double LearningRate(int epoch) const;
    /// The configuration as YAML text (what the run records).
    std::string ToYaml() const;
};

/// Parses a config (the method resolved: every default filled in); throws occ::Error naming the
/// file and key on unknown keys or bad values.
TrainConfig LoadTrainConfig(const std::string& path);
/// Parses config text (for tests and resumed runs).
TrainConfig ParseTrainConfig(const std::string& text, const std::string& what);

/// The keys ("section.key", or "section" / "key" at the top) whose values differ between two
/// recorded configurations (ToYaml texts), sorted.
std::vector<std::string> ConfigDifferences(const std::string& a, const std::string& b);

}  // namespace occ::train
