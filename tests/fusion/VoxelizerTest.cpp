#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <map>
#include <thread>

#include "TestUtil.hpp"
#include "occ/core/Error.hpp"
#include "occ/fusion/Voxelizer.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace occ::fusion {
namespace {

namespace fs = std::filesystem;

// One synthetic sequence for the whole suite (tiny preset, 81 scans: frames 0..80, the last frame
// is the last scan).
class SynthSequence : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        root_ = new test::TempDir();
        synth::SynthConfig config = synth::LoadSynthPreset("tiny");
        config.camera.enabled = false;  // LiDAR only
        const synth::Scenario sc(config, 3, 81);
        synth::WriteSyntheticSequence(root_->path(), sc, {});
    }
    static void TearDownTestSuite() {
        delete root_;
        root_ = nullptr;
    }
    static fs::path Dir() { return root_->path() / "sequences/00"; }
    // The full extent at 0.4 m (128 x 128 x 16), so the naive references run in seconds.
    static FusionConfig Coarse(int past, int future) {
        FusionConfig c;
        c.grid.voxel_size = 0.4f;
        c.grid.dims = {128, 128, 16};
        c.past = past;
        c.future = future;
        return c;
    }
    static test::TempDir* root_;
};
test::TempDir* SynthSequence::root_ = nullptr;

// Threads asking for the same scans get the same objects, each scan read once; a scan that cannot
// be read fails every thread that wanted it, with the file named, and is read again later.
TEST_F(SynthSequence, ScanStoreReadsEachScanOnceAcrossThreads) {
    const io::KittiSequence seq = io::KittiSequence::Open(Dir());
    ScanStore store(seq, Coarse(0, 0));
    std::vector<std::vector<const FilteredScan*>> got(4);
    std::vector<std::thread> threads;
    for (std::size_t t = 0; t < got.size(); ++t) {
        threads.emplace_back([&, t] {
            for (int s = 0; s < 20; ++s) got[t].push_back(store.Get(s).get());
        });
    }
    for (std::thread& t : threads) t.join();
    EXPECT_EQ(store.Reads(), 20);
    for (std::size_t t = 1; t < got.size(); ++t) EXPECT_EQ(got[t], got[0]);
    store.DropBefore(10);
    EXPECT_EQ(store.Cached(), 10u);
    store.Get(5);
    EXPECT_EQ(store.Reads(), 21);

    test::TempDir copy;
    fs::copy(Dir(), copy.path() / "00", fs::copy_options::recursive);
    const fs::path bin = copy.path() / "00/velodyne/000003.bin";
    const std::vector<std::uint8_t> good = test::ReadRaw(bin);
    const io::KittiSequence broken = io::KittiSequence::Open(copy.path() / "00");
    test::WriteRaw(bin, std::vector<std::uint8_t>(good.begin(), good.begin() + 15));
    ScanStore store2(broken, Coarse(0, 0));
    std::vector<std::string> errors(3);
    threads.clear();
    for (std::size_t t = 0; t < errors.size(); ++t) {
        threads.emplace_back([&, t] {
            try {
                store2.Get(3);
            } catch (const Error& e) {
                errors[t] = e.what();
            }
        });
    }
    for (std::thread& t : threads) t.join();
    for (const std::string& e : errors)
        EXPECT_NE(e.find("velodyne/000003.bin: size 15 bytes"), std::string::npos) << e;
    EXPECT_EQ(store2.Cached(), 0u);
    test::WriteRaw(bin, good);
    EXPECT_EQ(store2.Get(3)->raw_points, static_cast<std::int64_t>(good.size() / 16));
}

// Independent fusion: std::map votes per voxel, straight from the spec.
std::vector<std::uint16_t> ReferenceLabels(const io::KittiSequence& seq, const ScanWindow& w,
                                           const FusionConfig& c,
                                           std::vector<std::uint8_t>& occupied) {
    std::map<std::int64_t, std::map<std::uint16_t, int>> votes;
    for (const int t : w.LabelScans()) {
        const FilteredScan s = FilterScan(seq.Load(t), c);
        const Eigen::Matrix4f ap = seq.Pose(w.anchor).inverse() * seq.Pose(t);
        for (std::size_t n = 0; n < s.Size(); ++n) {
            const Eigen::Vector4f p =
                ap * Eigen::Vector4f(s.xyz[3 * n], s.xyz[3 * n + 1], s.xyz[3 * n + 2], 1.0f);
            const auto v = c.grid.VoxelOf(p.head<3>());
            if (v) ++votes[c.grid.Linear(*v)][s.semantic[n]];
        }
    }
    std::vector<std::uint16_t> labels(static_cast<std::size_t>(c.grid.NumVoxels()), 0);
    occupied.assign(labels.size(), 0);
    for (const auto& [v, hist] : votes) {
        int best = 0;
        for (const auto& [label, count] : hist) {
            if (count > best) {
                best = count;
                labels[static_cast<std::size_t>(v)] = label;
            }
        }
        occupied[static_cast<std::size_t>(v)] = 1;
    }
    return labels;
}

TEST_F(SynthSequence, FramesMatchTheNaiveReferenceExactly) {
    const io::KittiSequence seq = io::KittiSequence::Open(Dir());
    const FusionConfig c = Coarse(0, 25);
    ScanStore store(seq, c);
    for (const int frame : {0, 40, 80}) {  // 80 is the last scan: fused twice, cast from itself
        const auto r = VoxelizeFrame(seq, store, frame, c, io::DefaultClassTable());
        ASSERT_TRUE(r.has_value()) << frame;
        const ScanWindow w = MakeWindow(frame, seq.NumScans(), c.past, c.future);
        std::vector<std::uint8_t> occupied;
        const std::vector<std::uint16_t> labels = ReferenceLabels(seq, w, c, occupied);
        EXPECT_EQ(r->voxels.labels, labels) << frame;
        std::vector<Eigen::Vector3f> origins;
        for (const int t : w.OriginScans()) {
            origins.push_back((seq.Pose(frame).inverse() * seq.Pose(t)).col(3).head<3>());
        }
        const Masks ref = reference::ComputeMasksOfficial(occupied, c.grid, origins);
        EXPECT_EQ(r->voxels.occluded, ref.occluded) << frame;
        EXPECT_EQ(r->voxels.invalid, ref.invalid) << frame;
        // The input is the anchor scan alone: the plurality label of its points, > 0.
        std::vector<std::uint8_t> unused;
        const std::vector<std::uint16_t> anchor_only =
            ReferenceLabels(seq, MakeWindow(frame, frame + 1, 0, 0), c, unused);
        for (std::size_t v = 0; v < anchor_only.size(); ++v) {
            ASSERT_EQ(r->voxels.input[v], anchor_only[v] > 0 ? 1 : 0) << frame << " voxel " << v;
        }
        EXPECT_GT(std::count(r->voxels.input.begin(), r->voxels.input.end(), 1), 100);
        EXPECT_GT(std::count(r->voxels.invalid.begin(), r->voxels.invalid.end(), 1), 100);
    }
}

TEST_F(SynthSequence, TrailsGrowFromMildToModerateToSevere) {
    const io::KittiSequence seq = io::KittiSequence::Open(Dir());
    const ClassTable& classes = io::DefaultClassTable();
    FusionConfig mild_c = Coarse(0, 70);
    FusionConfig moderate_c = Coarse(70, 70);
    FusionConfig severe_c = Coarse(70, 70);
    severe_c.dilate = 1;
    ScanStore store(seq, mild_c);
    const int frame = 40;
    const auto mild = VoxelizeFrame(seq, store, frame, mild_c, classes);
    const auto moderate = VoxelizeFrame(seq, store, frame, moderate_c, classes);
    const auto severe = VoxelizeFrame(seq, store, frame, severe_c, classes);
    ASSERT_TRUE(mild && moderate && severe);
    std::int64_t mild_dynamic = 0;
    std::int64_t moderate_dynamic = 0;
    std::int64_t mild_static = 0;
    std::int64_t kept_static = 0;
    for (std::size_t v = 0; v < mild->voxels.labels.size(); ++v) {
        const std::uint16_t a = mild->voxels.labels[v];
        const std::uint16_t b = moderate->voxels.labels[v];
        mild_dynamic += classes.IsMoving(a) ? 1 : 0;
        moderate_dynamic += classes.IsMoving(b) ? 1 : 0;
        if (a != 0 && !classes.IsMoving(a)) {
            ++mild_static;
            kept_static += b != 0 ? 1 : 0;  // more scans: still occupied, still labelled
        }
        // Every voxel occupied in mild is occupied in moderate (its points are a superset).
        if (mild->voxels.occluded[v] != 0 && mild->voxels.labels[v] != 0) {
            ASSERT_EQ(moderate->voxels.occluded[v], 1);
        }
    }
    EXPECT_EQ(kept_static, mild_static);
    EXPECT_GT(mild_dynamic, 0);
    // The past trail of a car is partly cut off by the grid (it lies behind the ego), so the gain
    // is smaller than the doubling of the window.
    EXPECT_GT(static_cast<double>(moderate_dynamic), 1.05 * static_cast<double>(mild_dynamic))
        << mild_dynamic << " vs " << moderate_dynamic;
    // Severe = moderate + exactly the empty 6-neighbours of moderate's dynamic voxels.
    const GridSpec& g = severe_c.grid;
    std::int64_t grown = 0;
    for (int i = 0; i < g.dims[0]; ++i) {
        for (int j = 0; j < g.dims[1]; ++j) {
            for (int k = 0; k < g.dims[2]; ++k) {
                const auto v = static_cast<std::size_t>(g.Linear(i, j, k));
                const std::uint16_t before = moderate->voxels.labels[v];
                const std::uint16_t after = severe->voxels.labels[v];
                bool near_dynamic = false;
                for (const auto& d :
                     {VoxelIndex{1, 0, 0}, VoxelIndex{-1, 0, 0}, VoxelIndex{0, 1, 0},
                      VoxelIndex{0, -1, 0}, VoxelIndex{0, 0, 1}, VoxelIndex{0, 0, -1}}) {
                    const VoxelIndex n{i + d[0], j + d[1], k + d[2]};
                    if (g.Contains(n) &&
                        classes.IsMoving(
                            moderate->voxels.labels[static_cast<std::size_t>(g.Linear(n))])) {
                        near_dynamic = true;
                    }
                }
                if (before == 0 && near_dynamic) {
                    ASSERT_TRUE(classes.IsMoving(after));
                    ASSERT_EQ(severe->voxels.invalid[v], 0);
                    ++grown;
                } else {
                    ASSERT_EQ(after, before);
                }
            }
        }
    }
    EXPECT_EQ(grown, severe->dilated);
    EXPECT_GT(grown, 0);
}

TEST_F(SynthSequence, SequenceRunWritesEveryFrameIdenticallyWhateverTheThreads) {
    const io::KittiSequence seq = io::KittiSequence::Open(Dir());
    const FusionConfig c = Coarse(0, 10);
    test::TempDir a;
    test::TempDir b;
    VoxelizeOptions one;
    one.threads = 1;
    one.first_frame = 50;
    VoxelizeOptions two = one;
    two.threads = 2;
    const VoxelizeSummary sa = VoxelizeSequence(seq, a.path(), c, io::DefaultClassTable(), one);
    const VoxelizeSummary sb = VoxelizeSequence(seq, b.path(), c, io::DefaultClassTable(), two);
    EXPECT_EQ(sa.written, (std::vector<int>{50, 55, 60, 65, 70, 75, 80}));
    EXPECT_EQ(sb.written, sa.written);
    EXPECT_TRUE(sa.skipped.empty());
    for (const int f : sa.written) {
        for (const char* ext : {".bin", ".label", ".invalid", ".occluded"}) {
            const std::string name = io::FrameName(f) + ext;
            const auto bytes = test::ReadRaw(a / name);
            EXPECT_EQ(bytes, test::ReadRaw(b / name)) << name;
            EXPECT_EQ(bytes.size(),
                      std::string(ext) == ".label" ? 2u * 128 * 128 * 16 : 128u * 128 * 16 / 8);
        }
    }
    EXPECT_TRUE(fs::exists(a / "voxelize.json"));
    // Only the windows in flight were kept in memory, never the whole sequence.
    EXPECT_LT(sa.peak_cached_scans, 40u);
}

TEST_F(SynthSequence, FramesWithoutLabelledFutureScansAreSkipped) {
    test::TempDir root;
    fs::copy(Dir(), root / "00", fs::copy_options::recursive);
    // Scans 11..20 lose their labels: frame 10 (future 11..15) has nothing labelled ahead.
    for (int t = 11; t <= 20; ++t) {
        const fs::path p = root / "00/labels" / (io::FrameName(t) + ".label");
        std::vector<std::uint32_t> zeros(fs::file_size(p) / 4, 0);
        io::WritePointLabels(p, zeros);
    }
    const io::KittiSequence seq = io::KittiSequence::Open(root / "00");
    FusionConfig c = Coarse(0, 5);
    VoxelizeOptions opt;
    opt.last_frame = 20;
    test::TempDir out;
    const VoxelizeSummary s = VoxelizeSequence(seq, out.path(), c, io::DefaultClassTable(), opt);
    // Frames 10 (future 11..15) and 15 (16..20) see no labelled point ahead; 20 does (21..25).
    EXPECT_EQ(s.written, (std::vector<int>{0, 5, 20}));
    EXPECT_EQ(s.skipped, (std::vector<int>{10, 15}));
    EXPECT_FALSE(fs::exists(out / "000010.label"));
}

}  // namespace
}  // namespace occ::fusion

namespace occ::fusion {
namespace {

int Shell(const std::string& cmd) {
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST_F(SynthSequence, VoxelizeAndRefineCommands) {
    test::TempDir out;
    const std::string tool = OCCNL_TOOL_PATH;
    const std::string vox = tool + " voxelize " + Dir().string() + " " + (out / "vox").string() +
                            " --frames 10:20 --future 5 --save-cloud " + (out / "pcd").string() +
                            " > " + (out / "log").string() + " 2>&1";
    ASSERT_EQ(Shell(vox), 0) << test::ReadRaw(out / "log").size();
    for (const int f : {10, 15, 20}) {
        EXPECT_EQ(fs::file_size(out / "vox" / (io::FrameName(f) + ".label")), 2u * 256 * 256 * 32);
        EXPECT_GT(fs::file_size(out / "pcd" / (io::FrameName(f) + ".pcd")), 1000u);
    }
    EXPECT_FALSE(fs::exists(out / "vox/000005.label"));
    const std::string ref = tool + " refine " + (out / "vox").string() + " " + Dir().string() +
                            " " + (out / "ref").string() + " --margin 1 > " +
                            (out / "log2").string() + " 2>&1";
    ASSERT_EQ(Shell(ref), 0);
    EXPECT_TRUE(fs::exists(out / "ref/refine.json"));
    EXPECT_EQ(fs::file_size(out / "ref/000015.invalid"), 256u * 256 * 32 / 8);
    // Bad input: one line, exit 1, nothing written.
    const std::string bad = tool + " voxelize " + (out / "nope").string() + " " +
                            (out / "vox2").string() + " > " + (out / "err").string() + " 2>&1";
    EXPECT_EQ(Shell(bad), 1);
    const auto err = test::ReadRaw(out / "err");
    const std::string text(err.begin(), err.end());
    EXPECT_NE(text.find("occnl: error: "), std::string::npos) << text;
    EXPECT_NE(text.find("nope: not a directory"), std::string::npos) << text;
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1);
    EXPECT_EQ(Shell(tool + " voxelize " + Dir().string() + " " + (out / "v3").string() +
                    " --preset extreme 2>/dev/null"),
              1);
    EXPECT_EQ(Shell(tool + " refine " + (out / "vox").string() + " " + Dir().string() + " " +
                    (out / "r3").string() + " --fill 7 2>/dev/null"),
              2);  // a usage error
}

}  // namespace
}  // namespace occ::fusion
