// The streaming evaluator against the naive reference and the Python oracle, its independence of
// threads and frame order, and every validation error.
#include <gtest/gtest.h>

#include <fstream>

#include "EvalFixture.hpp"
#include "PythonOracle.hpp"
#include "occ/eval/Evaluator.hpp"
#include "occ/eval/Reference.hpp"
#include "occ/io/ClassTableIo.hpp"

namespace occ::eval {
namespace {

using test::GtDir;
using test::PredDir;

const ClassTable& Classes() { return io::DefaultClassTable(); }

struct Data {
    test::TempDir dir;
    fs::path root = dir / "kitti";
    fs::path pred = dir / "pred";
    Data() {
        test::WriteEvalSequence(root, pred, "08", {0, 5, 10, 15, 20}, 1);
        test::WriteEvalSequence(root, pred, "09", {0, 5, 10}, 2);
    }
};

ConfusionMatrix Reference(const Data& d, const std::vector<std::pair<std::string, int>>& frames) {
    std::vector<std::pair<fs::path, fs::path>> pairs;
    for (const auto& [seq, f] : frames) {
        const std::string name = io::FrameName(f) + ".label";
        pairs.emplace_back(GtDir(d.root, seq) / name, PredDir(d.pred, seq) / name);
    }
    return reference::EvaluatePairs(pairs, test::TinyEvalGrid(), Classes());
}

TEST(Evaluate, MatchesTheNaiveReference) {
    Data d;
    const auto gt = OpenDatasetVoxels(d.root, {"08", "9"}, Classes());
    EXPECT_EQ(gt->Grid(), test::TinyEvalGrid());
    ASSERT_EQ(gt->Frames().size(), 8u);
    const EvalReport r = Evaluate(*gt, d.pred, Classes());
    EXPECT_EQ(r.frames_scored, 8);
    EXPECT_TRUE(r.problems.empty());
    const ConfusionMatrix want = Reference(d, {{"08", 0},
                                               {"08", 5},
                                               {"08", 10},
                                               {"08", 15},
                                               {"08", 20},
                                               {"09", 0},
                                               {"09", 5},
                                               {"09", 10}});
    EXPECT_EQ(r.confusion, want);
    EXPECT_GT(want.Total(), 1000u);
    EXPECT_EQ(r.scores.evaluated, want.Total());
}

// Frames larger than one read piece (kEvalChunkBytes): 72 x 64 x 40 voxels are 368,640 bytes of
// labels, a full piece and a partial one. The scores match the reference, which reads whole
// files; an unknown id and bad predictions in the second piece are named at their own voxels.
TEST(Evaluate, FramesReadInPiecesMatchTheReferenceAndNameTheirVoxels) {
    GridSpec grid;
    grid.dims = {72, 64, 40};
    const auto n = static_cast<std::size_t>(grid.NumVoxels());
    ASSERT_GT(2 * n, kEvalChunkBytes);
    ASSERT_NE((2 * n) % kEvalChunkBytes, 0u);
    test::TempDir dir;
    const fs::path root = dir / "kitti", pred = dir / "pred";
    test::WriteEvalSequence(root, pred, "08", {0, 5}, 7, grid);
    const auto gt = OpenDatasetVoxels(root, {"08"}, Classes());
    const EvalReport r = Evaluate(*gt, pred, Classes());
    std::vector<std::pair<fs::path, fs::path>> pairs;
    for (const int f : {0, 5}) {
        const std::string name = io::FrameName(f) + ".label";
        pairs.emplace_back(GtDir(root, "08") / name, PredDir(pred, "08") / name);
    }
    EXPECT_EQ(r.confusion, reference::EvaluatePairs(pairs, grid, Classes()));
    EXPECT_GT(r.confusion.Total(), n);

    // A bad prediction value beyond the first piece: found and counted.
    const std::size_t late = kEvalChunkBytes / 2 + 1234;
    std::vector<std::uint16_t> p = io::ReadVoxelLabels(PredDir(pred, "08") / "000005.label", grid);
    p[late] = 300;
    io::WriteVoxelLabels(PredDir(pred, "08") / "000005.label", p, grid);
    std::vector<SubmissionProblem> problems;
    try {
        Evaluate(*gt, pred, Classes());
        ADD_FAILURE() << "no error";
    } catch (const SubmissionError& e) {
        problems = e.problems();
    }
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].what, "values that are not raw ids: 300 x1");

    // An unknown ground-truth id beyond the first piece: its own index in the message.
    const fs::path label = GtDir(root, "08") / "000000.label";
    std::vector<std::uint16_t> g = io::ReadVoxelLabels(label, grid);
    g[late] = 777;
    io::WriteVoxelLabels(label, g, grid);
    const VoxelIndex v = grid.Unravel(static_cast<std::int64_t>(late));
    EXPECT_EQ(test::ErrorOf([&] { Evaluate(*gt, pred, Classes()); }),
              "08/voxels/000000.label: voxel " + std::to_string(late) + " (" +
                  std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2]) +
                  ") has unknown raw id 777");
}

TEST(Evaluate, IndependentOfThreadsAndSplitsIntoSums) {
    Data d;
    const auto both = OpenDatasetVoxels(d.root, {"08", "09"}, Classes());
    EvalOptions one;
    one.threads = 1;
    EvalOptions two;
    two.threads = 2;
    const EvalReport a = Evaluate(*both, d.pred, Classes(), one);
    const EvalReport b = Evaluate(*both, d.pred, Classes(), two);
    EXPECT_EQ(a.confusion, b.confusion);
    // One matrix over all frames: the sum of the per-sequence matrices (not a mean of scores).
    ConfusionMatrix sum =
        Evaluate(*OpenDatasetVoxels(d.root, {"08"}, Classes()), d.pred, Classes()).confusion;
    sum.Merge(Evaluate(*OpenDatasetVoxels(d.root, {"09"}, Classes()), d.pred, Classes()).confusion);
    EXPECT_EQ(sum, a.confusion);
}

TEST(Evaluate, ScoresTxtMatchesThePythonOracleByteForByte) {
    OCCNL_NEEDS(test::HavePythonOracle(), "/usr/bin/python3 with numpy and PyYAML");
    Data d;
    const auto gt = OpenDatasetVoxels(d.root, {"08", "09"}, Classes());
    const EvalReport r = Evaluate(*gt, d.pred, Classes());
    const fs::path out = d.dir / "oracle";
    fs::create_directories(out);
    ASSERT_EQ(test::RunPython(test::OracleScript() + " " + OCCNL_BUILD_DATA_DIR_FOR_TESTS +
                              "/semantic-kitti.yaml " + d.root.string() + " " + d.pred.string() +
                              " 08,09 " + out.string()),
              0);
    const std::vector<std::uint8_t> want = test::ReadRaw(out / "scores.txt");
    const std::string ours = OfficialScoresTxt(r.scores, Classes());
    EXPECT_EQ(ours, std::string(want.begin(), want.end()));
    std::ifstream extra(out / "extra.txt");
    std::string precision, recall;
    extra >> precision >> recall;
    EXPECT_EQ(r.scores.precision, std::strtod(precision.c_str(), nullptr));
    EXPECT_EQ(r.scores.recall, std::strtod(recall.c_str(), nullptr));
    for (int c = 0; c < kNumClasses * kNumClasses; ++c) {
        std::uint64_t v = 0;
        extra >> v;
        EXPECT_EQ(r.confusion.Counts()[static_cast<std::size_t>(c)], v) << "cell " << c;
    }
}

std::string SubmissionErrorOf(const Data& d, const std::vector<std::string>& seqs,
                              std::vector<SubmissionProblem>* problems = nullptr) {
    const auto gt = OpenDatasetVoxels(d.root, seqs, Classes());
    try {
        Evaluate(*gt, d.pred, Classes());
    } catch (const SubmissionError& e) {
        if (problems != nullptr) *problems = e.problems();
        return e.what();
    }
    return "";
}

TEST(Validate, MissingExtraAndWrongSizeFrames) {
    Data d;
    fs::remove(PredDir(d.pred, "08") / "000005.label");
    fs::copy_file(PredDir(d.pred, "08") / "000000.label", PredDir(d.pred, "08") / "000025.label");
    test::WriteRaw(PredDir(d.pred, "08") / "000010.label", std::vector<std::uint8_t>(100, 0));
    std::vector<SubmissionProblem> p;
    const std::string msg = SubmissionErrorOf(d, {"08"}, &p);
    ASSERT_EQ(p.size(), 3u) << msg;
    EXPECT_EQ(p[0].file, "08/predictions/000005.label");
    EXPECT_EQ(p[0].what, "missing");
    EXPECT_EQ(p[1].file, "08/predictions/000010.label");
    EXPECT_EQ(p[1].what,
              "100 bytes, expected 512 (uint16 per voxel of 8x8x4 @ 0.2 m from (0, -25.6, -2))");
    EXPECT_EQ(p[2].what, "extra frame: no ground truth");
    EXPECT_EQ(msg.find('\n'), std::string::npos);
    EXPECT_NE(msg.find("3 problems in 3 of 5 frames"), std::string::npos) << msg;
    EXPECT_NE(msg.find("nothing was scored"), std::string::npos) << msg;
}

TEST(Validate, ValuesThatAreNotClassesNameFrameAndValues) {
    Data d;
    const GridSpec grid = test::TinyEvalGrid();
    const fs::path gt_label = GtDir(d.root, "08") / "000015.label";
    const fs::path gt_invalid = GtDir(d.root, "08") / "000015.invalid";
    std::vector<std::uint16_t> g = io::ReadVoxelLabels(gt_label, grid);
    std::vector<std::uint8_t> invalid = io::ReadVoxelBits(gt_invalid, grid);
    g[3] = g[4] = 40;  // evaluated
    invalid[3] = invalid[4] = 0;
    g[5] = 40;  // not evaluated
    invalid[5] = 1;
    io::WriteVoxelLabels(gt_label, g, grid);
    io::WriteVoxelBits(gt_invalid, invalid, grid);
    std::vector<std::uint16_t> p =
        io::ReadVoxelLabels(PredDir(d.pred, "08") / "000015.label", grid);
    p[3] = p[4] = 1;  // ignored class on evaluated voxels: the official script would crash
    p[5] = 52;        // ignored class on a voxel that is not evaluated: fine
    p[200] = 300;     // not a raw id
    io::WriteVoxelLabels(PredDir(d.pred, "08") / "000015.label", p, grid);
    std::vector<SubmissionProblem> problems;
    const std::string msg = SubmissionErrorOf(d, {"08"}, &problems);
    ASSERT_EQ(problems.size(), 1u) << msg;
    EXPECT_EQ(problems[0].file, "08/predictions/000015.label");
    EXPECT_EQ(problems[0].what,
              "values that are not raw ids: 300 x1; ignored classes predicted on evaluated voxels: "
              "1 (outlier) x2");
}

TEST(Validate, AllowPartialScoresTheRestAndListsTheSkipped) {
    Data d;
    fs::remove(PredDir(d.pred, "08") / "000005.label");
    const GridSpec grid = test::TinyEvalGrid();
    std::vector<std::uint16_t> p =
        io::ReadVoxelLabels(PredDir(d.pred, "08") / "000020.label", grid);
    p[0] = 300;  // not a raw id
    io::WriteVoxelLabels(PredDir(d.pred, "08") / "000020.label", p, grid);
    const auto gt = OpenDatasetVoxels(d.root, {"08"}, Classes());
    EvalOptions opt;
    opt.allow_partial = true;
    const EvalReport r = Evaluate(*gt, d.pred, Classes(), opt);
    EXPECT_EQ(r.frames_total, 5);
    EXPECT_EQ(r.frames_scored, 3);
    ASSERT_EQ(r.problems.size(), 2u);
    EXPECT_EQ(r.problems[0].key.frame, 5);
    EXPECT_EQ(r.problems[1].key.frame, 20);
    EXPECT_EQ(r.confusion, Reference(d, {{"08", 0}, {"08", 10}, {"08", 15}}));
}

TEST(Validate, MixedUpSequencesAreNamed) {
    Data d;
    // Sequence 09's predictions put where 08's belong.
    fs::remove_all(PredDir(d.pred, "08"));
    fs::copy(PredDir(d.pred, "09"), PredDir(d.pred, "08"));
    const auto gt = OpenDatasetVoxels(d.root, {"08"}, Classes());
    std::vector<std::string> notes;
    const std::vector<SubmissionProblem> p = CheckSubmissionLayout(*gt, d.pred, notes);
    EXPECT_EQ(p.size(), 2u);  // 000015, 000020 missing
    bool named = false;
    for (const std::string& n : notes) {
        if (n.find("holds exactly the frames of sequence 09") != std::string::npos) named = true;
    }
    EXPECT_TRUE(named);
    bool other = false;
    for (const std::string& n : notes) {
        if (n.find("sequences/09: not evaluated") != std::string::npos) other = true;
    }
    EXPECT_TRUE(other);
}

TEST(Validate, BrokenSubmissionRootAndNames) {
    Data d;
    const auto gt = OpenDatasetVoxels(d.root, {"08"}, Classes());
    EXPECT_NE(test::ErrorOf([&] {
                  Evaluate(*gt, d.dir / "nowhere", Classes());
              }).find("no sequences/ directory"),
              std::string::npos);
    test::WriteRaw(PredDir(d.pred, "08") / "frame7.label", {0, 0});
    std::vector<SubmissionProblem> p;
    SubmissionErrorOf(d, {"08"}, &p);
    ASSERT_EQ(p.size(), 1u);
    EXPECT_EQ(p[0].what, "not a six-digit frame name");
}

TEST(Validate, BrokenGroundTruthIsAnErrorNamingTheFile) {
    Data d;
    const GridSpec grid = test::TinyEvalGrid();
    std::vector<std::uint16_t> g = io::ReadVoxelLabels(GtDir(d.root, "08") / "000010.label", grid);
    g[17] = 777;
    io::WriteVoxelLabels(GtDir(d.root, "08") / "000010.label", g, grid);
    const auto gt = OpenDatasetVoxels(d.root, {"08"}, Classes());
    EXPECT_EQ(test::ErrorOf([&] { Evaluate(*gt, d.pred, Classes()); }),
              "08/voxels/000010.label: voxel 17 (0,4,1) has unknown raw id 777");
    fs::remove(GtDir(d.root, "08") / "000000.invalid");
    EXPECT_NE(test::ErrorOf([&] {
                  Evaluate(*gt, d.pred, Classes());
              }).find("08/voxels/000000.invalid: cannot open"),
              std::string::npos);
    EXPECT_NE(test::ErrorOf([&] {
                  OpenDatasetVoxels(d.root, {"07"}, Classes());
              }).find("no voxel labels for sequence 07"),
              std::string::npos);
    EXPECT_NE(test::ErrorOf([&] {
                  OpenDatasetVoxels(d.root, {"x8"}, Classes());
              }).find("expected a number"),
              std::string::npos);
}

TEST(LabelsDir, RefinedLayoutsAreFound) {
    Data d;
    // DIR itself for one sequence (as `occnl refine` writes it).
    const auto one = OpenLabelsDir(GtDir(d.root, "08"), {"08"}, d.root, Classes());
    EXPECT_EQ(one->Frames().size(), 5u);
    // DIR/sequences/XX/voxels.
    const auto both = OpenLabelsDir(d.root, {"08", "09"}, d.root, Classes());
    EXPECT_EQ(both->Frames().size(), 8u);
    EXPECT_EQ(
        Evaluate(*both, d.pred, Classes()).confusion,
        Evaluate(*OpenDatasetVoxels(d.root, {"08", "09"}, Classes()), d.pred, Classes()).confusion);
    EXPECT_NE(test::ErrorOf([&] {
                  OpenLabelsDir(d.dir.path(), {"08"}, d.root, Classes());
              }).find("no labels for sequence 08"),
              std::string::npos);
}

TEST(ReportJson, HoldsTheMatrixAndScores) {
    Data d;
    const auto gt = OpenDatasetVoxels(d.root, {"08"}, Classes());
    const EvalReport r = Evaluate(*gt, d.pred, Classes());
    const std::string json = ReportJson(r, *gt, d.pred, Classes());
    EXPECT_NE(json.find("\"confusion\""), std::string::npos);
    EXPECT_NE(json.find("\"iou_mean\""), std::string::npos);
    EXPECT_NE(json.find("\"frames_scored\": 5"), std::string::npos);
    EXPECT_NE(json.find("\"traffic-sign\""), std::string::npos);
}

}  // namespace
}  // namespace occ::eval
