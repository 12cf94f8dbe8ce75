// ProtoOcc's blocks (issue #30) against a python3-torch restatement at tiny sizes in float64. The
// image backbone: torchvision's own ResNet is the oracle (same weights, by name), eval and train
// mode outputs and parameter gradients to 1e-9, and the weight loader's refusals.
#include <gtest/gtest.h>

#include <cstdlib>

#include "TestUtil.hpp"
#include "eval/PythonOracle.hpp"
#include "occ/io/Files.hpp"
#include "protoocc/ResNet.hpp"

namespace occ::train {
namespace {

namespace fs = std::filesystem;

bool HaveTorchvision() {
    return std::system("/usr/bin/python3 -c 'import torchvision' > /dev/null 2>&1") == 0;
}

std::map<std::string, torch::Tensor> LoadDict(const fs::path& file) {
    const std::vector<std::uint8_t> bytes = io::ReadBytes(file);
    const c10::IValue v = torch::pickle_load(std::vector<char>(bytes.begin(), bytes.end()));
    std::map<std::string, torch::Tensor> out;
    for (const auto& e : v.toGenericDict()) out[e.key().toStringRef()] = e.value().toTensor();
    return out;
}

double MaxRelative(const torch::Tensor& a, const torch::Tensor& b) {
    return ((a - b).abs().max() / (b.abs().max() + 1e-30)).item<double>();
}

class ResNetOracle : public ::testing::TestWithParam<std::string> {};

TEST_P(ResNetOracle, OutputsAndGradientsEqualTorchvisionsOnTheSameWeights) {
    OCCNL_NEEDS(HaveTorchvision(), "python3-torchvision is needed (scripts/setup.sh)");
    const std::string depth = GetParam();
    test::TempDir d;
    ASSERT_EQ(test::RunPython(std::string(OCCNL_TESTS_DIR) + "/trainer/resnet_oracle.py " +
                              depth + " " + (d / "w.pt").string() + " " +
                              (d / "oracle.pt").string()),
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
    EXPECT_EQ(LoadStateDict(*r50, d / "r50.pt").size(), 64u);
    // The same file into another depth or width: names or shapes differ.
    ResNet r18(ResNetOptions{"resnet18", 64});
    const std::string extra = test::ErrorOf([&] { LoadStateDict(*r18, d / "r50.pt"); });
    EXPECT_NE(extra.find("r50.pt: holds "), std::string::npos) << extra;
    EXPECT_NE(extra.find(" weights the model does not have (layer1.0.bn3.bias, "),
              std::string::npos)
        << extra;
    ResNet narrow(ResNetOptions{"resnet50", 32});
    EXPECT_NE(test::ErrorOf([&] { LoadStateDict(*narrow, d / "r50.pt"); })
                  .find("r50.pt: bn1.bias has shape [64], the model's is [32]"),
              std::string::npos);
    test::WriteText(d / "junk.pt", "not a torch file");
    EXPECT_NE(test::ErrorOf([&] { LoadStateDict(*r50, d / "junk.pt"); })
                  .find("junk.pt: not a torch.save file ("),
              std::string::npos);
    EXPECT_NE(test::ErrorOf([] { ResNet(ResNetOptions{"resnet99", 64}); })
                  .find("image backbone 'resnet99': expected resnet18"),
              std::string::npos);
}

}  // namespace
}  // namespace occ::train
