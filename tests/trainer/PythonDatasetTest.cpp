// occnl_pack.torch.PackDataset (scripts/occnl_pack/torch.py, Debian's python3-torch) against the
// trainer's FrameSource: the same frames in the same order and, byte for byte, the same input
// and target tensors, at the pack's grid and coarsened with each label rule, flips included.
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "Data.hpp"
#include "Downsample.hpp"
#include "TrainerPack.hpp"
#include "eval/PythonOracle.hpp"
#include "occ/io/Files.hpp"

namespace occ::train {
namespace {

namespace fs = std::filesystem;

void Append(std::string& out, const torch::Tensor& t) {
    const torch::Tensor c = t.contiguous();
    out.append(static_cast<const char*>(c.data_ptr()), c.nbytes());
}

TEST(PythonDataset, YieldsTheTrainersBatchesByteForByte) {
    OCCNL_NEEDS(test::RunPython("-c 'import numpy, zstandard, torch' > /dev/null 2>&1") == 0,
                "/usr/bin/python3 with numpy, zstandard and torch");
    const auto pack = std::make_shared<const pack::Pack>(pack::Pack::Open(test::Asym50TestPack()));
    const std::vector<std::string>& train = pack->GetManifest().recipe.train;
    ASSERT_FALSE(train.empty());
    for (const auto& [k, rule] : std::vector<std::pair<int, std::string>>{
             {1, "lmscnet"}, {2, "lmscnet"}, {2, "monoscene"}, {4, "protoocc"}}) {
        SCOPED_TRACE("downsample " + std::to_string(k) + ", " + rule);
        const FrameSource source(pack, "asym-50", train, test::PackData::Get().Root(), k, 0,
                                 ParseLabelDownscale(rule));
        std::string want_frames, want_bytes;
        for (std::size_t i = 0; i < source.Size(); ++i) {
            const FrameRef& f = source.Frame(i);
            want_frames += f.sequence + " " + io::FrameName(f.frame) + "\n";
            auto [input, target] = source.Load(i);
            Append(want_bytes, input);
            Append(want_bytes, target);
        }
        auto [fx, ft] = source.Load(0, true, true);
        Append(want_bytes, fx);
        Append(want_bytes, ft);

        test::TempDir d;
        const std::string args =
            std::string(OCCNL_TESTS_DIR) + "/trainer/pack_dataset_batches.py " +
            OCCNL_SOURCE_DIR_FOR_TESTS + "/scripts " + test::Asym50TestPack().string() +
            " asym-50 train " + test::PackData::Get().Root().string() + " " + std::to_string(k) +
            " " + rule + " " + (d / "frames.txt").string() + " " + (d / "batches.raw").string();
        ASSERT_EQ(test::RunPython(args), 0) << args;
        EXPECT_EQ(io::ReadText(d / "frames.txt"), want_frames);
        const std::string got = io::ReadText(d / "batches.raw");
        ASSERT_EQ(got.size(), want_bytes.size());
        EXPECT_TRUE(got == want_bytes) << "the tensors' bytes differ";
    }
}

TEST(PythonDataset, NamesAMissingInputFileAndAnUnknownSplit) {
    OCCNL_NEEDS(test::RunPython("-c 'import numpy, zstandard, torch' > /dev/null 2>&1") == 0,
                "/usr/bin/python3 with numpy, zstandard and torch");
    test::TempDir d;
    const std::string code =
        "import sys; sys.path.insert(0, \"" + std::string(OCCNL_SOURCE_DIR_FOR_TESTS) +
        "/scripts\")\nfrom occnl_pack.torch import PackDataset\n"
        "try:\n    PackDataset(\"" +
        test::Asym50TestPack().string() +
        "\", \"asym-50\", \"nope\", \"/\")\n"
        "except KeyError as e:\n    print(\"split:\", e)\n"
        "ds = PackDataset(\"" +
        test::Asym50TestPack().string() + "\", \"asym-50\", \"train\", \"" +
        (d / "empty").string() +
        "\")\n"
        "try:\n    ds[0]\nexcept FileNotFoundError as e:\n    print(\"input:\", e)\n";
    test::WriteText(d / "t.py", code);
    ASSERT_EQ(test::RunPython((d / "t.py").string() + " > " + (d / "out.txt").string()), 0);
    const std::string out = io::ReadText(d / "out.txt");
    EXPECT_NE(out.find("split: '" + test::Asym50TestPack().string() + ": no split nope"),
              std::string::npos)
        << out;
    EXPECT_NE(out.find("input: " + (d / "empty").string() + "/sequences/00/voxels/000000.bin"),
              std::string::npos)
        << out;
}

}  // namespace
}  // namespace occ::train
