// `occnl refine --mode scpnet` against an independent numpy transcription of SCPNet's released
// rectification (tests/labels/scpnet_oracle.py), voxel by voxel: synthetic frames with moving cars,
// people and cyclists, and hand-made frames for the quirks (issue #16).
#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>

#include "TestUtil.hpp"
#include "ToolRunner.hpp"
#include "occ/fusion/Voxelizer.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/labels/Refiner.hpp"
#include "occ/labels/Scpnet.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace occ::labels {
namespace {

namespace fs = std::filesystem;

const std::string kOracle = std::string(OCCNL_TESTS_DIR) + "/labels/scpnet_oracle.py";
const std::string kClasses = std::string(OCCNL_BUILD_DATA_DIR_FOR_TESTS) + "/semantic-kitti.yaml";

// A dense-traffic sequence (moving cars and people, cyclists) voxelized on SemanticKITTI's grid.
class ScpnetData {
  public:
    static const ScpnetData& Get() {
        static const std::unique_ptr<ScpnetData> d(new ScpnetData());
        return *d;
    }
    fs::path Seq() const { return dir_ / "kitti/sequences/08"; }
    fs::path Voxels() const { return dir_ / "voxels"; }
    const std::vector<int>& Frames() const { return frames_; }

  private:
    ScpnetData() {
        synth::SynthConfig config = synth::LoadSynthPreset("dense-traffic");
        config.camera.enabled = false;  // LiDAR only: no photographs to render
        const synth::Scenario sc(config, 8, 28);
        synth::SynthWriteOptions o;
        o.sequence = "08";
        synth::WriteSyntheticSequence(dir_ / "kitti", sc, o);
        fusion::FusionConfig fc;
        fusion::VoxelizeOptions vo;
        vo.last_frame = 25;
        frames_ = fusion::VoxelizeSequence(io::KittiSequence::Open(Seq()), Voxels(), fc,
                                           io::DefaultClassTable(), vo)
                      .written;
    }
    test::TempDir dir_;
    std::vector<int> frames_;
};

// Runs the oracle as `scpnet_oracle.py INPUTS OUT OFF` and returns what it wrote to OUT.
std::vector<std::uint8_t> RunOracle(const std::string& inputs, const std::string& off) {
    test::TempDir d;
    const std::string out = (d / "out.u8").string();
    const std::string cmd = "/usr/bin/python3 " + kOracle + " " + inputs + " " + out + " " + off;
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return test::ReadRaw(out);
}

std::string Join(const std::vector<std::string>& off) {
    std::string s;
    for (const std::string& o : off) s += (s.empty() ? "" : ",") + o;
    return s;
}

// The C++ mode on one frame of the test sequence, in train ids.
std::vector<std::uint8_t> Ours(int frame, const ScpnetQuirks& q) {
    const ScpnetData& d = ScpnetData::Get();
    const std::vector<std::uint16_t> raw = io::ReadVoxelLabels(
        d.Voxels() / (io::FrameName(frame) + ".label"), GridSpec::SemanticKitti());
    std::vector<std::uint8_t> train = CompletionTrainIds(raw, io::DefaultClassTable());
    ScpnetRectify(train, ScpnetFusePoints(io::KittiSequence::Open(d.Seq()), frame),
                  GridSpec::SemanticKitti(), q);
    return train;
}

std::vector<std::uint8_t> Oracle(int frame, const std::vector<std::string>& off) {
    const ScpnetData& d = ScpnetData::Get();
    return RunOracle("sequence " + d.Seq().string() + " " +
                         (d.Voxels() / (io::FrameName(frame) + ".label")).string() + " " +
                         std::to_string(frame) + " " + kClasses,
                     Join(off));
}

std::size_t Differ(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
    std::size_t n = a.size() == b.size() ? 0 : std::max(a.size(), b.size());
    for (std::size_t v = 0; v < std::min(a.size(), b.size()); ++v) n += a[v] != b[v] ? 1u : 0u;
    return n;
}

TEST(Scpnet, EqualsTheReleasedProcedureOnEveryFrame) {
    ASSERT_EQ(std::system("/usr/bin/python3 -c 'import numpy, yaml'"), 0)
        << "Debian's python3-numpy and python3-yaml are needed (scripts/setup.sh)";
    const ScpnetData& d = ScpnetData::Get();
    ASSERT_GE(d.Frames().size(), 5u);
    std::size_t ignored = 0;
    std::array<std::size_t, 9> present{};
    for (const int f : d.Frames()) {
        const std::vector<std::uint16_t> raw = io::ReadVoxelLabels(
            d.Voxels() / (io::FrameName(f) + ".label"), GridSpec::SemanticKitti());
        const std::vector<std::uint8_t> before = CompletionTrainIds(raw, io::DefaultClassTable());
        for (const std::uint8_t t : before) present[t < 9 ? t : 0] += 1;
        const std::vector<std::uint8_t> ours = Ours(f, {});
        EXPECT_EQ(Differ(ours, Oracle(f, {})), 0u) << "frame " << f;
        for (std::size_t v = 0; v < ours.size(); ++v)
            ignored += ours[v] == 255 && before[v] != 255 ? 1u : 0u;
    }
    // The frames hold what the comparison is about: cars, people, cyclists, and rectified voxels.
    EXPECT_GT(present[1], 0u);
    EXPECT_GT(present[6], 0u);
    EXPECT_GT(present[7], 0u);
    EXPECT_GT(ignored, 0u);
}

TEST(Scpnet, EachQuirkSwitchedOffEqualsTheOracleAndDiffersAsDescribed) {
    const ScpnetData& d = ScpnetData::Get();
    const int f = d.Frames()[1];
    const std::vector<std::uint8_t> base = Ours(f, {});
    for (const std::string& name : ScpnetQuirkNames()) {
        const std::vector<std::uint8_t> off = Ours(f, ScpnetQuirksWithout({name}));
        EXPECT_EQ(Differ(off, Oracle(f, {name})), 0u) << name;
        const GridSpec g = GridSpec::SemanticKitti();
        std::size_t changed = 0;
        for (int i = 0; i < g.dims[0]; ++i) {
            for (int j = 0; j < g.dims[1]; ++j) {
                for (int k = 0; k < g.dims[2]; ++k) {
                    const auto v = static_cast<std::size_t>(g.Linear(i, j, k));
                    if (off[v] == base[v]) continue;
                    ++changed;
                    if (name == "slab") {
                        // The slabs are no longer ignored; a class with no point loses its voxels.
                        EXPECT_EQ(i < 2 ? base[v] : off[v], 255) << i << " " << j << " " << k;
                    } else if (name == "exclusive-bounds") {
                        EXPECT_EQ(base[v], 255);  // the inclusive boxes keep more
                    } else if (name == "semantic-groups") {
                        EXPECT_EQ(off[v], 255);  // per-instance boxes cover less
                    }
                }
            }
        }
        if (name != "semantic-groups") {
            EXPECT_GT(changed, 0u) << name << " changes nothing here";
        }
    }
}

// A hand-made frame: a car with points, a one-voxel-thick person, a truck with no point (the slab
// quirk), points outside SCPNet's volume and on its faces.
TEST(Scpnet, HandMadeFramesForTheQuirks) {
    test::TempDir d;
    const GridSpec g = GridSpec::SemanticKitti();
    std::vector<std::uint8_t> train(static_cast<std::size_t>(g.NumVoxels()), 0);
    const auto fill = [&](int i0, int i1, int j0, int j1, int k0, int k1, std::uint8_t c) {
        for (int i = i0; i <= i1; ++i)
            for (int j = j0; j <= j1; ++j)
                for (int k = k0; k <= k1; ++k)
                    train[static_cast<std::size_t>(g.Linear(i, j, k))] = c;
    };
    fill(100, 109, 120, 129, 5, 9, 1);  // a car's trail
    fill(50, 50, 60, 63, 8, 12, 6);     // a person one voxel thick in x
    fill(200, 203, 10, 13, 3, 4, 4);    // a truck no point falls in
    ScpnetPoints pts;
    const double step[3] = {51.2 / 255, 51.2 / 255, 6.4 / 31};
    const auto add = [&](double i, double j, double k, std::uint32_t label) {
        pts.xyz.push_back(static_cast<float>(i * step[0]));
        pts.xyz.push_back(static_cast<float>(-25.6 + j * step[1]));
        pts.xyz.push_back(static_cast<float>(-2.0 + k * step[2]));
        pts.labels.push_back(label);
    };
    for (double i = 100.5; i < 105; i += 1) add(i, 121.5, 6.5, 10 | (1u << 16));  // car, instance 1
    for (double i = 103.5; i < 108; i += 1) add(i, 126.5, 8.5, 10 | (2u << 16));  // car, instance 2
    add(50.5, 60.5, 8.5, 30);
    add(50.5, 62.5, 11.5, 30);  // person: x_min = x_max, an empty box
    // Outside the volume (cut): would stretch the car's box if they counted.
    pts.xyz.insert(pts.xyz.end(), {-0.5f, 0.0f, 0.0f, 10.0f, 30.0f, 0.0f, 10.0f, 0.0f, 5.0f});
    pts.labels.insert(pts.labels.end(), {10u, 10u, 10u});
    // On the volume's faces: kept, clipped into the last cells.
    pts.xyz.insert(pts.xyz.end(), {51.2f, 25.6f, 4.4f, 0.0f, -25.6f, -2.0f});
    pts.labels.insert(pts.labels.end(), {40u, 40u});
    test::WriteRaw(d / "xyz.f32",
                   std::vector<std::uint8_t>(
                       reinterpret_cast<const std::uint8_t*>(pts.xyz.data()),
                       reinterpret_cast<const std::uint8_t*>(pts.xyz.data() + pts.xyz.size())));
    test::WriteRaw(d / "labels.u32", std::vector<std::uint8_t>(
                                         reinterpret_cast<const std::uint8_t*>(pts.labels.data()),
                                         reinterpret_cast<const std::uint8_t*>(pts.labels.data() +
                                                                               pts.labels.size())));
    test::WriteRaw(d / "train.u8", train);
    const std::string inputs = (d / "xyz.f32").string() + " " + (d / "labels.u32").string() + " " +
                               (d / "train.u8").string();
    std::vector<std::vector<std::string>> cases = {{}};
    for (const std::string& n : ScpnetQuirkNames()) cases.push_back({n});
    for (const auto& off : cases) {
        std::vector<std::uint8_t> ours = train;
        ScpnetRectify(ours, pts, g, ScpnetQuirksWithout(off));
        EXPECT_EQ(Differ(ours, RunOracle("arrays " + inputs, Join(off))), 0u) << Join(off);
        const auto at = [&](int i, int j, int k) {
            return ours[static_cast<std::size_t>(g.Linear(i, j, k))];
        };
        if (off.empty()) {
            EXPECT_EQ(at(0, 17, 3), 255);     // slab x = 0 (the truck, and bus etc. with no voxels)
            EXPECT_EQ(at(1, 200, 30), 255);   // slab x = 1 (the truck has voxels)
            EXPECT_EQ(at(201, 11, 3), 4);     // the truck itself stays: only the slabs were hit
            EXPECT_EQ(at(50, 61, 9), 255);    // the person's empty box keeps nothing
            EXPECT_EQ(at(102, 121, 6), 1);    // inside the cars' box [100, 107) x [121, 126) ...
            EXPECT_EQ(at(107, 126, 8), 255);  // ... and its exclusive upper corner is removed
            EXPECT_EQ(at(109, 129, 9), 255);  // trail beyond the box
        }
        if (off == std::vector<std::string>{"slab"}) {
            EXPECT_EQ(at(0, 17, 3), 0);
            EXPECT_EQ(at(201, 11, 3), 255);  // no point in the truck: all of it goes
        }
        if (off == std::vector<std::string>{"exclusive-bounds"}) {
            EXPECT_EQ(at(50, 61, 9), 6);  // the person's box now holds its voxels
            EXPECT_EQ(at(107, 126, 8), 1);
        }
        if (off == std::vector<std::string>{"semantic-groups"}) {
            EXPECT_EQ(at(106, 121, 6), 255);  // between the two cars' own boxes
        }
    }
}

TEST(Scpnet, TheCommandWritesIgnoreAsInvalidAndRecordsTheQuirks) {
    const ScpnetData& d = ScpnetData::Get();
    test::TempDir out;
    const test::RunResult r =
        test::RunTool("refine " + d.Voxels().string() + " " + d.Seq().string() + " " +
                      (out / "r").string() + " --mode scpnet");
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string report = io::ReadText(out / "r/refine.json");
    EXPECT_NE(report.find("\"mask_scans\": 4"), std::string::npos) << report;
    EXPECT_NE(report.find("\"exclusive-bounds\""), std::string::npos) << report;
    const int f = d.Frames()[2];
    const GridSpec g = GridSpec::SemanticKitti();
    const VoxelFrame in = io::ReadVoxelFrame(d.Voxels(), io::FrameName(f), g);
    const VoxelFrame got = io::ReadVoxelFrame(out / "r", io::FrameName(f), g);
    const std::vector<std::uint8_t> want = Oracle(f, {});
    const std::vector<std::uint8_t> before = CompletionTrainIds(in.labels, io::DefaultClassTable());
    std::size_t compared = 0;
    for (std::size_t v = 0; v < want.size(); ++v) {
        const bool now_ignored = want[v] == 255 && before[v] != 255;
        EXPECT_EQ(got.invalid[v] != 0, now_ignored || in.invalid[v] != 0) << v;
        if (now_ignored) {
            EXPECT_EQ(got.labels[v], 0) << v;
            ++compared;
        } else {
            EXPECT_EQ(got.labels[v], in.labels[v]) << v;
        }
    }
    EXPECT_GT(compared, 0u);
    // A quirk switched off is recorded; an unknown one is a usage error.
    ASSERT_EQ(test::RunTool("refine " + d.Voxels().string() + " " + d.Seq().string() + " " +
                            (out / "s").string() + " --mode scpnet --scpnet-off slab")
                  .code,
              0);
    EXPECT_EQ(io::ReadText(out / "s/refine.json").find("\"slab\""), std::string::npos);
    EXPECT_EQ(test::RunTool("refine " + d.Voxels().string() + " " + d.Seq().string() + " " +
                            (out / "t").string() + " --mode scpnet --scpnet-off nope")
                  .code,
              2);
}

}  // namespace
}  // namespace occ::labels
