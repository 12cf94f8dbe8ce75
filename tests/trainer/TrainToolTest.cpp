// `occnl-train` end to end: usage and bad-input exit codes, and a short run whose predictions
// `occnl eval` accepts as a submission.
#include <gtest/gtest.h>

#include "ToolRunner.hpp"
#include "occ/io/Files.hpp"
#include "occ/pack/Builder.hpp"
#include "pack/PackFixture.hpp"

namespace occ::train {
namespace {

namespace fs = std::filesystem;

test::RunResult RunTrain(const std::string& args) {
    return test::RunProgram(OCCNL_TRAIN_PATH, args);
}

TEST(TrainTool, ExitCodesAndAShortRunThatEvalAccepts) {
    EXPECT_EQ(RunTrain("").code, 2);
    EXPECT_EQ(RunTrain("--no-such-flag").code, 2);
    const test::RunResult devices = RunTrain("--devices");
    EXPECT_EQ(devices.code, 0);
    EXPECT_NE(devices.output.find("LibTorch"), std::string::npos);

    test::TempDir d;
    const fs::path root = test::PackData::Get().Root();
    pack::BuildOptions o;
    o.variants = {"refined"};
    pack::BuildPack(root, d / "pack", test::PackData::Get().MakeRecipe(), io::DefaultClassTable(),
                    o);
    test::WriteText(d / "c.yaml",
                    "name: cli\n"
                    "data: {train_variant: refined, train_sequences: [0], valid_sequences: [8], "
                    "downsample: 2,\n"
                    "       workers: 1, max_train_frames: 2, max_valid_frames: 2}\n"
                    "train: {epochs: 1, batch_size: 2, lr: 0.003}\n");
    const std::string common = " --pack " + (d / "pack").string() + " --input " + root.string() +
                               " --out " + (d / "run").string();
    const test::RunResult bad = RunTrain("--config " + (d / "nope.yaml").string() + common);
    EXPECT_EQ(bad.code, 1) << bad.output;
    EXPECT_NE(bad.output.find("occnl-train: error: "), std::string::npos) << bad.output;
    EXPECT_EQ(RunTrain("--config " + (d / "c.yaml").string() + common + " --device cuda:7").code,
              1);
    const test::RunResult run =
        RunTrain("--config " + (d / "c.yaml").string() + common + " --predict");
    ASSERT_EQ(run.code, 0) << run.output;
    EXPECT_NE(run.output.find("epoch   1"), std::string::npos) << run.output;
    EXPECT_TRUE(fs::exists(d / "run/log.json"));
    EXPECT_TRUE(fs::exists(d / "run/checkpoints/last.pt"));
    // Two frames predicted of the five of sequence 08: a partial submission, scored with
    // --allow-partial.
    const test::RunResult eval = test::RunTool(
        "eval --dataset " + root.string() + " --predictions " + (d / "run/predictions").string() +
        " --labels " + (d / "pack").string() + " --allow-partial");
    EXPECT_EQ(eval.code, 0) << eval.output;
    EXPECT_NE(eval.output.find("frames scored  2 of 5"), std::string::npos) << eval.output;
    // Meaningless combinations and counts are usage errors.
    EXPECT_EQ(RunTrain("--config " + (d / "c.yaml").string() + common + " --predict-ema").code, 2);
    EXPECT_EQ(RunTrain("--config " + (d / "c.yaml").string() + common + " --epochs 0").code, 2);
    const test::RunResult unknown =
        RunTrain("--config " + (d / "c.yaml").string() + common + "-x --method gce");
    EXPECT_EQ(unknown.code, 1);
    EXPECT_NE(unknown.output.find("'gce' is not a known method"), std::string::npos)
        << unknown.output;
}

TEST(TrainTool, EveryMethodTrainsAndItsPredictionsAreScored) {
    // Two epochs of each method on the 90 % noisy labels (DPR-Occ's warm-up shortened to one
    // epoch so that its robust stage runs), predictions scored by occnl eval.
    test::TempDir d;
    const fs::path root = test::PackData::Get().Root();
    pack::BuildOptions o;
    o.variants = {"refined", "asym-90"};
    pack::BuildPack(root, d / "pack", test::PackData::Get().MakeRecipe(), io::DefaultClassTable(),
                    o);
    for (const std::string method : {"base", "agce", "anl", "jal", "vbl", "sntd", "dpr-occ"}) {
        const fs::path run = d / ("run-" + method);
        test::WriteText(
            d / "m.yaml",
            "name: m\n"
            "data: {train_variant: asym-90, train_sequences: [0], valid_sequences: [8], "
            "downsample: 2,\n"
            "       workers: 1, max_train_frames: 2, max_valid_frames: 1}\n"
            "train: {epochs: 2, batch_size: 2, lr: 0.003}\n"
            "method: {name: dpr-occ, warmup_epochs: 1}\n");
        const std::string args = "--config " + (d / "m.yaml").string() + " --pack " +
                                 (d / "pack").string() + " --input " + root.string() + " --out " +
                                 run.string() + " --predict" +
                                 (method == "dpr-occ" ? "" : " --method " + method);
        const test::RunResult r = RunTrain(args);
        ASSERT_EQ(r.code, 0) << method << "\n" << r.output;
        EXPECT_NE(r.output.find("method " + method), std::string::npos) << r.output;
        const std::string config = io::ReadText(run / "config.yaml");
        EXPECT_NE(config.find("name: " + method), std::string::npos) << config;
        if (method == "dpr-occ") {
            EXPECT_NE(r.output.find("pll "), std::string::npos) << r.output;
            EXPECT_NE(config.find("warmup_epochs: 1"), std::string::npos) << config;
        }
        const test::RunResult eval = test::RunTool(
            "eval --dataset " + root.string() + " --predictions " + (run / "predictions").string() +
            " --labels " + (d / "pack").string() + " --allow-partial");
        EXPECT_EQ(eval.code, 0) << method << "\n" << eval.output;
        EXPECT_NE(eval.output.find("frames scored  1 of 5"), std::string::npos) << eval.output;
    }
}

}  // namespace
}  // namespace occ::train
