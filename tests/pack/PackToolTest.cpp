// The pack commands end to end: build, a build killed with SIGKILL and resumed, verify, info,
// diff, export, stats, render, noise; and the Python reader against the C++ reader.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "PackFixture.hpp"
#include "ToolRunner.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/labels/Noise.hpp"
#include "occ/pack/Pack.hpp"

extern char** environ;

namespace occ::pack {
namespace {

namespace fs = std::filesystem;

std::size_t CountFrames(const fs::path& dir) {
    std::size_t n = 0;
    std::error_code ec;
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir, ec)) {
        if (e.path().extension() == ".occ") ++n;
    }
    return n;
}

TEST(PackTool, KilledBuildResumesToTheSameBytes) {
    test::TempDir d;
    const std::string root = test::PackData::Get().Root().string();
    const std::string recipe = test::RecipeFile(d.path());
    const test::RunResult straight =
        test::RunTool("pack build " + root + " " + (d / "a").string() + " --recipe " + recipe);
    ASSERT_EQ(straight.code, 0) << straight.output;
    EXPECT_NE(straight.output.find("complete: pack id occnl-v1-"), std::string::npos)
        << straight.output;

    // Start a one-thread build, SIGKILL it once it has written some frames, then run it again.
    const std::string out = (d / "b").string();
    std::vector<std::string> args = {OCCNL_TOOL_PATH, "pack", "build",     root, out,
                                     "--recipe",      recipe, "--threads", "1"};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    ASSERT_EQ(::posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ), 0);
    const auto start = std::chrono::steady_clock::now();
    while (CountFrames(d / "b") < 3 &&
           std::chrono::steady_clock::now() - start < std::chrono::seconds(60))
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const bool killed = WIFSIGNALED(status);
    EXPECT_FALSE(fs::exists(d / "b/manifest.json") && killed);
    const test::RunResult resumed =
        test::RunTool("pack build " + root + " " + out + " --recipe " + recipe);
    ASSERT_EQ(resumed.code, 0) << resumed.output;
    if (killed) {
        EXPECT_NE(resumed.output.find("reused after verification"), std::string::npos);
    }
    EXPECT_EQ(test::Tree(d / "b"), test::Tree(d / "a"));

    const test::RunResult ok = test::RunTool("pack verify " + out);
    EXPECT_EQ(ok.code, 0) << ok.output;
    EXPECT_NE(ok.output.find(": OK, 50 frame files"), std::string::npos) << ok.output;
    std::vector<std::uint8_t> bytes = test::ReadRaw(d / "b/trail-severe/00/000015.occ");
    bytes[40] ^= 1;
    test::WriteRaw(d / "b/trail-severe/00/000015.occ", bytes);
    const test::RunResult bad = test::RunTool("pack verify " + out);
    EXPECT_EQ(bad.code, 1) << bad.output;
    EXPECT_NE(bad.output.find("occnl: problem: trail-severe/00/000015.occ: SHA-256 differs"),
              std::string::npos)
        << bad.output;
    EXPECT_NE(bad.output.find("occnl: error: "), std::string::npos) << bad.output;
}

// --prepare (the first job of a sharded build, occnl pack plan) checks, hashes the sources into
// OUT's cache and claims OUT, but builds no frame; the build that follows completes the pack.
TEST(PackTool, PrepareHashesTheSourcesAndBuildsNothing) {
    test::TempDir d;
    const std::string root = test::PackData::Get().Root().string();
    const std::string recipe = test::RecipeFile(d.path());
    const std::string out = (d / "p").string();
    const test::RunResult prep = test::RunTool("pack build " + root + " " + out + " --recipe " +
                                               recipe + " --variants refined --prepare");
    ASSERT_EQ(prep.code, 0) << prep.output;
    EXPECT_NE(prep.output.find("ready for its shards"), std::string::npos) << prep.output;
    EXPECT_TRUE(fs::exists(d / "p/build.json"));
    EXPECT_TRUE(fs::exists(d / "p/source-fingerprint.json"));
    EXPECT_FALSE(fs::exists(d / "p/manifest.json"));
    EXPECT_FALSE(fs::exists(d / "p/refined"));
    const test::RunResult build = test::RunTool("pack build " + root + " " + out + " --recipe " +
                                                recipe + " --variants refined");
    ASSERT_EQ(build.code, 0) << build.output;
    EXPECT_NE(build.output.find("complete: pack id"), std::string::npos) << build.output;
    // Another recipe's prepare is refused like its build.
    test::WriteText(d / "other.yaml", io::ReadText(recipe).replace(
                                          io::ReadText(recipe).find("seed:"), 5, "seed: 9 #"));
    EXPECT_EQ(test::RunTool("pack build " + root + " " + out + " --recipe " +
                            (d / "other.yaml").string() + " --variants refined --prepare")
                  .code,
              1);
}

TEST(PackTool, InfoDiffExportStatsRenderAndEval) {
    test::TempDir d;
    const fs::path root = test::PackData::Get().Root();
    const std::string p = (d / "p").string();
    ASSERT_EQ(test::RunTool("pack build " + root.string() + " " + p + " --recipe " +
                            test::RecipeFile(d.path()))
                  .code,
              0);
    const test::RunResult info = test::RunTool("pack info " + p);
    EXPECT_EQ(info.code, 0) << info.output;
    EXPECT_NE(info.output.find("asym-70"), std::string::npos) << info.output;
    EXPECT_NE(info.output.find("realised"), std::string::npos) << info.output;
    const test::RunResult diff = test::RunTool("pack diff " + p + "/refined " + p + ":asym-20");
    EXPECT_EQ(diff.code, 0) << diff.output;
    EXPECT_NE(diff.output.find("changed voxels"), std::string::npos) << diff.output;
    const test::RunResult exp =
        test::RunTool("pack export " + p + " " + (d / "x").string() + " --variant trail-moderate");
    EXPECT_EQ(exp.code, 0) << exp.output;
    EXPECT_TRUE(fs::exists(d / "x/sequences/00/voxels/000020.invalid"));
    const test::RunResult stats =
        test::RunTool("pack stats " + p + " --plot " + (d / "fig.png").string());
    EXPECT_EQ(stats.code, 0) << stats.output;
    const std::vector<std::uint8_t> png = test::ReadRaw(d / "fig.png");
    ASSERT_GT(png.size(), 1000u);
    EXPECT_EQ(std::string(png.begin() + 1, png.begin() + 4), "PNG");
    // The transition matrices: printed, and written as CSV, PNG and JSON equal to the manifest's.
    const fs::path tr = d / "tr";
    const test::RunResult trans =
        test::RunTool("pack stats " + p + " --transitions --transitions-out " + tr.string());
    ASSERT_EQ(trans.code, 0) << trans.output;
    EXPECT_NE(trans.output.find("trail-severe, train split: refined (rows) -> trail-severe"),
              std::string::npos)
        << trans.output;
    EXPECT_NE(trans.output.find("largest changes of evaluated voxels: empty -> "),
              std::string::npos)
        << trans.output;
    const Pack pk = Pack::Open(p);
    for (const char* v : {"asym-50", "asym-0", "trail-mild", "trail-severe"}) {
        const TransitionCounts& want = pk.GetManifest().Variant(v).transitions.at("train");
        // VARIANT.train.csv: a header, then one line per clean slot (20 classes, then ignored).
        std::istringstream csv(io::ReadText(tr / (std::string(v) + ".train.csv")));
        std::string line;
        std::getline(csv, line);
        EXPECT_EQ(line.substr(0, 21), "clean/noisy,empty,car") << line;
        for (std::size_t a = 0; a < 21; ++a) {
            ASSERT_TRUE(std::getline(csv, line)) << v;
            std::istringstream cells(line);
            std::string cell;
            std::getline(cells, cell, ',');
            for (std::size_t b = 0; b < 21; ++b) {
                ASSERT_TRUE(std::getline(cells, cell, ',')) << v << " row " << a;
                EXPECT_EQ(std::stoll(cell), want[a][b]) << v << " " << a << " -> " << b;
            }
        }
        const std::vector<std::uint8_t> heat = test::ReadRaw(tr / (std::string(v) + ".train.png"));
        ASSERT_GT(heat.size(), 1000u);
        EXPECT_EQ(std::string(heat.begin() + 1, heat.begin() + 4), "PNG");
    }
    const nlohmann::json tj = nlohmann::json::parse(io::ReadText(tr / "transitions.json"));
    EXPECT_EQ(tj.at("variants").at("asym-90").at("train").at("matrix")[3][0].get<std::int64_t>(),
              pk.GetManifest().Variant("asym-90").transitions.at("train")[3][0]);
    EXPECT_FALSE(tj.at("variants").at("asym-90").at("train").at("counted_from_frames").get<bool>());
    // An earlier output is replaced only with --force; the refined variant has no matrix.
    EXPECT_EQ(
        test::RunTool("pack stats " + p + " --transitions --transitions-out " + tr.string()).code,
        1);
    EXPECT_EQ(test::RunTool("pack stats " + p + " --transitions --transitions-out " + tr.string() +
                            " --force")
                  .code,
              0);
    const test::RunResult clean =
        test::RunTool("pack stats " + p + " --transitions --variants refined");
    EXPECT_EQ(clean.code, 1);
    EXPECT_NE(clean.output.find("refined is the clean side"), std::string::npos) << clean.output;
    // A pack whose manifest predates recorded transitions: counted from its frames, the same.
    fs::copy(p, d / "old", fs::copy_options::recursive);
    nlohmann::json old = nlohmann::json::parse(io::ReadText(d / "old" / "manifest.json"));
    for (nlohmann::json& v : old.at("variants")) v.erase("transitions");
    test::WriteText(d / "old" / "manifest.json", old.dump(1));
    const test::RunResult counted = test::RunTool("pack stats " + (d / "old").string() +
                                                  " --transitions --variants trail-moderate "
                                                  "--transitions-out " +
                                                  (d / "tr-old").string());
    ASSERT_EQ(counted.code, 0) << counted.output;
    EXPECT_NE(counted.output.find("counted from the frames"), std::string::npos);
    EXPECT_EQ(io::ReadText(d / "tr-old" / "trail-moderate.train.csv"),
              io::ReadText(tr / "trail-moderate.train.csv"));
    const test::RunResult render =
        test::RunTool("render " + p + " --sequence 0 --frame 10 --variant asym-50 --bev " +
                      (d / "bev.png").string() + " --mesh " + (d / "m.glb").string());
    EXPECT_EQ(render.code, 0) << render.output;
    const std::vector<std::uint8_t> glb = test::ReadRaw(d / "m.glb");
    ASSERT_GT(glb.size(), 12u);
    EXPECT_EQ(std::string(glb.begin(), glb.begin() + 4), "glTF");
    ASSERT_EQ(test::RunTool("render " + (root / "sequences/08/voxels").string() +
                            " --frame 5 --mesh " + (d / "m.ply").string())
                  .code,
              0);
    EXPECT_EQ(io::ReadText(d / "m.ply").substr(0, 3), "ply");
    EXPECT_EQ(test::RunTool("render " + p + " --frame 10 --mesh " + (d / "m.obj").string()).code,
              1);
    // Evaluation against the pack's refined valid labels.
    const test::RunResult ev = test::RunTool("eval --dataset " + root.string() + " --predictions " +
                                             (d / "nowhere").string() + " --labels " + p);
    EXPECT_EQ(ev.code, 1);
    EXPECT_NE(ev.output.find("no sequences/ directory"), std::string::npos) << ev.output;
}

TEST(PackTool, PythonReaderAgreesWithTheCppReader) {
    OCCNL_NEEDS(std::system("/usr/bin/python3 -c 'import numpy, zstandard' > /dev/null 2>&1") == 0,
                "/usr/bin/python3 with numpy and zstandard");
    test::TempDir d;
    const std::string p = (d / "p").string();
    ASSERT_EQ(test::RunTool("pack build " + test::PackData::Get().Root().string() + " " + p +
                            " --recipe " + test::RecipeFile(d.path()) + " --variants asym-50")
                  .code,
              0);
    const Pack pack = Pack::Open(p);
    for (const auto& [variant, seq, frame] :
         {std::tuple<std::string, std::string, int>{"asym-50", "00", 10}, {"refined", "08", 0}}) {
        const std::string cmd = "/usr/bin/python3 " + std::string(OCCNL_SOURCE_DIR_FOR_TESTS) +
                                "/scripts/occnl_pack " + p + " --variant " + variant +
                                " --sequence " + seq + " --frame " + std::to_string(frame) +
                                " --verify --raw " + (d / "frame.raw").string() + " > /dev/null";
        ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
        const PackFrame f = pack.ReadFrame(variant, seq, frame);
        std::vector<std::uint8_t> want = f.labels;
        want.insert(want.end(), f.invalid.begin(), f.invalid.end());
        EXPECT_EQ(test::ReadRaw(d / "frame.raw"), want) << variant;
    }
    // Its transition matrix is the manifest's, as a (20, 20) numpy array.
    const std::string tcmd = "/usr/bin/python3 -c 'import sys; sys.path.insert(0, \"" +
                             std::string(OCCNL_SOURCE_DIR_FOR_TESTS) +
                             "/scripts\"); import occnl_pack; m = occnl_pack.Pack(\"" + p +
                             "\").transitions(\"asym-50\", \"train\"); print(m.shape, m.dtype); "
                             "print(\" \".join(str(x) for x in m.ravel()))' > " +
                             (d / "t.txt").string();
    ASSERT_EQ(std::system(tcmd.c_str()), 0) << tcmd;
    std::istringstream got(io::ReadText(d / "t.txt"));
    std::string shape_line;
    std::getline(got, shape_line);
    EXPECT_EQ(shape_line, "(20, 20) int64");
    const TransitionCounts& want = pack.GetManifest().Variant("asym-50").transitions.at("train");
    for (std::size_t a = 0; a < 20; ++a)
        for (std::size_t b = 0; b < 20; ++b) {
            long long x = -1;
            got >> x;
            EXPECT_EQ(x, want[a][b]) << a << " -> " << b;
        }
    // The Python verifier catches a damaged file too.
    const FrameEntry& e = pack.Entry("asym-50", "00", 5);
    std::vector<std::uint8_t> bytes = test::ReadRaw(d / "p" / e.file);
    bytes.back() ^= 0x80;
    test::WriteRaw(d / "p" / e.file, bytes);
    const std::string cmd = "/usr/bin/python3 " + std::string(OCCNL_SOURCE_DIR_FOR_TESTS) +
                            "/scripts/occnl_pack " + p +
                            " --variant asym-50 --sequence 00 --frame 5 --verify > /dev/null 2>&1";
    EXPECT_NE(std::system(cmd.c_str()), 0);
}

// The noisy frames of a pack against numpy's computation of the RNG from docs/pack-format.md's
// text (tests/pack/noise_oracle.py), not against the library's noise function.
TEST(PackTool, NoisyFramesMatchTheNumpyOracle) {
    OCCNL_NEEDS(std::system("/usr/bin/python3 -c 'import numpy, zstandard' > /dev/null 2>&1") == 0,
                "/usr/bin/python3 with numpy and zstandard");
    test::TempDir d;
    const std::string p = (d / "p").string();
    ASSERT_EQ(
        test::RunTool("pack build " + test::PackData::Get().Root().string() + " " + p +
                      " --recipe " + test::RecipeFile(d.path()) + " --variants asym-20,asym-90")
            .code,
        0);
    for (const auto& [variant, frame] :
         {std::pair<std::string, int>{"asym-20", 0}, {"asym-90", 10}, {"asym-90", 20}}) {
        const std::string cmd = "/usr/bin/python3 " + std::string(OCCNL_TESTS_DIR) +
                                "/pack/noise_oracle.py " + p + " " + variant + " 00 " +
                                std::to_string(frame);
        EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    }
}

TEST(NoiseTool, NoisesAVoxelDirectoryAsTheLibraryDoes) {
    test::TempDir d;
    const fs::path voxels = test::PackData::Get().Root() / "sequences/00/voxels";
    const test::RunResult r = test::RunTool("noise " + voxels.string() + " " + (d / "n").string() +
                                            " --rate 0.7 --seed 5");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("sequence 00"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(d / "n/noise.json"));
    const GridSpec g = test::PackTestGrid();
    const ClassTable& classes = io::DefaultClassTable();
    const VoxelFrame clean = io::ReadVoxelFrame(voxels, "000010", g);
    const VoxelFrame noisy = io::ReadVoxelFrame(d / "n", "000010", g);
    EXPECT_EQ(noisy.invalid, clean.invalid);
    EXPECT_EQ(noisy.input, clean.input);
    std::vector<std::uint8_t> want(clean.labels.size()), got(clean.labels.size());
    for (std::size_t v = 0; v < want.size(); ++v) {
        want[v] = clean.invalid[v] ? 255 : classes.EvalId(clean.labels[v]);
        got[v] = noisy.invalid[v] ? 255 : classes.EvalId(noisy.labels[v]);
        if (want[v] == 255) {
            EXPECT_EQ(noisy.labels[v], clean.labels[v]) << "ignored voxels keep their raw id";
        }
    }
    labels::ApplyAsymmetricNoise(want.data(), want.size(), 0.7, 5, 0, 10);
    EXPECT_EQ(got, want);
    EXPECT_EQ(
        test::RunTool("noise " + voxels.string() + " " + (d / "m").string() + " --rate 2").code, 2);
}

}  // namespace
}  // namespace occ::pack
