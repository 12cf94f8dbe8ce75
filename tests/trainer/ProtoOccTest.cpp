// ProtoOcc's blocks (issue #30) against a python3-torch restatement at tiny sizes in float64. The
// image backbone: torchvision's own ResNet is the oracle (same weights, by name), eval and train
// mode outputs and parameter gradients to 1e-9, and the weight loader's refusals.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cstdlib>
#include <random>

#include "Downsample.hpp"
#include "TestUtil.hpp"
#include "TorchOracle.hpp"
#include "occ/camera/Augment.hpp"
#include "occ/camera/Pinhole.hpp"
#include "occ/io/Files.hpp"
#include "protoocc/DepthNet.hpp"
#include "protoocc/DualBranch.hpp"
#include "protoocc/Neck.hpp"
#include "protoocc/ProtoOccModel.hpp"
#include "protoocc/Prototypes.hpp"
#include "protoocc/QueryDecoder.hpp"
#include "protoocc/ResNet.hpp"
#include "protoocc/ViewTransform.hpp"
#include "protoocc/VoxelHead.hpp"

namespace occ::train {
namespace {

namespace fs = std::filesystem;

using test::HaveTorchvision;
using test::LoadDict;
using test::MaxRelative;
using test::Oracle;

class ResNetOracle : public ::testing::TestWithParam<std::string> {};

TEST_P(ResNetOracle, OutputsAndGradientsEqualTorchvisionsOnTheSameWeights) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torchvision is needed (scripts/setup.sh)");
    const std::string depth = GetParam();
    test::TempDir d;
    ASSERT_EQ(test::RunPython(std::string(OCCNL_TESTS_DIR) + "/trainer/resnet_oracle.py " + depth +
                              " " + (d / "w.pt").string() + " " + (d / "oracle.pt").string()),
              0);
    ResNet net(ResNetOptions{depth, 64});
    net->to(torch::kDouble);
    const std::string sha = LoadStateDict(*net, d / "w.pt");  // fc.* in the file is skipped
    EXPECT_EQ(sha.size(), 64u);
    const auto oracle = LoadDict(d / "oracle.pt");
    const torch::Tensor x = oracle.at("input");
    net->eval();
    {
        torch::NoGradGuard no_grad;
        const std::vector<torch::Tensor> eval = net->forward(x);
        ASSERT_EQ(eval.size(), 4u);
        for (std::size_t s = 0; s < 4; ++s) {
            const torch::Tensor& want = oracle.at("eval.layer" + std::to_string(s + 1));
            ASSERT_EQ(eval[s].sizes(), want.sizes()) << s;
            EXPECT_EQ(eval[s].size(1), net->StageChannels()[s]);
            EXPECT_LT(MaxRelative(eval[s], want), 1e-9) << depth << " eval layer" << s + 1;
        }
    }
    net->train();
    const std::vector<torch::Tensor> train = net->forward(x);
    torch::Tensor loss = torch::zeros({}, torch::kDouble);
    for (std::size_t s = 0; s < 4; ++s) {
        EXPECT_LT(MaxRelative(train[s].detach(), oracle.at("train.layer" + std::to_string(s + 1))),
                  1e-9)
            << depth << " train layer" << s + 1;
        loss = loss + train[s].pow(2).mean();
    }
    loss.backward();
    const auto params = net->named_parameters();
    for (const char* name :
         {"conv1.weight", "bn1.weight", "layer1.0.conv1.weight", "layer4.1.conv2.weight"})
        EXPECT_LT(MaxRelative(params[name].grad(), oracle.at(std::string("grad.") + name)), 1e-9)
            << depth << " grad " << name;
}

INSTANTIATE_TEST_SUITE_P(Depths, ResNetOracle, ::testing::Values("resnet18", "resnet50"));

TEST(ResNetWeights, TheExportScriptsFileLoadsAndWrongFilesAreNamed) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torchvision is needed (scripts/setup.sh)");
    test::TempDir d;
    ASSERT_EQ(test::RunPython(std::string(OCCNL_SOURCE_DIR_FOR_TESTS) +
                              "/scripts/export_resnet50.py --random --seed 1 --out " +
                              (d / "r50.pt").string() + " > /dev/null"),
              0);
    ResNet r50(ResNetOptions{"resnet50", 64});
    const std::string sha = LoadStateDict(*r50, d / "r50.pt");
    EXPECT_EQ(sha.size(), 64u);
    // The script never replaces a file: a second export onto it is refused, the bytes kept.
    EXPECT_NE(test::RunPython(std::string(OCCNL_SOURCE_DIR_FOR_TESTS) +
                              "/scripts/export_resnet50.py --random --seed 2 --out " +
                              (d / "r50.pt").string() + " 2> /dev/null"),
              0);
    EXPECT_EQ(LoadStateDict(*r50, d / "r50.pt"), sha);
    // The same file into another depth or width: names or shapes differ.
    ResNet r18(ResNetOptions{"resnet18", 64});
    const std::string extra = test::ErrorOf([&] { LoadStateDict(*r18, d / "r50.pt"); });
    EXPECT_NE(extra.find("r50.pt: holds "), std::string::npos) << extra;
    EXPECT_NE(extra.find(" weights the model does not have (layer1.0.bn3.bias, "),
              std::string::npos)
        << extra;
    ResNet narrow(ResNetOptions{"resnet50", 32});
    EXPECT_NE(test::ErrorOf([&] {
                  LoadStateDict(*narrow, d / "r50.pt");
              }).find("r50.pt: bn1.bias has shape [64], the model's is [32]"),
              std::string::npos);
    test::WriteText(d / "junk.pt", "not a torch file");
    EXPECT_NE(test::ErrorOf([&] {
                  LoadStateDict(*r50, d / "junk.pt");
              }).find("junk.pt: not a torch.save file ("),
              std::string::npos);
    EXPECT_NE(test::ErrorOf([] {
                  ResNet(ResNetOptions{"resnet99", 64});
              }).find("image backbone 'resnet99': expected resnet18"),
              std::string::npos);
}

TEST(ImageNeck, EqualsItsRestatementOnTheSameWeights) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torch is needed (scripts/setup.sh)");
    test::TempDir d;
    const auto oracle = Oracle(d, "neck_oracle.py");
    ImageNeck neck(24, 40, 16);
    neck->to(torch::kDouble);
    LoadStateDict(*neck, d / "w.pt");
    const torch::Tensor c4 = oracle.at("c4").clone().requires_grad_();
    const torch::Tensor c5 = oracle.at("c5").clone().requires_grad_();
    const torch::Tensor out = neck->forward(c4, c5);
    ASSERT_EQ(out.sizes(), torch::IntArrayRef({2, 16, 6, 10}));
    EXPECT_LT(MaxRelative(out.detach(), oracle.at("out")), 1e-12);
    out.pow(2).sum().backward();
    EXPECT_LT(MaxRelative(c4.grad(), oracle.at("grad.c4")), 1e-12);
    EXPECT_LT(MaxRelative(c5.grad(), oracle.at("grad.c5")), 1e-12);
    EXPECT_LT(MaxRelative(neck->named_parameters()["lateral5.weight"].grad(),
                          oracle.at("grad.lateral5.weight")),
              1e-12);
    EXPECT_NE(test::ErrorOf([&] { neck->forward(c4, c4); }).find("are not twice the stride-32"),
              std::string::npos);
}

TEST(ProtoOccLabels, TheX2RuleTakesTheLargestClassElseTheModeOfEmptyAndIgnored) {
    GridSpec g;
    g.dims = {2, 2, 2};
    const auto x2 = [&](std::vector<std::uint8_t> l) {
        return DownsampleLabels(l, g, 2, LabelDownscale::kProtoOcc)[0];
    };
    EXPECT_EQ(x2({9, 9, 9, 9, 9, 9, 3, 0}), 9);  // the largest class, not the most frequent
    EXPECT_EQ(x2({3, 3, 3, 3, 3, 3, 3, 12}), 12);
    EXPECT_EQ(x2({255, 255, 255, 255, 255, 255, 255, 1}), 1);  // one class voxel is enough
    EXPECT_EQ(x2({255, 255, 255, 255, 255, 0, 0, 0}), 255);    // no class: the mode
    EXPECT_EQ(x2({255, 255, 255, 255, 0, 0, 0, 0}), 0);        // a tie: the smaller value
    EXPECT_EQ(ParseLabelDownscale("protoocc"), LabelDownscale::kProtoOcc);
    // Against the restatement with torch.mode on a random 32 x 32 x 8 grid.
    OCCNL_NEEDS(HaveTorchvision(), "python3-torch is needed (scripts/setup.sh)");
    g.dims = {32, 32, 8};
    std::vector<std::uint8_t> labels(static_cast<std::size_t>(g.NumVoxels()));
    std::mt19937 rng(4);
    std::uniform_int_distribution<int> kind(0, 99), cls(1, 19);
    for (std::uint8_t& l : labels) {
        const int k = kind(rng);
        l = k < 60 ? 0 : k < 85 ? 255 : static_cast<std::uint8_t>(cls(rng));
    }
    test::TempDir d;
    test::WriteRaw(d / "grid.bin", labels);
    ASSERT_EQ(test::RunPython(std::string(OCCNL_TESTS_DIR) + "/trainer/protoocc_downsample.py " +
                              (d / "grid.bin").string() + " 32 32 8 " + (d / "out.bin").string()),
              0);
    EXPECT_EQ(DownsampleLabels(labels, g, 2, LabelDownscale::kProtoOcc),
              test::ReadRaw(d / "out.bin"));
}

TEST(VoxelHead, OutputsAndTheVoxelLossesEqualTheirRestatement) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torch is needed (scripts/setup.sh)");
    test::TempDir d;
    const auto oracle = Oracle(d, "voxel_head_oracle.py");
    VoxelHead head(12, 8, 20);
    head->to(torch::kDouble);
    LoadStateDict(*head, d / "w.pt");
    const torch::Tensor labels = oracle.at("labels");
    for (const std::string loss : {"geo", "sem", "lovasz"}) {
        const torch::Tensor x = oracle.at("input").clone().requires_grad_();
        const auto [logits, features] = head->forward(x);
        EXPECT_LT(MaxRelative(logits.detach(), oracle.at("logits")), 1e-12);
        EXPECT_LT(MaxRelative(features.detach(), oracle.at("features")), 1e-12);
        const torch::Tensor value = loss == "geo" ? GeoScalProtoOcc(logits, labels)
                                    : loss == "sem"
                                        ? SemScalProtoOcc(logits, labels)
                                        : LovaszSoftmax(torch::softmax(logits, 1), labels);
        EXPECT_NEAR(value.item<double>(), oracle.at(loss).item<double>(), 1e-12) << loss;
        value.backward();
        EXPECT_LT(MaxRelative(x.grad(), oracle.at("grad." + loss)), 1e-9) << loss;
    }
    // Lovasz-softmax is 0 for a perfect prediction and ignores the ignored voxels.
    const torch::Tensor perfect =
        torch::one_hot(labels.clamp_max(19), 20).permute({0, 4, 1, 2, 3}).to(torch::kDouble);
    EXPECT_NEAR(LovaszSoftmax(perfect, labels).item<double>(), 0.0, 1e-12);
}

TEST(DepthNet, OutputsAndGradientsEqualItsRestatementAndTheCameraNumbersTheirSource) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torch is needed (scripts/setup.sh)");
    test::TempDir d;
    const auto oracle = Oracle(d, "depth_net_oracle.py");
    const torch::Tensor cam =
        CameraMlpInput(oracle.at("p2"), oracle.at("tr"), oracle.at("post_rot"),
                       oracle.at("post_tran"), oracle.at("bda"));
    ASSERT_EQ(cam.sizes(), torch::IntArrayRef({2, 33}));
    EXPECT_LT(MaxRelative(cam, oracle.at("mlp_input")), 1e-12);
    DepthNet net(16, 8, 6, 10);
    net->to(torch::kDouble);
    LoadStateDict(*net, d / "w.pt");  // every released name but the deformable conv's
    net->eval();
    const torch::Tensor features = oracle.at("features").clone().requires_grad_();
    const torch::Tensor mlp = oracle.at("mlp_input").clone().requires_grad_();
    const torch::Tensor out = net->forward(features, mlp);
    ASSERT_EQ(out.sizes(), torch::IntArrayRef({2, 16, 6, 10}));  // 10 depth logits + 6 context
    EXPECT_LT(MaxRelative(out.detach(), oracle.at("out")), 1e-12);
    out.pow(2).sum().backward();
    EXPECT_LT(MaxRelative(features.grad(), oracle.at("grad.features")), 1e-10);
    EXPECT_LT(MaxRelative(mlp.grad(), oracle.at("grad.mlp_input")), 1e-10);
    EXPECT_LT(MaxRelative(net->named_parameters()["depth_conv.3.aspp3.atrous_conv.weight"].grad(),
                          oracle.at("grad.aspp3")),
              1e-10);
    // The depth BCE on the same net's probabilities, against bins with holes.
    const torch::Tensor probs = oracle.at("depth_probs").clone().requires_grad_();
    const torch::Tensor loss = DepthBceLoss(probs, oracle.at("depth_bins"));
    EXPECT_NEAR(loss.item<double>(), oracle.at("depth_loss").item<double>(), 1e-12);
    loss.backward();
    EXPECT_LT(MaxRelative(probs.grad(), oracle.at("grad.depth_probs")), 1e-12);
    EXPECT_EQ(DepthBceLoss(probs, torch::full({2, 6, 10}, -1, torch::kLong)).item<double>(), 0.0);
}

TEST(DualBranchEncoder, EvalAndTrainOutputsAndGradientsEqualItsRestatement) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torch is needed (scripts/setup.sh)");
    test::TempDir d;
    const auto oracle = Oracle(d, "dual_branch_oracle.py");
    DualBranchOptions o;
    o.in_channels = 6;
    o.out_channels = 8;
    o.z = 8;
    DualBranchEncoder enc(o);
    enc->to(torch::kDouble);
    LoadStateDict(*enc, d / "w.pt");  // the released names, all of them
    const torch::Tensor x = oracle.at("input").clone().requires_grad_();
    enc->eval();
    const torch::Tensor out = enc->forward(x);
    ASSERT_EQ(out.sizes(), torch::IntArrayRef({2, 8, 16, 16, 8}));
    EXPECT_LT(MaxRelative(out.detach(), oracle.at("eval")), 1e-10);
    out.pow(2).mean().backward();
    EXPECT_LT(MaxRelative(x.grad(), oracle.at("grad.input")), 1e-9);
    EXPECT_LT(
        MaxRelative(enc->named_parameters()["bev_encoder_backbone.layers.1.2.grn.gamma"].grad(),
                    oracle.at("grad.grn")),
        1e-9);
    enc->train();
    torch::NoGradGuard no_grad;
    EXPECT_LT(MaxRelative(enc->forward(oracle.at("input")), oracle.at("train")), 1e-10);
}

TEST(Prototypes, AdaptiveMeansAndTheEmaBankEqualAVoxelByVoxelRestatement) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torch is needed (scripts/setup.sh)");
    test::TempDir d;
    ASSERT_EQ(test::RunPython(std::string(OCCNL_TESTS_DIR) + "/trainer/prototype_oracle.py " +
                              (d / "oracle.pt").string()),
              0);
    const auto oracle = LoadDict(d / "oracle.pt");
    torch::Tensor bank = torch::zeros({6, 5}, torch::kDouble);
    torch::Tensor unseen = torch::ones({6}, torch::kBool);
    for (int step = 0; step < 3; ++step) {
        const std::string s = std::to_string(step);
        const torch::Tensor logits = oracle.at("logits" + s).clone().requires_grad_();
        const torch::Tensor feats = oracle.at("feats" + s).clone().requires_grad_();
        const torch::Tensor proto = AdaptivePrototypes(logits, feats);
        EXPECT_LT((proto.detach() - oracle.at("proto" + s)).abs().max().item<double>(), 1e-12);
        EXPECT_EQ(proto[step].abs().sum().item<double>(), 0.0) << "the class that never wins";
        proto.pow(2).sum().backward();
        EXPECT_LT((feats.grad() - oracle.at("grad" + s)).abs().max().item<double>(), 1e-12);
        EXPECT_FALSE(logits.grad().defined()) << "no gradient into the logits";
        MovePrototypeBank(bank, unseen, proto);
        EXPECT_LT((bank - oracle.at("bank" + s)).abs().max().item<double>(), 1e-12) << step;
    }
    EXPECT_FALSE(unseen.any().item<bool>());
}

// The restatement's decoder (5 classes, 16 channels, 4 heads, 6-d features, no dropout) in
// float64 with its weights from `d`.
QueryDecoder OracleDecoder(const test::TempDir& d, int noisy_groups) {
    QueryDecoderOptions o;
    o.classes = 5;
    o.channels = 16;
    o.heads = 4;
    o.proto_dims = 6;
    o.attn_dropout = 0.0;
    o.noisy_groups = noisy_groups;
    QueryDecoder dec(o);
    dec->to(torch::kDouble);
    LoadStateDict(*dec, d / "w.pt");
    return dec;
}

TEST(QueryDecoder, EvalOutputsGradientsTheSemanticScoresAndATrainingStepEqualItsRestatement) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torch is needed (scripts/setup.sh)");
    test::TempDir d;
    const auto oracle = Oracle(d, "query_decoder_oracle.py");
    QueryDecoder dec = OracleDecoder(d, 0);
    const torch::Tensor voxels = oracle.at("voxels").clone().requires_grad_();
    dec->eval();
    const QueryOutput out = dec->forward(voxels, oracle.at("logits"), oracle.at("feats"));
    ASSERT_EQ(out.classes.sizes(), torch::IntArrayRef({2, 5, 6}));
    ASSERT_EQ(out.masks.sizes(), torch::IntArrayRef({2, 5, 4, 4, 2}));
    EXPECT_LT(MaxRelative(out.classes.detach(), oracle.at("cls")), 1e-12);
    EXPECT_LT(MaxRelative(out.masks.detach(), oracle.at("masks")), 1e-12);
    (out.classes.sum() + out.masks.pow(2).sum()).backward();
    EXPECT_LT(MaxRelative(voxels.grad(), oracle.at("grad.voxels")), 1e-10);
    EXPECT_LT(MaxRelative(dec->named_parameters()["prototype_EMA_feat.weight"].grad(),
                          oracle.at("grad.bank")),
              1e-10);  // the bank is a parameter too, as released
    const torch::Tensor sem =
        SemanticScores({out.classes.detach(), out.masks.detach(), {}, {}}, {8, 8, 4});
    EXPECT_LT(MaxRelative(sem, oracle.at("semantic")), 1e-12);
    dec->train();
    const QueryOutput t =
        dec->forward(oracle.at("voxels"), oracle.at("logits"), oracle.at("feats"));
    EXPECT_LT(MaxRelative(dec->named_parameters()["prototype_EMA_feat.weight"].detach(),
                          oracle.at("train.bank")),
              1e-12);
    const torch::Tensor first = dec->named_buffers()["proto_first_flag"] > 0.5;
    EXPECT_TRUE(torch::equal(first, oracle.at("train.first")));
    EXPECT_TRUE(first[3].item<bool>()) << "class 3 unseen";
    EXPECT_LT(MaxRelative(t.classes.detach(), oracle.at("train.cls")), 1e-12);
    EXPECT_LT(MaxRelative(t.masks.detach(), oracle.at("train.masks")), 1e-12);
}

TEST(QueryDecoder, NoisyGroupsAndTheReleasedRescalingEqualTheirRestatement) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torch is needed (scripts/setup.sh)");
    test::TempDir d;
    const auto oracle = Oracle(d, "query_decoder_oracle.py");
    QueryDecoder dec = OracleDecoder(d, 2);
    dec->train();
    const QueryOutput out = dec->forward(oracle.at("voxels"), oracle.at("logits"),
                                         oracle.at("feats"), oracle.at("rpl.noisy"));
    const torch::Tensor& cls = oracle.at("rpl.cls");
    const torch::Tensor& masks = oracle.at("rpl.masks");
    EXPECT_LT(MaxRelative(out.classes.detach(), cls.narrow(1, 10, 5)), 1e-12);
    EXPECT_LT(MaxRelative(out.masks.detach(), masks.narrow(1, 10, 5)), 1e-12);
    ASSERT_EQ(out.noisy_classes.size(), 2u);
    for (std::int64_t g = 0; g < 2; ++g) {
        EXPECT_LT(MaxRelative(out.noisy_classes[static_cast<std::size_t>(g)].detach(),
                              cls.narrow(1, 5 * g, 5)),
                  1e-12)
            << g;
        EXPECT_LT(MaxRelative(out.noisy_masks[static_cast<std::size_t>(g)].detach(),
                              masks.narrow(1, 5 * g, 5)),
                  1e-12)
            << g;
    }
    // Evaluation has no noisy groups.
    dec->eval();
    EXPECT_TRUE(dec->forward(oracle.at("voxels"), oracle.at("logits"), oracle.at("feats"))
                    .noisy_classes.empty());
    // The released rescaling, growing and shrinking.
    const torch::Tensor in = oracle.at("scale.in");
    EXPECT_TRUE(torch::equal(ScaleMaskAsReleased(in, {9, 9, 5}), oracle.at("scale.up")));
    EXPECT_TRUE(torch::equal(ScaleMaskAsReleased(in, {7, 8, 3}), oracle.at("scale.down")));
}

TEST(QueryDecoder, NoisyMasksFlipAboutTheirShareAndKeepTheirShape) {
    torch::manual_seed(3);
    // Two classes: 0 everywhere but a 4 x 4 x 2 block of class 1 in a 16 x 16 x 8 grid.
    torch::Tensor labels = torch::zeros({1, 16, 16, 8}, torch::kLong);
    labels.index_put_({0, torch::indexing::Slice(4, 8), torch::indexing::Slice(4, 8),
                       torch::indexing::Slice(2, 4)},
                      1);
    const torch::Tensor none = NoisyClassMasks(labels, 3, 2, 0.0, 0.0);
    ASSERT_EQ(none.sizes(), torch::IntArrayRef({1, 6, 16, 16, 8}));
    // Without flips each mask is its class's, or its rescaled copy (a cube of side 17).
    for (std::int64_t g = 0; g < 3; ++g) {
        const torch::Tensor m = none[0][2 * g + 1];
        const bool same = torch::equal(m, labels[0] == 1);
        const bool scaled = torch::equal(m, ScaleMaskAsReleased(labels[0] == 1, {17, 17, 9}));
        EXPECT_TRUE(same || scaled) << g;
    }
    // With mask_noise 0.2 about 0.2 x area voxels flip (XOR), over many draws.
    // (A rescaled draw differs from the block in far more voxels: left out by its count.)
    double flipped = 0.0;
    int kept = 0;
    const torch::Tensor base = labels[0] == 1;
    for (int draw = 0; draw < 60; ++draw) {
        const double x = torch::logical_xor(NoisyClassMasks(labels, 1, 2, 0.2, 0.0)[0][1], base)
                             .sum()
                             .item<double>();
        if (x >= 30) continue;
        flipped += x;
        ++kept;
    }
    ASSERT_GT(kept, 15);
    EXPECT_NEAR(flipped / kept, 0.2 * 32, 1.5);  // area 32: 6.4 flips expected
    // The attention mask: 2 groups of 3 before 3 matching queries.
    const torch::Tensor a = NoisyGroupAttentionMask(2, 3);
    const std::vector<std::string> rows = {"000111000", "000111000", "000111000",
                                           "111000000", "111000000", "111000000",
                                           "111111000", "111111000", "111111000"};
    for (std::int64_t r = 0; r < 9; ++r)
        for (std::int64_t c = 0; c < 9; ++c)
            EXPECT_EQ(a[r][c].item<bool>(),
                      rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] == '1')
                << r << ", " << c;
}

// KITTI sequence 00's P2 and Tr (calib.txt).
Eigen::Matrix<double, 3, 4> KittiP2() {
    Eigen::Matrix<double, 3, 4> p;
    p << 718.856, 0, 607.1928, 45.38225, 0, 718.856, 185.2157, -0.1130887, 0, 0, 1, 0.003779761;
    return p;
}
Eigen::Matrix4d KittiTr() {
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    t.topRows<3>() << 4.276802385584e-04, -9.999672484946e-01, -8.084491683471e-03,
        -1.198459927713e-02, -7.210626507497e-03, 8.081198471645e-03, -9.999413164504e-01,
        -5.403984729748e-02, 9.999738645903e-01, 4.859485810390e-04, -7.206933692422e-03,
        -2.921968648686e-01;
    return t;
}

template <int R, int C>
torch::Tensor ToTensor(const Eigen::Matrix<double, R, C>& m) {
    torch::Tensor t = torch::empty({R, C}, torch::kDouble);
    for (int r = 0; r < R; ++r)
        for (int c = 0; c < C; ++c) t[r][c] = m(r, c);
    return t;
}

// The lift inverts the camera: every frustum point, taken back through the BDA and projected
// with occ::camera's Pinhole and the augmentation (the forward pipeline, tested on its own), lands
// on its feature pixel's image coordinates at its depth bin.
TEST(ViewTransform, EveryFrustumPointProjectsBackToItsPixelAndDepth) {
    const camera::ImageAugConfig config{320, 96};
    const GridSpec grid{{0.0f, -25.6f, -2.0f}, 0.4f, {128, 128, 16}};
    const camera::Pinhole cam(KittiP2(), KittiTr(), 1241, 376);
    const camera::DepthBins bins;
    const int feat_w = 20, feat_h = 6;
    std::vector<camera::ImageAug> augs;
    std::vector<camera::BdaAug> bdas;
    std::vector<torch::Tensor> p2, tr, rot, tran, bda;
    for (const std::uint64_t key : {3u, 8u}) {
        augs.push_back(camera::SampleImageAug(config, 1241, 376, true, key));
        bdas.push_back(camera::SampleBda(grid, true, key + 1));
        p2.push_back(ToTensor(KittiP2()));
        tr.push_back(ToTensor(KittiTr()));
        rot.push_back(ToTensor(augs.back().post_rot));
        tran.push_back(ToTensor<3, 1>(augs.back().post_tran).reshape({3}));
        bda.push_back(ToTensor(bdas.back().matrix));
    }
    const torch::Tensor g =
        FrustumGeometry(torch::stack(p2), torch::stack(tr), torch::stack(rot), torch::stack(tran),
                        torch::stack(bda), 320, 96, feat_w, feat_h, bins);
    ASSERT_EQ(g.sizes(), torch::IntArrayRef({2, bins.Bins(), feat_h, feat_w, 3}));
    const auto a = g.accessor<double, 5>();
    double worst_px = 0, worst_depth = 0;
    for (int b = 0; b < 2; ++b) {
        const Eigen::Matrix4d undo = bdas[static_cast<std::size_t>(b)].matrix.inverse();
        for (int k = 0; k < bins.Bins(); ++k)
            for (int i = 0; i < feat_h; ++i)
                for (int j = 0; j < feat_w; ++j) {
                    const Eigen::Vector4d p(a[b][k][i][j][0], a[b][k][i][j][1], a[b][k][i][j][2],
                                            1);
                    const auto proj = cam.Project((undo * p).head<3>());
                    ASSERT_TRUE(proj.has_value());
                    const Eigen::Vector2d uv = augs[static_cast<std::size_t>(b)].Apply(proj->uv);
                    worst_px = std::max(
                        worst_px, (uv - Eigen::Vector2d(j * 319.0 / 19, i * 95.0 / 5)).norm());
                    worst_depth = std::max(worst_depth, std::abs(proj->depth - (2.0 + 0.5 * k)));
                }
    }
    EXPECT_LT(worst_px, 1e-8);
    EXPECT_LT(worst_depth, 1e-9);
}

// Sum pooling against a plain loop in double, values and gradients: each voxel's features are the
// sum over the points inside it of depth x context; points outside the grid count nowhere.
// Both index rules, each against its own loop (truncation: the released voxel_pooling's .long()).
TEST(ViewTransform, SplatIsTheSumOfDepthTimesContextPerVoxelAndSoAreItsGradients) {
    torch::manual_seed(5);
    const GridSpec grid{{0.0f, -3.2f, -2.0f}, 0.8f, {8, 8, 4}};
    const std::int64_t b = 2, n_depth = 5, h = 3, w = 4, channels = 6;
    const torch::Tensor lo = torch::tensor({-1.0, -4.5, -3.0}, torch::kDouble);
    const torch::Tensor hi = torch::tensor({7.5, 3.7, 1.8}, torch::kDouble);
    const torch::Tensor geometry =
        lo + (hi - lo) * torch::rand({b, n_depth, h, w, 3}, torch::kDouble);
    for (const VoxelIndexRule rule : {VoxelIndexRule::kTruncate, VoxelIndexRule::kFloor}) {
        torch::Tensor depth =
            torch::softmax(torch::randn({b, n_depth, h, w}, torch::kDouble), 1).requires_grad_();
        torch::Tensor context = torch::randn({b, channels, h, w}, torch::kDouble).requires_grad_();
        const torch::Tensor out = SplatToVoxels(depth, context, geometry, grid, rule);
        ASSERT_EQ(out.sizes(), torch::IntArrayRef({b, channels, 8, 8, 4}));
        const torch::Tensor weight = torch::randn(out.sizes(), torch::kDouble);
        (out * weight).sum().backward();
        std::vector<double> want(static_cast<std::size_t>(out.numel()), 0.0);
        torch::Tensor want_dd = torch::zeros_like(depth), want_dc = torch::zeros_like(context);
        const auto ga = geometry.accessor<double, 5>();
        const auto da = depth.accessor<double, 4>();
        const auto ca = context.accessor<double, 4>();
        const auto wa = weight.accessor<double, 5>();
        int inside = 0;
        for (int s = 0; s < b; ++s)
            for (int k = 0; k < n_depth; ++k)
                for (int i = 0; i < h; ++i)
                    for (int j = 0; j < w; ++j) {
                        int v[3];
                        bool in = true;
                        for (int axis = 0; axis < 3; ++axis) {
                            v[axis] = static_cast<int>(
                                (rule == VoxelIndexRule::kTruncate
                                     ? std::trunc((ga[s][k][i][j][axis] - grid.origin[axis]) / 0.8)
                                     : std::floor((ga[s][k][i][j][axis] - grid.origin[axis]) /
                                                  0.8)));
                            in = in && v[axis] >= 0 &&
                                 v[axis] < grid.dims[static_cast<std::size_t>(axis)];
                        }
                        if (!in) continue;
                        ++inside;
                        for (int c = 0; c < channels; ++c) {
                            const std::size_t at = static_cast<std::size_t>(
                                ((((s * channels + c) * 8 + v[0]) * 8 + v[1]) * 4) + v[2]);
                            want[at] += da[s][k][i][j] * ca[s][c][i][j];
                            want_dd[s][k][i][j] += ca[s][c][i][j] * wa[s][c][v[0]][v[1]][v[2]];
                            want_dc[s][c][i][j] += da[s][k][i][j] * wa[s][c][v[0]][v[1]][v[2]];
                        }
                    }
        EXPECT_GT(inside, 40);
        EXPECT_LT(inside, 2 * 5 * 3 * 4);  // some points fall outside and are dropped
        const torch::Tensor flat = out.detach().reshape(-1);
        double worst = 0;
        for (std::size_t n = 0; n < want.size(); ++n)
            worst = std::max(worst,
                             std::abs(flat[static_cast<std::int64_t>(n)].item<double>() - want[n]));
        EXPECT_LT(worst, 1e-12);
        EXPECT_LT((depth.grad() - want_dd).abs().max().item<double>(), 1e-12);
        EXPECT_LT((context.grad() - want_dc).abs().max().item<double>(), 1e-12);
    }
}

// The released rule's quirk: a point up to one voxel below the grid lands in voxel 0.
TEST(ViewTransform, TruncationPutsAPointJustBelowTheGridIntoItsFirstVoxel) {
    const GridSpec grid{{0.0f, -3.2f, -2.0f}, 0.8f, {8, 8, 4}};
    const torch::Tensor geometry =
        torch::tensor({1.0, 0.1, -2.3}, torch::kDouble).reshape({1, 1, 1, 1, 3});
    const torch::Tensor depth = torch::ones({1, 1, 1, 1}, torch::kDouble);
    const torch::Tensor context = torch::full({1, 1, 1, 1}, 2.0, torch::kDouble);
    const torch::Tensor kept = SplatToVoxels(depth, context, geometry, grid);
    EXPECT_EQ(kept[0][0][1][4][0].item<double>(), 2.0);
    EXPECT_EQ(kept.sum().item<double>(), 2.0);
    EXPECT_EQ(
        SplatToVoxels(depth, context, geometry, grid, VoxelIndexRule::kFloor).sum().item<double>(),
        0.0);
}

// The whole model as ProtoOccModel.cpp composes the blocks: its eval-mode forward against
// tests/trainer/protoocc_network.py, which composes the block restatements above on the same
// weights (loaded by name: every parameter and buffer of the one is the other's). A wrong stage
// into the neck, a wrong channel split of the depth net or a wrong grid for the splat would show
// here and in no block test. The voxel head's gains make the prototypes' gate pass some voxels of
// two classes and stop the rest.
TEST(ProtoOccModel, EvalForwardAndGradientsEqualTheComposedRestatementOnTheSameWeights) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torch is needed (scripts/setup.sh)");
    test::TempDir d;
    const auto oracle = Oracle(d, "protoocc_network.py");
    ProtoOccModelOptions o;
    o.config.image_backbone = "resnet18";
    o.config.image_width = 8;
    o.config.neck_channels = 16;
    o.config.context = 6;
    o.config.voxel_channels = 16;
    o.config.proto_dims = 6;
    o.config.convnext_blocks = 1;
    o.config.noisy_groups = 2;
    o.config.query_points = 64;
    o.camera.image.width = 64;
    o.camera.image.height = 32;
    o.grid.voxel_size = 3.2f;  // the splat's grid is 8 x 8 x 4 of 6.4 m
    o.grid.dims = {16, 16, 8};
    const std::shared_ptr<SscBackbone> model = MakeProtoOcc(o);
    model->to(torch::kDouble);
    LoadStateDict(*model, d / "w.pt");
    model->eval();
    ModelInput in;
    in.image = oracle.at("image");
    in.p2 = oracle.at("p2");
    in.lidar2cam = oracle.at("tr");
    in.post_rot = oracle.at("post_rot");
    in.post_tran = oracle.at("post_tran");
    in.bda = oracle.at("bda");
    const SscOutput out = model->Forward(in);
    ASSERT_EQ(out.scores.sizes(), torch::IntArrayRef({2, 20, 16, 16, 8}));
    EXPECT_LT(MaxRelative(out.logits.detach(), oracle.at("logits")), 1e-10);
    EXPECT_LT(MaxRelative(out.extra.at("depth").detach(), oracle.at("depth")), 1e-10);
    EXPECT_LT(MaxRelative(out.scores.detach(), oracle.at("scores")), 1e-10);
    out.scores.pow(2).mean().backward();
    for (const char* name :
         {"img_backbone.layer3.0.conv1.weight", "depth_net.context_conv.weight",
          "img_bev_encoder_backbone.vox_branch1.0.weight", "cnn3d_decoder.conv.weight",
          "prototype_query_decoder.cls_embed.weight"}) {
        const torch::Tensor g = model->named_parameters()[name].grad();
        ASSERT_TRUE(g.defined()) << name;
        EXPECT_GT(g.abs().max().item<double>(), 0.0) << name;
        EXPECT_LT(MaxRelative(g, oracle.at(std::string("grad.") + name)), 1e-8) << name;
    }
}

}  // namespace
}  // namespace occ::train
