#include "protoocc/ProtoOccModel.hpp"

#include "Downsample.hpp"
#include "methods/Method.hpp"
#include "occ/core/Error.hpp"
#include "protoocc/DepthNet.hpp"
#include "protoocc/DualBranch.hpp"
#include "protoocc/Neck.hpp"
#include "protoocc/QueryDecoder.hpp"
#include "protoocc/QueryLoss.hpp"
#include "protoocc/ResNet.hpp"
#include "protoocc/ViewTransform.hpp"
#include "protoocc/VoxelHead.hpp"

namespace occ::train {

namespace {

void CheckSizes(const ProtoOccModelOptions& o) {
    const auto& d = o.grid.dims;
    if (d[0] % 16 != 0 || d[1] % 16 != 0 || d[2] % 8 != 0)
        Fail(
            "protoocc: training grid ", o.grid.Describe(),
            ": x and y must be multiples of 16 and z of 8 (the splat's grid is half of it, and the "
            "dual-branch encoder halves that three times)");
    if (o.camera.image.width % 32 != 0 || o.camera.image.height % 32 != 0)
        Fail("protoocc: camera ", o.camera.image.width, " x ", o.camera.image.height,
             ": both sides must be multiples of 32 (the ResNet's last stage)");
    if (o.camera.depth.patch != 16)
        Fail(
            "protoocc: camera.depth_patch ", o.camera.depth.patch,
            ": the depth net's features are at stride 16, so the depth targets must be per 16 x 16 "
            "patch");
}

class ProtoOcc : public SscBackbone {
  public:
    explicit ProtoOcc(const ProtoOccModelOptions& o) : o_(o) {
        CheckSizes(o);
        const ProtoOccConfig& c = o.config;
        splat_grid_ = Coarsen(o.grid, 2);
        img_backbone_ =
            register_module("img_backbone", ResNet(ResNetOptions{c.image_backbone, c.image_width}));
        const std::vector<std::int64_t>& ch = img_backbone_->StageChannels();
        img_neck_ = register_module("img_neck", ImageNeck(ch[2], ch[3], c.neck_channels));
        bins_ = o.camera.depth.Bins();
        depth_net_ = register_module("depth_net",
                                     DepthNet(c.neck_channels, c.neck_channels, c.context, bins_));
        DualBranchOptions e;
        e.in_channels = c.context;
        e.out_channels = c.voxel_channels;
        e.z = splat_grid_.dims[2];
        e.convnext_blocks = c.convnext_blocks;
        encoder_ = register_module("img_bev_encoder_backbone", DualBranchEncoder(e));
        head_ =
            register_module("cnn3d_decoder", VoxelHead(c.voxel_channels, c.proto_dims, o.classes));
        QueryDecoderOptions q;
        q.classes = o.classes;
        q.channels = c.voxel_channels;
        q.proto_dims = c.proto_dims;
        q.noisy_groups = c.noisy_groups;
        decoder_ = register_module("prototype_query_decoder", QueryDecoder(q));
        tables_ = MakeQueryClassTables(SemanticKittiClassFrequencies());
        query_.class_weight = c.query_class_weight;
        query_.mask_weight = c.mask_weight;
        query_.dice_weight = c.dice_weight;
        query_.points = c.query_points;
    }

    SscOutput Forward(const ModelInput& in) override {
        if (!in.image.defined())
            Fail("protoocc: the batch has no image (the camera data path feeds this model)");
        const std::vector<torch::Tensor> stages = img_backbone_->forward(in.image);
        const torch::Tensor feats = img_neck_->forward(stages[2], stages[3]);
        const torch::Tensor cam =
            CameraMlpInput(in.p2, in.lidar2cam, in.post_rot, in.post_tran, in.bda);
        const torch::Tensor out = depth_net_->forward(feats, cam);
        const torch::Tensor depth = torch::softmax(out.narrow(1, 0, bins_), 1);
        const torch::Tensor context = out.narrow(1, bins_, o_.config.context);
        const torch::Tensor geometry = FrustumGeometry(
            in.p2, in.lidar2cam, in.post_rot, in.post_tran, in.bda, o_.camera.image.width,
            o_.camera.image.height, static_cast<int>(feats.size(3)),
            static_cast<int>(feats.size(2)), o_.camera.depth);
        const torch::Tensor voxels = SplatToVoxels(depth, context, geometry, splat_grid_);
        const torch::Tensor encoded = encoder_->forward(voxels);
        auto [logits, features] = head_->forward(encoded);
        const QueryOutput q = decoder_->forward(encoded, logits, features);
        SscOutput r;
        r.logits = logits;
        r.features = features;
        r.extra["query.classes"] = q.classes;
        r.extra["query.masks"] = q.masks;
        for (std::size_t g = 0; g < q.noisy_classes.size(); ++g) {
            r.extra["rpl." + std::to_string(g) + ".classes"] = q.noisy_classes[g];
            r.extra["rpl." + std::to_string(g) + ".masks"] = q.noisy_masks[g];
        }
        r.extra["depth"] = depth;
        // The scores at the training grid are only needed to predict (eval mode).
        if (!is_training()) {
            const auto& d = o_.grid.dims;
            r.scores = SemanticScores(q, {d[0], d[1], d[2]});
        }
        return r;
    }

    torch::Tensor BaseLossOf(const SscOutput& out, const StepTargets& t, const BaseLoss& base,
                             TermLog* log) const override {
        const auto add = [&](const char* name, const torch::Tensor& v) {
            if (log != nullptr) log->Add(name, v);
            return v;
        };
        torch::Tensor loss =
            add("voxel_ce", base.semantic_weight * (*base.semantic)(out.logits, t.target));
        loss = loss + add("lovasz", o_.config.lovasz_weight *
                                        LovaszSoftmax(torch::softmax(out.logits, 1), t.target));
        if (base.geo_scal) loss = loss + add("geo_scal", GeoScalProtoOcc(out.logits, t.target));
        if (base.sem_scal) loss = loss + add("sem_scal", SemScalProtoOcc(out.logits, t.target));
        const SceneClasses scene =
            MakeSceneClasses(t.output, tables_.sample_weights, out.logits.scalar_type());
        loss = loss + LogTerms("query", GroupLoss(out, "query", scene, *base.semantic), log);
        // The noisy groups' terms summed into one entry each, as the released loss dict.
        QueryTerms rpl;
        for (int g = 0; g < o_.config.noisy_groups; ++g) {
            const std::string prefix = "rpl." + std::to_string(g);
            if (out.extra.count(prefix + ".classes") == 0) break;  // an eval-mode output
            const QueryTerms g_terms = GroupLoss(out, prefix, scene, *base.semantic);
            rpl = rpl.classes.defined()
                      ? QueryTerms{rpl.classes + g_terms.classes, rpl.mask + g_terms.mask,
                                   rpl.dice + g_terms.dice}
                      : g_terms;
        }
        if (rpl.classes.defined()) loss = loss + LogTerms("rpl", rpl, log);
        if (o_.config.depth_weight > 0)
            loss = loss + add("depth", o_.config.depth_weight *
                                           DepthBceLoss(out.extra.at("depth"), t.depth));
        return loss;
    }

    std::shared_ptr<SscBackbone> Copy(const torch::Device& device) const override {
        auto copy = std::make_shared<ProtoOcc>(o_);
        CopyState(*this, *copy);
        copy->to(device);
        return copy;
    }
    std::string Name() const override { return "protoocc"; }
    std::int64_t FeatureDims() const override { return o_.config.proto_dims; }
    int HeadScale() const override { return 2; }
    bool ReadsImages() const override { return true; }
    std::vector<torch::Tensor> ChangedByForward() override {
        return {decoder_->named_parameters()["prototype_EMA_feat.weight"]};
    }

    ResNet& ImageBackbone() { return img_backbone_; }

  private:
    QueryTerms GroupLoss(const SscOutput& out, const std::string& prefix, const SceneClasses& scene,
                         const SemanticLoss& semantic) const {
        const QueryOutput q{
            out.extra.at(prefix + ".classes"), out.extra.at(prefix + ".masks"), {}, {}};
        return QueryGroupLoss(q, scene, semantic, tables_.class_weights, query_);
    }

    // Logs NAME_class, NAME_mask and NAME_dice; returns their sum.
    static torch::Tensor LogTerms(const std::string& name, const QueryTerms& t, TermLog* log) {
        if (log != nullptr) {
            log->Add(name + "_class", t.classes);
            log->Add(name + "_mask", t.mask);
            log->Add(name + "_dice", t.dice);
        }
        return t.classes + t.mask + t.dice;
    }

    ProtoOccModelOptions o_;
    GridSpec splat_grid_;
    std::int64_t bins_ = 0;
    ResNet img_backbone_{nullptr};
    ImageNeck img_neck_{nullptr};
    DepthNet depth_net_{nullptr};
    DualBranchEncoder encoder_{nullptr};
    VoxelHead head_{nullptr};
    QueryDecoder decoder_{nullptr};
    QueryClassTables tables_;
    QueryLossOptions query_;
};

}  // namespace

std::shared_ptr<SscBackbone> MakeProtoOcc(const ProtoOccModelOptions& options) {
    return std::make_shared<ProtoOcc>(options);
}

std::string LoadImageWeights(SscBackbone& model, const std::filesystem::path& file) {
    auto* p = dynamic_cast<ProtoOcc*>(&model);
    if (p == nullptr) Fail("protoocc.image_weights: the model is ", model.Name(), ", not protoocc");
    return LoadStateDict(*p->ImageBackbone(), file);
}

}  // namespace occ::train
