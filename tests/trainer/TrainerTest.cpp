// The training loop on a small synthetic pack: exact resume, and a tiny overfit run whose loss
// falls and whose mIoU rises past a stated threshold.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <tuple>

#include "Config.hpp"
#include "Data.hpp"
#include "Downsample.hpp"
#include "Model.hpp"
#include "ProtoOccFixture.hpp"
#include "TorchOracle.hpp"
#include "Trainer.hpp"
#include "TrainerPack.hpp"
#include "eval/PythonOracle.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/pack/Builder.hpp"
#include "pack/PackFixture.hpp"
#include "protoocc/ProtoOccModel.hpp"

namespace occ::train {
namespace {

namespace fs = std::filesystem;

const fs::path& TestPack() { return test::Asym50TestPack(); }

TrainConfig SmallConfig() {
    TrainConfig c = ParseTrainConfig(
        "name: test\n"
        "data: {train_variant: asym-50, train_sequences: [0], valid_variant: refined, "
        "valid_sequences: [8],\n"
        "       downsample: 2, workers: 0, max_valid_frames: 2}\n"
        "train: {epochs: 2, batch_size: 2, lr: 0.003, grad_clip: 5.0, ema_momentum: 0.9, seed: 3, "
        "threads: 1}\n",
        "test config");
    return c;
}

RunPaths Paths(const fs::path& out) { return {TestPack(), test::PackData::Get().Root(), out}; }

// LMSCNet's parameters for the test grid coarsened 2x (height 8).
std::int64_t CountParametersOf(const TrainConfig& c) {
    return CountParameters(
        *MakeLmscnet(test::PackTestGrid().dims[2] / c.downsample, 20, c.multi_scale));
}

TEST(Trainer, ResumeGivesTheSameNextStepLoss) {
    test::TempDir d;
    RunOptions quiet;
    quiet.quiet = true;
    const RunResult straight = RunTraining(SmallConfig(), Paths(d / "a"), quiet);
    ASSERT_EQ(straight.epochs.size(), 2u);
    RunOptions first = quiet;
    first.stop_after = 1;
    const RunResult one = RunTraining(SmallConfig(), Paths(d / "b"), first);
    ASSERT_EQ(one.epochs.size(), 1u);
    EXPECT_EQ(one.epochs[0].first_loss, straight.epochs[0].first_loss);
    RunOptions resume = quiet;
    resume.resume = true;
    const RunResult resumed = RunTraining(SmallConfig(), Paths(d / "b"), resume);
    ASSERT_EQ(resumed.epochs.size(), 2u);
    EXPECT_EQ(resumed.epochs[1].first_loss, straight.epochs[1].first_loss);
    EXPECT_EQ(resumed.epochs[1].loss, straight.epochs[1].loss);
    EXPECT_TRUE(fs::exists(d / "b/checkpoints/epoch-2.pt"));
    EXPECT_NE(io::ReadText(d / "b/log.json").find("\"valid_ema\""), std::string::npos);
    // A run directory is not silently reused, and a resume needs the same configuration.
    EXPECT_NE(test::ErrorOf([&] {
                  RunTraining(SmallConfig(), Paths(d / "a"), quiet);
              }).find("holds a run already"),
              std::string::npos);
    TrainConfig other = SmallConfig();
    other.lr = 0.1;
    EXPECT_NE(test::ErrorOf([&] {
                  RunTraining(other, Paths(d / "a"), resume);
              }).find("another configuration"),
              std::string::npos);
}

TEST(Trainer, OverfitsOneFrame) {
    test::TempDir d;
    TrainConfig c = ParseTrainConfig(
        "name: overfit\n"
        "data: {train_variant: refined, train_sequences: [0], valid_variant: refined, "
        "valid_sequences: [0],\n"
        "       downsample: 2, workers: 0, flip: false, max_train_frames: 1, max_valid_frames: 1}\n"
        "train: {epochs: 40, batch_size: 1, lr: 0.01, lr_steps: [], grad_clip: 5.0, ema_momentum: "
        "0.9, seed: 1,\n"
        "        validate_every: 1, threads: 2}\n"
        "loss: {class_weights: none}\n",
        "overfit config");
    RunOptions o;
    o.quiet = true;
    o.predict = true;
    const RunResult r = RunTraining(c, Paths(d / "run"), o);
    ASSERT_EQ(r.epochs.size(), 40u);
    EXPECT_LT(r.epochs.back().loss, 0.25 * r.epochs.front().loss);
    // Stated thresholds, for one synthetic frame on a 64 x 64 x 8 grid whose few present classes
    // bound the 19-class mIoU: completion IoU past 55 %, mIoU past 3 % and 10x its first-epoch
    // value.
    EXPECT_GT(r.epochs.back().iou, 0.55);
    EXPECT_GT(r.epochs.back().miou, 0.03);
    EXPECT_GT(r.epochs.back().miou, 10 * r.epochs.front().miou);
    // Predictions at the pack's grid, in raw ids.
    EXPECT_TRUE(fs::exists(d / "run/predictions/sequences/00/predictions/000000.label"));
    EXPECT_EQ(fs::file_size(d / "run/predictions/sequences/00/predictions/000000.label"),
              2u * static_cast<std::uint64_t>(test::PackTestGrid().NumVoxels()));
}

// Issue #28: the EMA teacher must be a working model by the end of a warm-up. Before #28 the
// teacher averaged BatchNorm's statistics with the weights (d^t of the initial running_var of 1
// while the student's variances became far smaller) and scored near 0 % IoU on the demo's run
// while the student scored 76-84 %. Here the same kind of schedule on the test pack: lr 1e-3,
// d = 0.97, 24 epochs (72 steps) on asym-50, scored on two valid frames, with the teacher as the
// shipped configurations have it now (statistics copied, Mean Teacher's ramp) and as before
// (averaged, no ramp). Measured when written: teacher / student IoU 59.2 / 54.7 % now, 0.0 / 54.7 %
// before.
TEST(Trainer, TheEmaTeacherScoresLikeTheStudentAfterAShortWarmUp) {
    test::TempDir d;
    TrainConfig c = SmallConfig();
    c.epochs = 24;
    c.lr = 0.001;
    c.lr_steps = {};
    c.sem_scal = c.geo_scal = true;
    c.ema_momentum = 0.97;
    c.validate_every = 24;
    RunOptions o;
    o.quiet = true;
    std::map<std::string, EpochRecord> last;
    for (const auto& [name, buffers, ramp] :
         std::vector<std::tuple<std::string, std::string, bool>>{{"now", "copy", true},
                                                                 {"before", "average", false}}) {
        c.ema_buffers = buffers;
        c.ema_ramp = ramp;
        const RunResult r = RunTraining(c, Paths(d / name), o);
        ASSERT_EQ(r.epochs.size(), 24u);
        ASSERT_TRUE(r.epochs.back().validated);
        last[name] = r.epochs.back();
    }
    const EpochRecord& now = last.at("now");
    // The student has learnt the geometry (a stated floor for 72 steps on this pack) ...
    EXPECT_GT(now.iou, 0.4);
    // ... and the teacher is within a few points of it, ...
    EXPECT_NEAR(now.ema_iou, now.iou, 0.06);
    // ... while the teacher as it was predicts next to nothing for the same student.
    const EpochRecord& before = last.at("before");
    EXPECT_EQ(before.iou, now.iou);  // the student does not depend on the teacher (base method)
    EXPECT_LT(before.ema_iou, 0.1);
}

TEST(Trainer, MultiScaleHeadsTrainOnDownscaledTargets) {
    test::TempDir d;
    TrainConfig c = SmallConfig();
    c.multi_scale = true;
    c.epochs = 1;
    c.max_train_frames = 2;
    c.sem_scal = true;
    c.geo_scal = true;
    RunOptions o;
    o.quiet = true;
    const RunResult r = RunTraining(c, Paths(d / "ms"), o);
    ASSERT_EQ(r.epochs.size(), 1u);
    EXPECT_TRUE(std::isfinite(r.epochs[0].loss));
    // Four CE terms (1/1, 1/2, 1/4, 1/8) plus the two scal terms: well above a single CE's start.
    EXPECT_GT(r.epochs[0].first_loss, 4.0);
    EXPECT_EQ(r.parameters, CountParametersOf(c));
}

TEST(FrameSource, InputFromTheScanEqualsTheVoxelizersBin) {
    // A copy of sequence 00 without voxels/: the input occupancy is fused from the current scan.
    test::TempDir d;
    const fs::path src = test::PackData::Get().Root() / "sequences/00";
    const fs::path dst = d / "kitti/sequences/00";
    fs::create_directories(dst);
    for (const char* part : {"velodyne", "labels", "calib.txt", "poses.txt", "times.txt"})
        fs::copy(src / part, dst / part, fs::copy_options::recursive);
    const auto pack = std::make_shared<const pack::Pack>(pack::Pack::Open(TestPack()));
    const FrameSource from_scan(pack, "refined", {"00"}, d / "kitti", 1, 0);
    const FrameSource from_bin(pack, "refined", {"00"}, test::PackData::Get().Root(), 1, 0);
    for (std::size_t i = 0; i < from_scan.Size(); ++i) {
        const FrameRef& f = from_scan.Frame(i);
        const std::vector<std::uint8_t> want = io::ReadVoxelBits(
            src / "voxels" / (io::FrameName(f.frame) + ".bin"), test::PackTestGrid());
        EXPECT_EQ(from_scan.InputOccupancy(f), want) << f.frame;
        EXPECT_EQ(from_bin.InputOccupancy(f), want) << f.frame;
    }
    // Flips mirror the input and the target together.
    auto [input, target] = from_bin.Load(0);
    auto [fx, tx] = from_bin.Load(0, true, false);
    EXPECT_TRUE(torch::equal(fx, input.flip({1})));
    EXPECT_TRUE(torch::equal(tx, target.flip({0})));
}

TEST(Downsample, BothLabelRulesOnHandCases) {
    GridSpec g;
    g.dims = {2, 2, 2};
    const auto lms = [&](const std::vector<std::uint8_t>& l) {
        return DownsampleLabels(l, g, 2, LabelDownscale::kLmscnet)[0];
    };
    const auto mono = [&](const std::vector<std::uint8_t>& l) {
        return DownsampleLabels(l, g, 2, LabelDownscale::kMonoScene)[0];
    };
    std::vector<std::uint8_t> l(8, 0);
    EXPECT_EQ(lms(l), 0);
    EXPECT_EQ(mono(l), 0);
    l[3] = 9;  // one class voxel of 8: 7/8 < 95 % empty -> the class wins under both rules
    EXPECT_EQ(lms(l), 9);
    EXPECT_EQ(mono(l), 9);
    l = {255, 255, 255, 255, 255, 0, 0, 0};  // no class: LMSCNet empty (any empty), MonoScene 255
    EXPECT_EQ(lms(l), 0);
    EXPECT_EQ(mono(l), 255);
    l = {255, 255, 255, 255, 0, 0, 0, 0};  // 4 empty + 4 ignored: MonoScene's tie goes to 255
    EXPECT_EQ(lms(l), 0);
    EXPECT_EQ(mono(l), 255);
    l = {0, 0, 0, 0, 0, 0, 0, 0};
    l[0] = 255;  // more empty than ignored
    EXPECT_EQ(mono(l), 0);
    l = std::vector<std::uint8_t>(8, 255);
    EXPECT_EQ(lms(l), 255);
    l = {1, 1, 4, 4, 4, 0, 0, 255};  // most frequent class
    EXPECT_EQ(lms(l), 4);
    EXPECT_EQ(mono(l), 4);
    l = {1, 1, 4, 4, 0, 0, 0, 255};  // tie -> lowest id
    EXPECT_EQ(lms(l), 1);
    EXPECT_EQ(mono(l), 1);
    EXPECT_EQ(DownsampleOccupancy({0, 0, 0, 0, 0, 0, 1, 0}, g, 2), std::vector<std::uint8_t>{1});
    EXPECT_EQ(Upsample({7}, g, 2), std::vector<std::uint8_t>(8, 7));
    GridSpec bad;
    bad.dims = {3, 2, 2};
    EXPECT_NE(test::ErrorOf([&] { Coarsen(bad, 2); }).find("does not divide"), std::string::npos);
}

TEST(Downsample, BothRulesAgreeWithTranscriptionsOfTheOriginals) {
    // A random 64 x 64 x 16 grid (95 % empty, 3 % ignored, classes in clumps) at x2 and x4,
    // against numpy transcriptions of LMSCNet's majority_pooling and MonoScene's
    // _downsample_label (tests/trainer/label_downscale.py).
    ASSERT_TRUE(test::HavePythonOracle()) << "needs /usr/bin/python3 with numpy";
    GridSpec g;
    g.dims = {64, 64, 16};
    std::vector<std::uint8_t> labels(static_cast<std::size_t>(g.NumVoxels()));
    std::uint64_t state = 12345;
    const auto next = [&] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return static_cast<std::uint32_t>(state >> 33);
    };
    for (int i = 0; i < 64; ++i)
        for (int j = 0; j < 64; ++j)
            for (int k = 0; k < 16; ++k) {
                const std::uint32_t r = next() % 1000;
                const std::uint8_t clump = static_cast<std::uint8_t>(1 + ((i / 8 + j / 8) % 19));
                labels[static_cast<std::size_t>(g.Linear(i, j, k))] =
                    r < 950   ? 0
                    : r < 980 ? 255
                    : r < 995 ? clump
                              : static_cast<std::uint8_t>(1 + next() % 19);
            }
    test::TempDir d;
    test::WriteRaw(d / "grid.bin", labels);
    for (const int factor : {2, 4}) {
        ASSERT_EQ(
            test::RunPython(std::string(OCCNL_TESTS_DIR) + "/trainer/label_downscale.py " +
                            (d / "grid.bin").string() + " 64 64 16 " + std::to_string(factor) +
                            " " + (d / "l.bin").string() + " " + (d / "m.bin").string()),
            0);
        const std::vector<std::uint8_t> lms =
            DownsampleLabels(labels, g, factor, LabelDownscale::kLmscnet);
        const std::vector<std::uint8_t> mono =
            DownsampleLabels(labels, g, factor, LabelDownscale::kMonoScene);
        EXPECT_EQ(lms, test::ReadRaw(d / "l.bin")) << factor;
        EXPECT_EQ(mono, test::ReadRaw(d / "m.bin")) << factor;
        // The rules differ on this sparse grid: at x4 LMSCNet keeps far more occupied blocks (a
        // single class voxel suffices where MonoScene needs more than 3 of 64).
        const auto occupied = [](const std::vector<std::uint8_t>& v) {
            return std::count_if(v.begin(), v.end(),
                                 [](std::uint8_t l) { return l > 0 && l < 255; });
        };
        if (factor == 4) {
            EXPECT_GT(occupied(lms), 2 * occupied(mono));
        }
    }
}

// A configuration of `method` whose robust parts act from epoch 2 on (SNTD needs a previous
// epoch, DPR-Occ a warm-up of 1).
TrainConfig MethodConfigOf(const std::string& method) {
    std::string text =
        "name: m\n"
        "data: {train_variant: asym-50, train_sequences: [0], valid_sequences: [8], downsample: "
        "2,\n"
        "       workers: 0, max_train_frames: 2, max_valid_frames: 1}\n"
        "train: {epochs: 3, batch_size: 1, lr: 0.003, grad_clip: 5.0, ema_momentum: 0.9, seed: 3, "
        "threads: 1}\n"
        "loss: {sem_scal: true, geo_scal: true}\n"
        "method: {name: " +
        method;
    if (method == "dpr-occ") text += ", warmup_epochs: 1";
    return ParseTrainConfig(text + "}\n", "method config");
}

TEST(Trainer, EveryMethodResumesToTheSameNextStepLoss) {
    for (const std::string& method : MethodNames()) {
        test::TempDir d;
        RunOptions quiet;
        quiet.quiet = true;
        const RunResult straight = RunTraining(MethodConfigOf(method), Paths(d / "a"), quiet);
        ASSERT_EQ(straight.epochs.size(), 3u) << method;
        RunOptions first = quiet;
        first.stop_after = 2;
        RunTraining(MethodConfigOf(method), Paths(d / "b"), first);
        RunOptions resume = quiet;
        resume.resume = true;
        const RunResult resumed = RunTraining(MethodConfigOf(method), Paths(d / "b"), resume);
        ASSERT_EQ(resumed.epochs.size(), 3u) << method;
        EXPECT_EQ(resumed.epochs[2].first_loss, straight.epochs[2].first_loss) << method;
        EXPECT_EQ(resumed.epochs[2].loss, straight.epochs[2].loss) << method;
        EXPECT_EQ(resumed.epochs[2].terms, straight.epochs[2].terms) << method;
        const std::string log = io::ReadText(d / "b/log.json");
        EXPECT_NE(log.find("\"method\": \"" + method + "\""), std::string::npos) << method;
        if (method == "dpr-occ") {
            EXPECT_EQ(straight.epochs[0].terms.count("pll"), 0u);  // warm-up
            EXPECT_EQ(straight.epochs[2].terms.count("pll"), 1u);
            EXPECT_EQ(straight.epochs[2].terms.at("k"), 7.0);  // K_e = 9 - 2 (3 - 1 - 1)
        }
        if (method == "sntd") {
            EXPECT_EQ(straight.epochs[0].terms.count("ntd"), 0u);  // no previous epoch yet
            EXPECT_EQ(straight.epochs[1].terms.count("ntd"), 1u);
        }
    }
}

TEST(ProtoOccTrainer, ResumeGivesTheSameNextStepLossWithDprOcc) {
    // Three epochs straight against two, then a resume: the third epoch's losses and terms are
    // the same bits (the random draws of the query losses and noisy groups come from the saved
    // generator; the decoder's bank and first-seen flags are in the model's state).
    const TrainConfig c = ParseTrainConfig(
        test::TinyProtoOccYaml("asym-50", "method: {name: dpr-occ, warmup_epochs: 1}\n") +
            "# 3 epochs\n",
        "protoocc test");
    TrainConfig three = c;
    three.epochs = 3;
    test::TempDir d;
    RunOptions quiet;
    quiet.quiet = true;
    const RunResult straight = RunTraining(three, Paths(d / "a"), quiet);
    ASSERT_EQ(straight.epochs.size(), 3u);
    RunOptions first = quiet;
    first.stop_after = 2;
    RunTraining(three, Paths(d / "b"), first);
    RunOptions resume = quiet;
    resume.resume = true;
    const RunResult resumed = RunTraining(three, Paths(d / "b"), resume);
    ASSERT_EQ(resumed.epochs.size(), 3u);
    EXPECT_EQ(resumed.epochs[2].first_loss, straight.epochs[2].first_loss);
    EXPECT_EQ(resumed.epochs[2].loss, straight.epochs[2].loss);
    EXPECT_EQ(resumed.epochs[2].terms, straight.epochs[2].terms);
    EXPECT_EQ(straight.epochs[2].terms.count("pll"), 1u);
    EXPECT_TRUE(straight.epochs[2].validated);
}

TEST(ProtoOccTrainer, ImageWeightsAndAStartingCheckpointAreLoadedCheckedAndLogged) {
    OCCNL_NEEDS(test::HaveTorchvision(), "python3-torchvision is needed (scripts/setup.sh)");
    test::TempDir d;
    ASSERT_EQ(test::RunPython(std::string(OCCNL_SOURCE_DIR_FOR_TESTS) +
                              "/scripts/export_resnet50.py --random --depth resnet18 --out " +
                              (d / "r18.pt").string()),
              0);
    // torchvision's widths: the stem's 64 channels.
    std::string yaml = test::TinyProtoOccYaml("asym-50", "");
    yaml.replace(yaml.find("image_width: 8"), 14, "image_width: 64");
    TrainConfig c = ParseTrainConfig(yaml, "protoocc test");
    c.epochs = 1;
    c.protoocc.image_weights = (d / "r18.pt").string();
    RunOptions quiet;
    quiet.quiet = true;
    RunTraining(c, Paths(d / "a"), quiet);
    const std::vector<std::uint8_t> file = io::ReadBytes(d / "r18.pt");
    const std::string sha = Sha256::Hex(file.data(), file.size());
    const nlohmann::json log = nlohmann::json::parse(io::ReadText(d / "a/log.json"));
    EXPECT_EQ(log.at("image_weights").at("sha256").get<std::string>(), sha);
    // Loaded into the backbone, by name.
    ProtoOccModelOptions o;
    o.config = c.protoocc;
    o.camera = c.camera;
    o.grid = Coarsen(test::PackTestGrid(), 2);
    const std::shared_ptr<SscBackbone> model = MakeProtoOcc(o);
    EXPECT_EQ(LoadImageWeights(*model, d / "r18.pt"), sha);
    const auto dict = test::LoadDict(d / "r18.pt");
    EXPECT_TRUE(torch::equal(model->named_parameters()["img_backbone.layer1.0.conv1.weight"],
                             dict.at("layer1.0.conv1.weight").to(torch::kFloat)));
    // Another width does not fit: the names and shapes are checked.
    TrainConfig narrow = ParseTrainConfig(test::TinyProtoOccYaml("asym-50", ""), "protoocc test");
    narrow.protoocc.image_weights = (d / "r18.pt").string();
    EXPECT_NE(test::ErrorOf([&] { RunTraining(narrow, Paths(d / "n"), quiet); }).find("r18.pt"),
              std::string::npos);
    // A run that starts from a checkpoint logs it; one of another model is refused, named.
    TrainConfig next = c;
    next.protoocc.image_weights.clear();
    next.protoocc.init_from = (d / "a/checkpoints/last.pt").string();
    RunTraining(next, Paths(d / "b"), quiet);
    const nlohmann::json log_b = nlohmann::json::parse(io::ReadText(d / "b/log.json"));
    const std::vector<std::uint8_t> ckpt = io::ReadBytes(d / "a/checkpoints/last.pt");
    EXPECT_EQ(log_b.at("init_from").at("sha256").get<std::string>(),
              Sha256::Hex(ckpt.data(), ckpt.size()));
    RunTraining(SmallConfig(), Paths(d / "lidar"), quiet);
    TrainConfig wrong = next;
    wrong.protoocc.init_from = (d / "lidar/checkpoints/last.pt").string();
    const std::string e = test::ErrorOf([&] { RunTraining(wrong, Paths(d / "w"), quiet); });
    EXPECT_NE(e.find("not a checkpoint of this model"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

TEST(ProtoOccTrainer, Bf16AutocastTrainsOnTheCpuAndFp16NeedsCuda) {
    TrainConfig c = ParseTrainConfig(test::TinyProtoOccYaml("asym-50", ""), "protoocc test");
    c.epochs = 1;
    test::TempDir d;
    RunOptions quiet;
    quiet.quiet = true;
    const RunResult fp32 = RunTraining(c, Paths(d / "fp32"), quiet);
    TrainConfig bf16 = c;
    bf16.amp = "bf16";
    const RunResult mixed = RunTraining(bf16, Paths(d / "bf16"), quiet);
    const double a = fp32.epochs[0].first_loss, b = mixed.epochs[0].first_loss;
    EXPECT_TRUE(std::isfinite(b));
    EXPECT_NE(a, b) << "autocast changed nothing";
    EXPECT_NEAR(b, a, 0.02 * a) << "bf16 rounding, not another loss";
    const nlohmann::json log = nlohmann::json::parse(io::ReadText(d / "bf16/log.json"));
    EXPECT_EQ(log.at("amp").at("mode").get<std::string>(), "bf16");
    EXPECT_NE(io::ReadText(d / "bf16/config.yaml").find("amp: bf16"), std::string::npos);
    EXPECT_EQ(io::ReadText(d / "fp32/config.yaml").find(" amp:"), std::string::npos);
    TrainConfig fp16 = c;
    fp16.amp = "fp16";
    EXPECT_NE(test::ErrorOf([&] {
                  RunTraining(fp16, Paths(d / "fp16"), quiet);
              }).find("train.amp fp16 needs --device cuda"),
              std::string::npos);
}

TEST(ProtoOccTrainer, ItsKeysRoundTripAndWrongCombinationsAreNamed) {
    const std::string text =
        test::TinyProtoOccYaml("asym-50", "") + "# every protoocc key away from its default\n";
    TrainConfig c = ParseTrainConfig(text, "p.yaml");
    c.protoocc.noisy_groups = 3;
    c.protoocc.lovasz_weight = 4;
    c.protoocc.query_class_weight = 1.5;
    c.protoocc.mask_weight = 2.5;
    c.protoocc.dice_weight = 3.5;
    c.protoocc.depth_weight = 0.5;
    c.protoocc.image_weights = "w.pt";
    c.protoocc.init_from = "run/checkpoints/last.pt";
    c.amp = "bf16";
    const TrainConfig back = ParseTrainConfig(c.ToYaml(), "back");
    EXPECT_EQ(back.ToYaml(), c.ToYaml());
    const ProtoOccConfig& p = back.protoocc;
    const ProtoOccConfig defaults;
    EXPECT_EQ(p.image_backbone, "resnet18");
    EXPECT_NE(p.image_backbone, defaults.image_backbone);
    for (const auto& [got, def] :
         std::vector<std::pair<int, int>>{{p.image_width, defaults.image_width},
                                          {p.neck_channels, defaults.neck_channels},
                                          {p.context, defaults.context},
                                          {p.voxel_channels, defaults.voxel_channels},
                                          {p.proto_dims, defaults.proto_dims},
                                          {p.convnext_blocks, defaults.convnext_blocks},
                                          {p.noisy_groups, defaults.noisy_groups},
                                          {p.query_points, defaults.query_points}})
        EXPECT_NE(got, def);
    EXPECT_EQ(p.noisy_groups, 3);
    EXPECT_DOUBLE_EQ(p.lovasz_weight, 4);
    EXPECT_DOUBLE_EQ(p.query_class_weight, 1.5);
    EXPECT_DOUBLE_EQ(p.mask_weight, 2.5);
    EXPECT_DOUBLE_EQ(p.dice_weight, 3.5);
    EXPECT_DOUBLE_EQ(p.depth_weight, 0.5);
    EXPECT_EQ(p.image_weights, "w.pt");
    EXPECT_EQ(p.init_from, "run/checkpoints/last.pt");
    EXPECT_EQ(back.amp, "bf16");
    // LiDAR configurations keep their text: no protoocc section, no amp.
    EXPECT_EQ(SmallConfig().ToYaml().find("protoocc"), std::string::npos);
    EXPECT_EQ(SmallConfig().ToYaml().find(" amp:"), std::string::npos);
    const auto error = [&](const std::string& from, const std::string& to) {
        std::string t = text;
        t.replace(t.find(from), from.size(), to);
        return test::ErrorOf([&] { ParseTrainConfig(t, "p.yaml"); });
    };
    EXPECT_NE(error("enabled: true", "enabled: false").find("set camera.enabled: true"),
              std::string::npos);
    EXPECT_NE(error("batch_size: 2", "batch_size: 1").find("at least 2 for protoocc"),
              std::string::npos);
    EXPECT_NE(error("name: protoocc", "name: lmscnet").find("model.name lmscnet reads LiDAR"),
              std::string::npos);
    EXPECT_NE(
        error("image_backbone: resnet18", "image_backbone: effnet").find("resnet18, resnet34"),
        std::string::npos);
    EXPECT_NE(error("voxel_channels: 16", "voxel_channels: 12").find("multiple of 8"),
              std::string::npos);
    EXPECT_NE(error("name: protoocc", "name: protoocc, heads: multi").find("LMSCNet's"),
              std::string::npos);
}

TEST(Trainer, ARunExtendsWithMoreEpochsButNotAnotherConfiguration) {
    test::TempDir d;
    RunOptions quiet;
    quiet.quiet = true;
    TrainConfig c = MethodConfigOf("base");
    c.epochs = 1;
    RunTraining(c, Paths(d / "run"), quiet);
    RunOptions resume = quiet;
    resume.resume = true;
    c.epochs = 2;
    const RunResult longer = RunTraining(c, Paths(d / "run"), resume);
    ASSERT_EQ(longer.epochs.size(), 2u);
    EXPECT_NE(io::ReadText(d / "run/config.yaml").find("epochs: 2"), std::string::npos);
    c.epochs = 3;
    c.lr = 0.01;
    c.method = MethodConfigOf("agce").method;
    EXPECT_NE(test::ErrorOf([&] { RunTraining(c, Paths(d / "run"), resume); })
                  .find("differs in method.a, method.alpha, method.beta, method.name, method.q, "
                        "train.epochs, "
                        "train.lr"),
              std::string::npos);
}

// Every key of a configuration with a value that is not its default: parsed, each field holds the
// value given (a key the table forgot would keep its default), and the recorded form (ToYaml)
// parses back to the same text and fields.
TEST(TrainConfig, EveryFieldRoundTripsWithANonDefaultValue) {
    const std::string text =
        "name: every-field\n"
        "model: {name: lmscnet, heads: multi, head_width: 32}\n"
        "data: {train_variant: asym-50, train_sequences: [0, 1, 10], valid_variant: trail-mild,\n"
        "       valid_sequences: [8, 9], downsample: 4, label_downscale: monoscene, flip: false,\n"
        "       workers: 3, max_train_frames: 7, max_valid_frames: 5}\n"
        "train: {epochs: 7, batch_size: 3, lr: 0.0025, weight_decay: 0.01, lr_steps: [4, 6],\n"
        "        lr_gamma: 0.5, grad_clip: 2.5, ema_momentum: 0.99, ema_ramp: true,\n"
        "        ema_horizon_epochs: 3.5, ema_buffers: average, seed: 77,\n"
        "        validate_every: 2, threads: 2}\n"
        "loss: {class_weights: none, sem_scal: true, geo_scal: true, ce_weight: 10}\n"
        "method: {name: agce, a: 0.7}\n";
    const TrainConfig d;  // the defaults, each of which the text changes
    const TrainConfig c = ParseTrainConfig(text, "every.yaml");
    const TrainConfig back = ParseTrainConfig(c.ToYaml(), "back");
    EXPECT_EQ(back.ToYaml(), c.ToYaml());
    for (const TrainConfig* x : {&c, &back}) {
        EXPECT_EQ(x->name, "every-field");
        EXPECT_TRUE(x->multi_scale);
        EXPECT_EQ(x->head_width, 32);
        EXPECT_EQ(x->train_variant, "asym-50");
        EXPECT_EQ(x->train_sequences, (std::vector<std::string>{"00", "01", "10"}));
        EXPECT_EQ(x->valid_variant, "trail-mild");
        EXPECT_EQ(x->valid_sequences, (std::vector<std::string>{"08", "09"}));
        EXPECT_EQ(x->downsample, 4);
        EXPECT_EQ(x->label_downscale, "monoscene");
        EXPECT_FALSE(x->flip);
        EXPECT_EQ(x->workers, 3);
        EXPECT_EQ(x->max_train_frames, 7);
        EXPECT_EQ(x->max_valid_frames, 5);
        EXPECT_EQ(x->epochs, 7);
        EXPECT_EQ(x->batch_size, 3);
        EXPECT_DOUBLE_EQ(x->lr, 0.0025);
        EXPECT_DOUBLE_EQ(x->weight_decay, 0.01);
        EXPECT_EQ(x->lr_steps, (std::vector<int>{4, 6}));
        EXPECT_DOUBLE_EQ(x->lr_gamma, 0.5);
        EXPECT_DOUBLE_EQ(x->grad_clip, 2.5);
        EXPECT_DOUBLE_EQ(x->ema_momentum, 0.99);
        EXPECT_TRUE(x->ema_ramp);
        EXPECT_DOUBLE_EQ(x->ema_horizon_epochs, 3.5);
        EXPECT_EQ(x->ema_buffers, "average");
        EXPECT_DOUBLE_EQ(x->ce_weight, 10.0);
        EXPECT_EQ(x->seed, 77u);
        EXPECT_EQ(x->validate_every, 2);
        EXPECT_EQ(x->threads, 2);
        EXPECT_EQ(x->class_weights, "none");
        EXPECT_TRUE(x->sem_scal);
        EXPECT_TRUE(x->geo_scal);
        EXPECT_EQ(x->method.name, "agce");
        EXPECT_EQ(x->method.params.Scalars().at("a"), "0.7");
    }
    // The defaults differ from every value above, so each check can fail.
    EXPECT_FALSE(d.multi_scale || d.ema_ramp || d.sem_scal || d.geo_scal || !d.flip);
    EXPECT_NE(d.head_width, 32);
    EXPECT_NE(d.train_variant, "asym-50");
    EXPECT_NE(d.valid_variant, "trail-mild");
    EXPECT_NE(d.downsample, 4);
    EXPECT_NE(d.label_downscale, "monoscene");
    EXPECT_NE(d.workers, 3);
    EXPECT_NE(d.epochs, 7);
    EXPECT_NE(d.batch_size, 3);
    EXPECT_NE(d.lr_steps, (std::vector<int>{4, 6}));
    EXPECT_NE(d.ema_momentum, 0.99);
    EXPECT_NE(d.ema_horizon_epochs, 3.5);
    EXPECT_NE(d.ema_buffers, "average");
    EXPECT_NE(d.ce_weight, 10.0);
    EXPECT_NE(d.seed, 77u);
    EXPECT_NE(d.validate_every, 2);
    EXPECT_NE(d.threads, 2);
    EXPECT_NE(d.class_weights, "none");
}

TEST(TrainConfig, ScheduleAndErrors) {
    const TrainConfig paper = LoadTrainConfig(std::string(OCCNL_SOURCE_DIR_FOR_TESTS) +
                                              "/trainer/configs/paper-reference.yaml");
    EXPECT_EQ(paper.epochs, 20);
    EXPECT_EQ(paper.batch_size, 16);
    EXPECT_DOUBLE_EQ(paper.LearningRate(1), 4e-4);
    EXPECT_DOUBLE_EQ(paper.LearningRate(17), 4e-4);
    EXPECT_NEAR(paper.LearningRate(18), 4e-5, 1e-18);
    EXPECT_DOUBLE_EQ(paper.ema_momentum, 0.999);
    EXPECT_DOUBLE_EQ(paper.ce_weight, 10.0);  // ProtoOcc's voxel CE weight
    EXPECT_EQ(paper.ema_buffers, "copy");
    // Mean Teacher's ramp 1 - 1 / (t + 1) until it reaches d (the paper reference ramps), or the
    // protocol's constant d.
    EXPECT_TRUE(paper.ema_ramp);
    EXPECT_DOUBLE_EQ(paper.EmaMomentum(1), 0.5);
    EXPECT_DOUBLE_EQ(paper.EmaMomentum(9), 0.9);
    EXPECT_DOUBLE_EQ(paper.EmaMomentum(5000), 0.999);
    TrainConfig flat = paper;
    flat.ema_ramp = false;
    EXPECT_DOUBLE_EQ(flat.EmaMomentum(1), 0.999);
    // A horizon in epochs: d = 1 - 1 / (horizon x steps an epoch), whatever ema_momentum says.
    flat.ema_horizon_epochs = 8.0;
    EXPECT_DOUBLE_EQ(flat.EmaMomentum(1, 5), 1.0 - 1.0 / 40.0);
    EXPECT_DOUBLE_EQ(flat.EmaMomentum(1, 240), 1.0 - 1.0 / 1920.0);
    // The recorded form parses back to the same configuration.
    EXPECT_EQ(ParseTrainConfig(paper.ToYaml(), "x").ToYaml(), paper.ToYaml());
    LoadTrainConfig(std::string(OCCNL_SOURCE_DIR_FOR_TESTS) + "/trainer/configs/tiny-cpu.yaml");
    EXPECT_NE(test::ErrorOf([] {
                  ParseTrainConfig("train: {epoch: 3}\ndata: {train_sequences: [0]}\n", "c.yaml");
              }).find("c.yaml: train: unknown key 'epoch'"),
              std::string::npos);
    EXPECT_NE(test::ErrorOf([] {
                  ParseTrainConfig("data: {train_sequences: [0]}\nmodel: {name: unet}\n", "c.yaml");
              }).find("not a known backbone"),
              std::string::npos);
    EXPECT_NE(test::ErrorOf([] {
                  ParseTrainConfig("data: {train_sequences: [0]}\ntrain: {lr: -1}\n", "c.yaml");
              }).find("lr must be positive"),
              std::string::npos);
    // Every setting is range-checked, naming the key.
    for (const auto& [text, key] : std::vector<std::pair<std::string, std::string>>{
             {"train: {lr_gamma: -0.1}", "train.lr_gamma must be positive"},
             {"train: {weight_decay: -0.5}", "train.weight_decay must be >= 0"},
             {"train: {grad_clip: -1}", "train.grad_clip must be >= 0"},
             {"train: {threads: -1}", "train.threads must be >= 0"},
             {"train: {validate_every: -1}", "train.validate_every must be >= 0"},
             {"data: {train_sequences: [0], workers: -2}", "data.workers must be >= 0"},
             {"model: {head_width: 12}", "model.head_width must be 8, 16 or 32"},
             {"data: {train_sequences: [0], label_downscale: mean}", "data.label_downscale"},
             {"method: {name: dpr-occ, evidence: teacher}", "method.evidence: 'teacher'"},
         }) {
        const std::string full = text.rfind("data:", 0) == 0
                                     ? text + "\n"
                                     : "data: {train_sequences: [0]}\n" + text + "\n";
        EXPECT_NE(test::ErrorOf([&] { ParseTrainConfig(full, "c.yaml"); }).find(key),
                  std::string::npos)
            << text;
    }
    // A method with non-default values survives the recorded form.
    const TrainConfig m = ParseTrainConfig(
        "data: {train_sequences: [0], label_downscale: monoscene}\nmodel: {head_width: 16}\n"
        "method: {name: dpr-occ, k_schedule: random, components: [pll, sntd], tau: 2.5}\n",
        "m.yaml");
    const TrainConfig back = ParseTrainConfig(m.ToYaml(), "back");
    EXPECT_EQ(back.ToYaml(), m.ToYaml());
    EXPECT_EQ(back.method.params.Lists().at("components"),
              (std::vector<std::string>{"pll", "sntd"}));
    EXPECT_EQ(back.method.params.Scalars().at("tau"), "2.5");
    EXPECT_EQ(back.head_width, 16);
    EXPECT_EQ(back.label_downscale, "monoscene");
    EXPECT_TRUE(ConfigDifferences(m.ToYaml(), back.ToYaml()).empty());
}

}  // namespace
}  // namespace occ::train
