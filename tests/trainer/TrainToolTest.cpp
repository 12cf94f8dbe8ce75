// `occnl-train` end to end: usage and bad-input exit codes, and a short run whose predictions
// `occnl eval` accepts as a submission.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <tuple>

#include "ProtoOccFixture.hpp"
#include "TestUtil.hpp"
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

// Issue #33, case 7: a truncated plugin library was mapped by dlopen and killed occnl-train with
// SIGBUS (exit 135) when a segment past the file's end was touched.
TEST(TrainTool, ATruncatedPluginLibraryIsAOneLineError) {
    test::TempDir d;
    test::WriteText(d / "big.c",
                    "int table[65536] = {1, 2, 3};\n"
                    "const void* occnl_method_plugin_v1(void) { return &table[1000]; }\n");
    ASSERT_EQ(std::system(
                  ("cc -shared -fPIC -o " + (d / "big.so").string() + " " + (d / "big.c").string())
                      .c_str()),
              0);
    const std::vector<std::uint8_t> whole = test::ReadRaw(d / "big.so");
    ASSERT_GT(whole.size(), 200000u);
    for (const std::size_t keep : {std::size_t{8192}, whole.size() / 2, whole.size() - 1}) {
        test::WriteRaw(d / "cut.so", std::vector<std::uint8_t>(
                                         whole.begin(), whole.begin() + static_cast<long>(keep)));
        const test::RunResult r =
            RunTrain("--plugin " + (d / "cut.so").string() + " --list-methods");
        EXPECT_EQ(r.code, 1) << keep << ": " << r.output;
        EXPECT_NE(
            r.output.find("cut.so: truncated plugin library (" + std::to_string(keep) + " bytes"),
            std::string::npos)
            << r.output;
        EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << "one line: " << r.output;
    }
    // A FIFO in place of the library is refused, not waited on (#33 case 17).
    ASSERT_EQ(::mkfifo((d / "fifo.so").c_str(), 0644), 0);
    const test::RunResult fifo =
        test::RunProgram("timeout 60 " + std::string(OCCNL_TRAIN_PATH),
                         "--plugin " + (d / "fifo.so").string() + " --list-methods");
    EXPECT_EQ(fifo.code, 1) << fifo.output;
    EXPECT_NE(fifo.output.find("fifo.so: not a regular file"), std::string::npos) << fifo.output;
    // The whole library loads (and is refused for what it is: no real plugin information).
    const test::RunResult whole_run =
        RunTrain("--plugin " + (d / "big.so").string() + " --list-methods");
    EXPECT_EQ(whole_run.code, 1);
    EXPECT_EQ(whole_run.output.find("truncated"), std::string::npos) << whole_run.output;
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
    // A repeated key (#33 case 19: train.lr kept its first value).
    test::WriteText(d / "twice.yaml", io::ReadText(d / "c.yaml") + "train: {epochs: 2}\n");
    const test::RunResult twice = RunTrain("--config " + (d / "twice.yaml").string() + common);
    EXPECT_EQ(twice.code, 1) << twice.output;
    EXPECT_NE(twice.output.find("twice.yaml: line 5: key 'train' repeated (first at line 4)"),
              std::string::npos)
        << twice.output;
    const test::RunResult bad = RunTrain("--config " + (d / "nope.yaml").string() + common);
    EXPECT_EQ(bad.code, 1) << bad.output;
    EXPECT_NE(bad.output.find("occnl-train: error: "), std::string::npos) << bad.output;
    EXPECT_EQ(RunTrain("--config " + (d / "c.yaml").string() + common + " --device cuda:7").code,
              1);
    // A device or kernel name that is no choice is a usage error (#33, WEAK: it exited 1).
    EXPECT_EQ(RunTrain("--config " + (d / "c.yaml").string() + common + " --device tpu").code, 2);
    EXPECT_EQ(RunTrain("--config " + (d / "c.yaml").string() + common + " --conv3d fast").code, 2);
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

// The refined and asym-90 variants of the test data.
void BuildNoisyPack(const fs::path& out) {
    pack::BuildOptions o;
    o.variants = {"refined", "asym-90"};
    pack::BuildPack(test::PackData::Get().Root(), out, test::PackData::Get().MakeRecipe(),
                    io::DefaultClassTable(), o);
}

TEST(TrainTool, EveryMethodTrainsAndItsPredictionsAreScored) {
    // Two epochs of each method on the 90 % noisy labels (DPR-Occ's warm-up shortened to one
    // epoch so that its robust stage runs), predictions scored by occnl eval.
    test::TempDir d;
    const fs::path root = test::PackData::Get().Root();
    BuildNoisyPack(d / "pack");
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

TEST(TrainTool, EveryMethodTrainsProtoOccAndItsPredictionsAreScored) {
    // The camera model with every method (DPR-Occ's warm-up one epoch, so that its robust stage
    // runs on the voxel head's features), predictions at the pack grid scored by occnl eval.
    test::TempDir d;
    const fs::path root = test::PackData::Get().Root();
    BuildNoisyPack(d / "pack");
    test::WriteText(d / "p.yaml", test::TinyProtoOccYaml(
                                      "asym-90", "method: {name: dpr-occ, warmup_epochs: 1}\n"));
    for (const std::string method : {"base", "agce", "anl", "jal", "vbl", "sntd", "dpr-occ"}) {
        const fs::path run = d / ("run-" + method);
        const test::RunResult r =
            RunTrain("--config " + (d / "p.yaml").string() + " --pack " + (d / "pack").string() +
                     " --input " + root.string() + " --out " + run.string() + " --predict" +
                     (method == "dpr-occ" ? "" : " --method " + method));
        ASSERT_EQ(r.code, 0) << method << "\n" << r.output;
        EXPECT_NE(r.output.find("model protoocc, method " + method), std::string::npos) << r.output;
        // The backbone's own terms are in every method's L_base.
        for (const char* term : {"query_class", "query_mask", "query_dice", "rpl_class", "lovasz",
                                 "depth", "voxel_ce"})
            EXPECT_NE(r.output.find(std::string(term) + " "), std::string::npos)
                << method << " logs no " << term << "\n"
                << r.output;
        if (method == "dpr-occ") {
            EXPECT_NE(r.output.find("pll "), std::string::npos) << r.output;
        }
        const test::RunResult eval = test::RunTool(
            "eval --dataset " + root.string() + " --predictions " + (run / "predictions").string() +
            " --labels " + (d / "pack").string() + " --allow-partial");
        EXPECT_EQ(eval.code, 0) << method << "\n" << eval.output;
        EXPECT_NE(eval.output.find("frames scored  1 of 5"), std::string::npos) << eval.output;
    }
}

// The epochs of a run's log.json: (epoch, first loss, mean loss) of each.
std::vector<std::tuple<int, double, double>> Epochs(const fs::path& run) {
    const nlohmann::json log = nlohmann::json::parse(io::ReadText(run / "log.json"));
    std::vector<std::tuple<int, double, double>> out;
    for (const nlohmann::json& e : log.at("epochs"))
        out.emplace_back(e.at("epoch").get<int>(), e.at("first_loss").get<double>(),
                         e.at("loss").get<double>());
    return out;
}

// Runs occnl-train under strace, killed (SIGKILL) at its N-th rename.
int KillAtRename(const std::string& args, int n) {
    const std::string calls = "rename,renameat,renameat2";
    const std::string cmd = "strace -f -qq -o /dev/null -e trace=" + calls + " -e inject=" + calls +
                            ":signal=SIGKILL:when=" + std::to_string(n) + " " + OCCNL_TRAIN_PATH +
                            " " + args + " > /dev/null 2>&1";
    return std::system(cmd.c_str());
}

class TrainSafety : public ::testing::Test {
  protected:
    void SetUp() override {
        pack::BuildOptions o;
        o.variants = {"refined"};
        pack::BuildPack(Root(), d_ / "pack", test::PackData::Get().MakeRecipe(),
                        io::DefaultClassTable(), o);
        test::WriteText(d_ / "c.yaml",
                        "name: safety\n"
                        "data: {train_variant: refined, train_sequences: [0], downsample: 2,\n"
                        "       workers: 0, max_train_frames: 2}\n"
                        "train: {epochs: 2, batch_size: 1, lr: 0.003, threads: 1}\n");
    }
    static fs::path Root() { return test::PackData::Get().Root(); }
    std::string Args(const fs::path& run, const fs::path& pack = {},
                     const fs::path& input = {}) const {
        return "--config " + (d_ / "c.yaml").string() + " --pack " +
               (pack.empty() ? d_ / "pack" : pack).string() + " --input " +
               (input.empty() ? Root() : input).string() + " --out " + run.string();
    }
    test::TempDir d_;
};

TEST_F(TrainSafety, AKillAtAnyRenameResumesToTheSameLog) {
    ASSERT_EQ(std::system("strace -V > /dev/null 2>&1"), 0)
        << "strace is needed (scripts/setup.sh)";
    const test::RunResult whole = RunTrain(Args(d_ / "whole"));
    ASSERT_EQ(whole.code, 0) << whole.output;
    const auto want = Epochs(d_ / "whole");
    ASSERT_EQ(want.size(), 2u);
    // config.yaml, then per epoch epoch-N.pt, last.pt, log.json, then the final log.json: 8.
    int killed = 0;
    for (int n = 1; n <= 9; ++n) {
        const fs::path run = d_ / ("run-" + std::to_string(n));
        const bool done = KillAtRename(Args(run), n) == 0;
        killed += done ? 0 : 1;
        if (!done) {
            // Killed between last.pt and log.json (n = 4) the log lists epochs [] while the
            // checkpoint holds epoch 1: the resume rewrites the log from the checkpoint.
            const bool resumable = fs::exists(run / "checkpoints/last.pt");
            const test::RunResult again = RunTrain(Args(run) + (resumable ? " --resume" : ""));
            ASSERT_EQ(again.code, 0) << "rename " << n << "\n" << again.output;
        }
        EXPECT_EQ(Epochs(run), want) << "rename " << n;
    }
    EXPECT_EQ(killed, 8);
}

TEST_F(TrainSafety, ResumeRefusesOtherDataAndDamagedCheckpoints) {
    const fs::path run = d_ / "run";
    ASSERT_EQ(RunTrain(Args(run)).code, 0);
    // Another pack (a build of other variants: another pack id) or another input root.
    pack::BuildOptions o;
    o.variants = {"refined", "asym-50"};
    pack::BuildPack(Root(), d_ / "pack2", test::PackData::Get().MakeRecipe(),
                    io::DefaultClassTable(), o);
    const std::string log = io::ReadText(run / "log.json");
    test::RunResult r = RunTrain(Args(run, d_ / "pack2") + " --resume --epochs 3");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("the run was started on other data: --pack (the run's pack is"),
              std::string::npos)
        << r.output;
    fs::copy(Root(), d_ / "kitti-copy", fs::copy_options::recursive);
    r = RunTrain(Args(run, {}, d_ / "kitti-copy") + " --resume --epochs 3");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("--input (the run's is "), std::string::npos) << r.output;
    EXPECT_EQ(io::ReadText(run / "log.json"), log);  // the provenance is not rewritten
    // One flipped byte in the checkpoint.
    std::vector<std::uint8_t> bytes = test::ReadRaw(run / "checkpoints/last.pt");
    bytes[bytes.size() / 2] ^= 0x10;
    test::WriteRaw(run / "checkpoints/last.pt", bytes);
    r = RunTrain(Args(run) + " --resume --epochs 3");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(
        r.output.find("last.pt: its SHA-256 does not match its header; the checkpoint is damaged"),
        std::string::npos)
        << r.output;
    EXPECT_EQ(io::ReadText(run / "log.json"), log);
    // #33 case 17: a FIFO blocked the resume forever; a link to /dev/zero grew memory without end.
    fs::remove(run / "checkpoints/last.pt");
    ASSERT_EQ(::mkfifo((run / "checkpoints/last.pt").c_str(), 0644), 0);
    const std::string timed = "timeout 60 " + std::string(OCCNL_TRAIN_PATH);
    r = test::RunProgram(timed, Args(run) + " --resume --epochs 3");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("last.pt: not a regular file (a FIFO; refused)"), std::string::npos)
        << r.output;
    fs::remove(run / "checkpoints/last.pt");
    fs::create_symlink("/dev/zero", run / "checkpoints/last.pt");
    r = test::RunProgram("ulimit -v 8000000; " + timed, Args(run) + " --resume --epochs 3");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("last.pt: not a regular file (a device; refused)"), std::string::npos)
        << r.output;
    EXPECT_EQ(io::ReadText(run / "log.json"), log);
}

// #33 case 18: a pack whose manifest counts were edited (pack verify refuses it) was trained on,
// its class weights changed silently. The totals are checked when the pack is opened, and each
// frame's counts when the frame is read.
TEST_F(TrainSafety, APackWhoseManifestWasEditedIsRefused) {
    const auto edited = [&](const std::string& name, bool frame_too) {
        fs::copy(d_ / "pack", d_ / name, fs::copy_options::recursive);
        nlohmann::json m = nlohmann::json::parse(io::ReadText(d_ / name / "manifest.json"));
        nlohmann::json& v = m.at("variants")[0];
        v.at("counts")[1] = v.at("counts")[1].get<long long>() + 5000;
        if (frame_too) {
            nlohmann::json& f = v.at("frames").at("00")[0];
            f.at("counts")[1] = f.at("counts")[1].get<long long>() + 5000;
        }
        test::WriteText(d_ / name / "manifest.json", m.dump(1));
        return d_ / name;
    };
    const test::RunResult totals = RunTrain(Args(d_ / "run1", edited("p1", false)));
    EXPECT_EQ(totals.code, 1) << totals.output;
    EXPECT_NE(totals.output.find("manifest.json: variant refined: totals disagree with its frames "
                                 "(the manifest was changed after the build"),
              std::string::npos)
        << totals.output;
    const test::RunResult frame = RunTrain(Args(d_ / "run2", edited("p2", true)));
    EXPECT_EQ(frame.code, 1) << frame.output;
    EXPECT_NE(frame.output.find(": class counts differ from the manifest"), std::string::npos)
        << frame.output;
    EXPECT_EQ(test::RunTool("pack verify " + (d_ / "p2").string()).code, 1);
}

// #33, WEAK: a frame that failed to load in a loader worker was reported as "Caught exception in
// DataLoader worker thread. Original message: ..."; the file and the problem are the line.
TEST_F(TrainSafety, AFrameThatFailsInALoaderWorkerIsNamedOnOneLine) {
    fs::copy(d_ / "pack", d_ / "damaged", fs::copy_options::recursive);
    const fs::path frame = d_ / "damaged/refined/00/000000.occ";
    std::vector<std::uint8_t> bytes = test::ReadRaw(frame);
    bytes[bytes.size() / 2] ^= 0x01;
    test::WriteRaw(frame, bytes);
    std::string config = io::ReadText(d_ / "c.yaml");
    config.replace(config.find("workers: 0"), 10, "workers: 2");
    test::WriteText(d_ / "c2.yaml", config);
    const test::RunResult r =
        RunTrain("--config " + (d_ / "c2.yaml").string() + " --pack " + (d_ / "damaged").string() +
                 " --input " + Root().string() + " --out " + (d_ / "run").string());
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_EQ(r.output.find("DataLoader"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("Exception raised from"), std::string::npos) << r.output;
    const std::size_t at = r.output.rfind("occnl-train: error: ");
    ASSERT_NE(at, std::string::npos) << r.output;
    const std::string line = r.output.substr(at, r.output.find('\n', at) - at);
    EXPECT_EQ(line.rfind("occnl-train: error: refined/00/000000.occ: ", 0), 0u) << line;
}

TEST_F(TrainSafety, OutputsAreCheckedAndFailuresAreOneLine) {
    // Not into a directory of the user's, nor into the pack or the dataset.
    fs::create_directories(d_ / "mine");
    test::WriteText(d_ / "mine/notes.txt", "mine");
    test::RunResult r = RunTrain(Args(d_ / "mine"));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.output.find("mine: not empty and not an occnl-train run directory"),
              std::string::npos)
        << r.output;
    r = RunTrain(Args(d_ / "pack" / "run"));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.output.find("is inside the input"), std::string::npos) << r.output;
    // A full disk (here: a file size limit, writes beyond it fail with EFBIG) ends in one line.
    const std::string cmd = "bash -c \"trap '' XFSZ; ulimit -f 64; " +
                            std::string(OCCNL_TRAIN_PATH) + " " + Args(d_ / "full") + "\" 2>&1";
    const test::RunResult full = test::RunProgram(cmd, "");
    EXPECT_EQ(full.code, 1) << full.output;
    EXPECT_NE(full.output.find("occnl-train: error: "), std::string::npos) << full.output;
    EXPECT_NE(full.output.find("write failed (disk full?)"), std::string::npos) << full.output;
    EXPECT_EQ(full.output.find("terminate called"), std::string::npos) << full.output;
    EXPECT_EQ(full.output.find("Exception raised from"), std::string::npos) << full.output;
    EXPECT_FALSE(fs::exists(d_ / "full/log.json"));
}

}  // namespace
}  // namespace occ::train
