// The standard preset against SemanticKITTI's class shares (issue #31). Both sides are read here,
// apart from the code under test: the shares from the `content` table of the shipped
// semantic-kitti.yaml (the official file's statistics over the whole dataset) with yaml-cpp, and
// the realised shares by counting the raw ids of the .label files the generator wrote.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstring>
#include <map>

#include "TestUtil.hpp"
#include "occ/io/Files.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace occ::synth {
namespace {

namespace fs = std::filesystem;

const std::string kClasses = std::string(OCCNL_BUILD_DATA_DIR_FOR_TESTS) + "/semantic-kitti.yaml";

std::map<int, double> KittiContent() {
    std::map<int, double> out;
    for (const auto& e : YAML::LoadFile(kClasses)["content"])
        out[e.first.as<int>()] = e.second.as<double>();
    return out;
}

struct Realised {
    std::map<int, std::int64_t> points;  // raw id -> points over all scans
    std::int64_t total = 0;
    YAML::Node scenario;  // truth/scenario.yaml
    double Share(int raw) const {
        const auto it = points.find(raw);
        return it == points.end() ? 0.0 : double(it->second) / double(total);
    }
    double Moving() const {
        double m = 0.0;
        for (int raw = 252; raw <= 259; ++raw) m += Share(raw);
        return m;
    }
};

// A 200-scan sequence of `preset` at 271 firings a revolution (about an eighth of the preset's:
// the shares are the full sensor's to 0.02 points, docs/synthetic.md), its labels counted.
Realised Make(const std::string& preset, std::uint64_t seed) {
    SynthConfig config = LoadSynthPreset(preset);
    config.lidar.azimuth_steps = 271;
    config.camera.enabled = false;
    const test::TempDir dir;
    SynthWriteOptions o;
    o.sequence = "00";
    WriteSyntheticSequence(dir.path(), Scenario(config, seed, 200), o);
    Realised r;
    const fs::path seq = dir / "sequences" / "00";
    for (int i = 0; i < 200; ++i) {
        const std::vector<std::uint8_t> bytes =
            test::ReadRaw(seq / "labels" / (io::FrameName(i) + ".label"));
        for (std::size_t k = 0; k + 4 <= bytes.size(); k += 4) {
            std::uint32_t l = 0;
            std::memcpy(&l, &bytes[k], 4);
            ++r.points[static_cast<int>(l & 0xFFFFu)];
            ++r.total;
        }
    }
    r.scenario = YAML::LoadFile((seq / "truth" / "scenario.yaml").string());
    return r;
}

// Made once per (preset, seed) for the tests of this file.
const Realised& Generate(const std::string& preset, std::uint64_t seed) {
    static std::map<std::pair<std::string, std::uint64_t>, Realised> made;
    const auto key = std::make_pair(preset, seed);
    if (made.count(key) == 0) made[key] = Make(preset, seed);
    return made[key];
}

class StandardShares : public ::testing::TestWithParam<std::uint64_t> {};

// Seeds 1 and 8 make the demo's and the reproduction's sequences 00 and 08.
TEST_P(StandardShares, EveryCommonClassWithinHalfToTwiceSemanticKittisShare) {
    const Realised& r = Generate("standard", GetParam());
    ASSERT_GT(r.total, 2000000);
    int checked = 0;
    for (const auto& [raw, kitti] : KittiContent()) {
        if (kitti < 0.005) continue;
        ++checked;
        const double ratio = r.Share(raw) / kitti;
        EXPECT_GE(ratio, 0.5) << "raw " << raw << ": " << 100 * r.Share(raw) << " % against "
                              << 100 * kitti << " %";
        EXPECT_LE(ratio, 2.0) << "raw " << raw << ": " << 100 * r.Share(raw) << " % against "
                              << 100 * kitti << " %";
    }
    // unlabeled, car, road, parking, sidewalk, building, fence, vegetation, trunk, terrain,
    // other-object.
    EXPECT_EQ(checked, 11);
    EXPECT_LE(r.Moving(), 0.01);
    EXPECT_GT(r.Moving(), 0.0);  // there is traffic to trail
    // Parked cars outnumber moving ones, in points and in instances.
    EXPECT_GT(r.Share(10), r.Share(252));
    int parked = 0, moving = 0;
    for (const auto& o : r.scenario["objects"]) {
        if (o["kind"].as<std::string>() != "car") continue;
        (o["motion"].as<std::string>() == "static" ? parked : moving) += 1;
    }
    EXPECT_GT(parked, 3 * moving) << parked << " parked, " << moving << " moving";
}

INSTANTIATE_TEST_SUITE_P(DemoSeeds, StandardShares, ::testing::Values(1u, 8u));

// truth/scenario.yaml records the realised shares: the counts of the label files.
TEST(ClassShares, ScenarioYamlRecordsTheCountedShares) {
    const Realised& r = Generate("standard", 1);
    const YAML::Node cs = r.scenario["class_shares"];
    ASSERT_TRUE(cs) << "no class_shares in truth/scenario.yaml";
    EXPECT_EQ(cs["points"].as<std::int64_t>(), r.total);
    EXPECT_NEAR(cs["moving"].as<double>(), r.Moving(), 1e-6);
    std::size_t listed = 0;
    for (const auto& c : cs["classes"]) {
        const int raw = c["raw"].as<int>();
        ++listed;
        EXPECT_EQ(c["points"].as<std::int64_t>(), r.points.at(raw)) << raw;
        EXPECT_NEAR(c["share"].as<double>(), r.Share(raw), 1e-6) << raw;
    }
    EXPECT_EQ(listed, r.points.size());
}

// dense-traffic keeps the street canyon full of traffic that `standard` was before issue #31.
TEST(ClassShares, DenseTrafficIsDominatedByMovingObjects) {
    const Realised& r = Generate("dense-traffic", 1);
    EXPECT_GT(r.Moving(), 0.10);
    EXPECT_GT(r.Share(252), r.Share(10));  // more moving car points than parked ones
    EXPECT_GT(r.Share(40), 0.4);           // four lanes of road
}

}  // namespace
}  // namespace occ::synth
