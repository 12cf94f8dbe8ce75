// Pack building: each variant wired to its library function (the oracles of those functions are in
// tests/fusion, tests/labels and tests/pack/noise_oracle.py), pinned frame content, determinism
// across threads, shards and resumption, verification of every corruption, export, evaluation.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "PackFixture.hpp"
#include "occ/core/BitPack.hpp"
#include "occ/eval/Evaluator.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/labels/Noise.hpp"
#include "occ/labels/Refiner.hpp"
#include "occ/pack/Builder.hpp"
#include "occ/pack/FrameFile.hpp"
#include "occ/pack/Tools.hpp"

namespace occ::pack {
namespace {

namespace fs = std::filesystem;

const ClassTable& Classes() { return io::DefaultClassTable(); }

// The reference build every test compares with: all variants, 2 threads.
const fs::path& ReferencePack() {
    static test::TempDir dir;
    static const bool built = [] {
        BuildOptions o;
        o.threads = 2;
        const BuildSummary s = BuildPack(test::PackData::Get().Root(), dir / "pack",
                                         test::PackData::Get().MakeRecipe(), Classes(), o);
        return s.complete;
    }();
    static const fs::path path = dir / "pack";
    EXPECT_TRUE(built);
    return path;
}

// Train ids of a voxel frame, written here independently of the builder.
std::vector<std::uint8_t> Train(const VoxelFrame& v) {
    std::vector<std::uint8_t> t(v.labels.size());
    for (std::size_t i = 0; i < t.size(); ++i)
        t[i] = v.invalid[i] ? 255 : Classes().EvalId(v.labels[i]);
    return t;
}

// A wiring test: each variant is the library function it names, applied to the right input (the
// functions themselves are checked against independent oracles elsewhere).
TEST(PackBuild, EveryVariantIsItsLibraryFunctionOnTheRightInput) {
    const Pack p = Pack::Open(ReferencePack());
    const Manifest& m = p.GetManifest();
    ASSERT_EQ(m.variants.size(), 9u);
    EXPECT_EQ(m.Variant("refined").NumFrames(), 10u);  // 5 frames each of 00 and 08
    EXPECT_EQ(m.Variant("asym-50").NumFrames(), 5u);   // train only
    EXPECT_EQ(m.Variant("asym-50").frames.count("08"), 0u);
    const GridSpec grid = test::PackTestGrid();
    const fs::path root = test::PackData::Get().Root();
    const io::KittiSequence seq = io::KittiSequence::Open(root / "sequences/00");
    fusion::FusionConfig fc;
    fc.grid = grid;
    fusion::FusionConfig moderate = fusion::TrailingPreset("moderate", fc);
    fusion::ScanStore store(seq, moderate);
    for (const int f : {0, 10, 20}) {
        const std::string name = io::FrameName(f);
        const VoxelFrame mild = io::ReadVoxelFrame(root / "sequences/00/voxels", name, grid);
        // trail-mild: the dataset's voxels/ as released.
        EXPECT_EQ(p.ReadFrame("trail-mild", "00", f).labels, Train(mild)) << f;
        // refined: occ::labels::Refine on the current scan.
        VoxelFrame r = mild;
        const auto scan = store.Get(f);
        labels::Refine(r, {scan.get()}, {fusion::AnchorTransform(seq.Pose(f), seq.Pose(f))}, grid,
                       Classes(), labels::RefineConfig{});
        const PackFrame refined = p.ReadFrame("refined", "00", f);
        EXPECT_EQ(refined.labels, Train(r)) << f;
        EXPECT_EQ(refined.invalid, r.invalid);
        // asym-*: the noise function on the refined labels, keyed by (seed, 0, frame).
        for (const auto& [name_v, eta] :
             {std::pair<std::string, double>{"asym-0", 0.0}, {"asym-70", 0.7}}) {
            std::vector<std::uint8_t> noisy = refined.labels;
            labels::ApplyAsymmetricNoise(noisy.data(), noisy.size(), eta, m.recipe.seed, 0, f);
            EXPECT_EQ(p.ReadFrame(name_v, "00", f).labels, noisy) << name_v << " " << f;
        }
        // trail-moderate / severe: the voxelizer with the preset.
        auto mod = fusion::VoxelizeFrame(seq, store, f, moderate, Classes());
        ASSERT_TRUE(mod);
        EXPECT_EQ(p.ReadFrame("trail-moderate", "00", f).labels, Train(mod->voxels)) << f;
        auto sev =
            fusion::VoxelizeFrame(seq, store, f, fusion::TrailingPreset("severe", fc), Classes());
        EXPECT_EQ(p.ReadFrame("trail-severe", "00", f).labels, Train(sev->voxels)) << f;
    }
    // Realised rates are recorded and near eta.
    const VariantEntry& a = m.Variant("asym-90");
    EXPECT_GT(a.noise.occupied, 1000);
    EXPECT_NEAR(a.noise.OccupiedRate(), 0.9, 0.03);
    EXPECT_EQ(m.Variant("asym-0").noise.occupied_flipped, 0);
}

// A pack frame's content is a format: these hashes freeze it. They were recorded from the build
// at commit 6cacda0, whose frames the tests above check against independent computations and
// tests/pack/noise_oracle.py checks against the documented RNG (PackTool.NoisyFramesMatchThe-
// NumpyOracle).
// A change to the synthetic data, the voxelizer, refinement, noise or the frame encoding shows
// here and must come with a new recipe or format version, not pass silently.
TEST(PackBuild, FrameContentIsPinned) {
    const Pack p = Pack::Open(ReferencePack());
    const std::map<std::string, std::string> want = {
        {"refined/00/0", "300a621ebb8d064db794c8cf792c1decaed880699bfda138643622a7d9c44473"},
        {"asym-50/00/10", "34aa0fe110cd72b2b4287653d02e784cf209ffa3da6706041ea9cc9b33f02beb"},
        {"trail-severe/00/20", "3230ded7e53570394c409a65e962349ef194645ee7ef4c8e534deab4f67fea09"},
        {"refined/08/5", "04786845669fffe77f690da85f8f27f256e4a22ac6c3f4f74c707a478ff16076"},
    };
    for (const auto& [key, hash] : want) {
        const std::string variant = key.substr(0, key.find('/'));
        const std::string seq = key.substr(variant.size() + 1, 2);
        const int frame = std::stoi(key.substr(variant.size() + 4));
        EXPECT_EQ(p.Entry(variant, seq, frame).content_sha256, hash) << key;
        EXPECT_EQ(ContentHash(p.ReadFrame(variant, seq, frame)), hash) << key;
    }
}

TEST(PackBuild, ByteIdenticalAcrossThreadsShardsAndResumption) {
    const auto want = test::Tree(ReferencePack());
    const fs::path root = test::PackData::Get().Root();
    const Recipe recipe = test::PackData::Get().MakeRecipe();
    test::TempDir dir;
    {  // one thread
        BuildOptions o;
        o.threads = 1;
        BuildPack(root, dir / "one", recipe, Classes(), o);
        EXPECT_EQ(test::Tree(dir / "one"), want);
    }
    {  // three shards into one directory; the last one writes the manifest
        for (int i = 0; i < 3; ++i) {
            BuildOptions o;
            o.shard_index = i;
            o.shard_count = 3;
            const BuildSummary s = BuildPack(root, dir / "shards", recipe, Classes(), o);
            EXPECT_EQ(s.complete, i == 2);
            EXPECT_EQ(fs::exists(dir / "shards/manifest.json"), i == 2);
        }
        EXPECT_EQ(test::Tree(dir / "shards"), want);
    }
    {  // a killed build: half the frames, a leftover temporary file, then the full build
        BuildOptions half;
        half.shard_count = 2;
        BuildPack(root, dir / "resumed", recipe, Classes(), half);
        // The leftover of a process that no longer runs, in OccNL's one temporary pattern.
        const std::string tmp = io::TempPathFor(dir / "resumed/refined/00/000005.occ").string();
        test::WriteRaw(tmp.substr(0, tmp.rfind('.') + 1) + "999999999", {1, 2, 3});
        const BuildSummary s = BuildPack(root, dir / "resumed", recipe, Classes());
        EXPECT_TRUE(s.complete);
        EXPECT_GT(s.reused, 0);
        EXPECT_GT(s.built, 0);
        EXPECT_EQ(test::Tree(dir / "resumed"), want);
    }
}

TEST(PackBuild, AScpnetRecipeRefinesWithTheReleasedRectification) {
    // refine: {mode: scpnet}: the refined variant is labels::RefineScpnet on the dataset's voxels.
    const fs::path root = test::PackData::Get().Root();
    Recipe recipe = test::PackData::Get().MakeRecipe();
    recipe.refine = labels::RefineConfig::Defaults(labels::RefineMode::kScpnet);
    test::TempDir dir;
    BuildOptions o;
    o.variants = {"refined"};
    o.sequences = {"00"};
    ASSERT_TRUE(BuildPack(root, dir / "p", recipe, Classes(), o).complete);
    const Pack p = Pack::Open(dir / "p");
    const io::KittiSequence seq = io::KittiSequence::Open(root / "sequences/00");
    std::size_t ignored = 0;
    for (const int f : {0, 10, 20}) {
        VoxelFrame r = io::ReadVoxelFrame(root / "sequences/00/voxels", io::FrameName(f),
                                          test::PackTestGrid());
        const VoxelFrame before = r;
        labels::RefineScpnet(r, seq, f, test::PackTestGrid(), Classes(), recipe.refine);
        EXPECT_EQ(p.ReadFrame("refined", "00", f).labels, Train(r)) << f;
        for (std::size_t v = 0; v < r.invalid.size(); ++v)
            ignored += r.invalid[v] != before.invalid[v] ? 1u : 0u;
    }
    EXPECT_GT(ignored, 0u);
}

TEST(PackBuild, AnotherRecipeInTheSameDirectoryIsRefused) {
    test::TempDir dir;
    const fs::path root = test::PackData::Get().Root();
    Recipe recipe = test::PackData::Get().MakeRecipe();
    BuildOptions o;
    o.variants = {"trail-mild"};
    BuildPack(root, dir / "p", recipe, Classes(), o);
    recipe.seed += 1;
    o.variants = {"trail-mild"};
    EXPECT_NE(test::ErrorOf([&] {
                  BuildPack(root, dir / "p", recipe, Classes(), o);
              }).find("holds a build of another recipe"),
              std::string::npos);
    EXPECT_NE(test::ErrorOf([&] {
                  Recipe r = test::PackData::Get().MakeRecipe();
                  r.train = {"03"};
                  BuildPack(root, dir / "q", r, Classes());
              }).find("sequences/03: missing"),
              std::string::npos);
}

TEST(PackVerify, DetectsEveryKindOfDamage) {
    test::TempDir dir;
    fs::copy(ReferencePack(), dir / "p", fs::copy_options::recursive);
    const fs::path p = dir / "p";
    EXPECT_TRUE(VerifyPack(p).problems.empty());
    const auto only = [&](const std::string& file, const std::string& what) {
        const VerifyReport r = VerifyPack(p);
        ASSERT_EQ(r.problems.size(), 1u)
            << (r.problems.empty() ? "" : r.problems[0].file + ": " + r.problems[0].what);
        EXPECT_EQ(r.problems[0].file, file);
        EXPECT_NE(r.problems[0].what.find(what), std::string::npos) << r.problems[0].what;
    };
    const std::string f = "asym-50/00/000010.occ";
    const std::vector<std::uint8_t> good = test::ReadRaw(p / f);
    fs::remove(p / f);  // missing
    only(f, "missing");
    std::vector<std::uint8_t> bad(good.begin(), good.end() - 7);  // truncated
    test::WriteRaw(p / f, bad);
    only(f, "truncated");
    bad = good;
    bad[bad.size() / 2] ^= 0x40;  // one flipped bit
    test::WriteRaw(p / f, bad);
    only(f, "corrupted");
    test::WriteRaw(p / f, good);
    test::WriteRaw(p / "asym-50/00/000011.occ", good);  // extra
    only("asym-50/00/000011.occ", "extra file");
    fs::remove(p / "asym-50/00/000011.occ");
    EXPECT_TRUE(VerifyPack(p).problems.empty());
    const std::string manifest = io::ReadText(p / "manifest.json");
    test::WriteText(p / "manifest.json",
                    manifest.substr(0, manifest.size() / 2));  // truncated manifest
    only("manifest.json", "malformed manifest");
    test::WriteText(p / "manifest.json", "");
    only("manifest.json", "malformed manifest");
    fs::remove(p / "manifest.json");
    only("manifest.json", "no manifest.json");
}

// The transitions each noisy variant records, against counts made here from the frames; the
// asymmetric matrices against the protocol's probabilities; the trailing ones' noise where the
// moving objects were.
TEST(PackTransitions, RecordedPerSplitTheyAddUpToTheClassCountsAndFollowTheProtocol) {
    const Pack p = Pack::Open(ReferencePack());
    const Manifest& m = p.GetManifest();
    constexpr std::size_t kIgnored = 20;
    int noisy = 0;
    for (const VariantEntry& v : m.variants) {
        if (v.spec.kind == VariantKind::kRefined) {
            EXPECT_TRUE(v.transitions.empty());
            continue;
        }
        ++noisy;
        // Only the train split: the recipe builds noisy labels for training.
        ASSERT_EQ(v.transitions.size(), 1u) << v.spec.name;
        ASSERT_EQ(v.transitions.count("train"), 1u) << v.spec.name;
        const TransitionCounts& t = v.transitions.at("train");
        // Counted here, voxel by voxel, and the class counts of both sides.
        std::int64_t want[21][21] = {};
        ClassCounts clean{}, noisy_counts{};
        for (const FrameEntry& f : v.frames.at("00")) {
            const PackFrame a = p.ReadFrame("refined", "00", f.frame);
            const PackFrame b = p.ReadFrame(v.spec.name, "00", f.frame);
            for (std::size_t i = 0; i < a.labels.size(); ++i) {
                const std::size_t x = a.labels[i] == 255 ? kIgnored : a.labels[i];
                const std::size_t y = b.labels[i] == 255 ? kIgnored : b.labels[i];
                ++want[x][y];
                ++clean[x];
                ++noisy_counts[y];
            }
        }
        for (std::size_t x = 0; x <= kIgnored; ++x)
            for (std::size_t y = 0; y <= kIgnored; ++y)
                ASSERT_EQ(t[x][y], want[x][y]) << v.spec.name << " " << x << " -> " << y;
        // Row sums (with the voxels ignored on the noisy side) are the clean class counts, column
        // sums (with those ignored on the clean side) the noisy class counts.
        for (std::size_t c = 0; c < kIgnored; ++c) {
            std::int64_t row = 0, col = 0;
            for (std::size_t k = 0; k < kIgnored; ++k) {
                row += t[c][k];
                col += t[k][c];
            }
            EXPECT_EQ(row + t[c][kIgnored], clean[c]) << v.spec.name << " class " << c;
            EXPECT_EQ(col + t[kIgnored][c], noisy_counts[c]) << v.spec.name << " class " << c;
            EXPECT_EQ(col + t[kIgnored][c], v.counts[c]) << v.spec.name << " class " << c;
        }
        if (v.spec.kind == VariantKind::kAsymmetric) {
            // Noise never touches an ignored voxel and never makes one.
            for (std::size_t c = 0; c < kIgnored; ++c) {
                EXPECT_EQ(t[c][kIgnored], 0) << v.spec.name;
                EXPECT_EQ(t[kIgnored][c], 0) << v.spec.name;
            }
            // Each cell against Binomial(n_row, p) of shared/spec/protocol.md: occupied y stays
            // with 1 - eta, else a uniform one of the 19 others (empty included); empty stays
            // with 1 - 1e-3 eta, else a uniform one of the 19 classes. Within 5 standard
            // deviations (+1 for rows of a few voxels); the RNG is fixed, so this cannot flake.
            const double eta = v.spec.rate;
            for (std::size_t c = 0; c < kIgnored; ++c) {
                std::int64_t n = 0;
                for (std::size_t k = 0; k < kIgnored; ++k) n += t[c][k];
                if (n == 0) continue;
                const double flip = c == 0 ? 1e-3 * eta : eta;
                for (std::size_t k = 0; k < kIgnored; ++k) {
                    const double prob = k == c ? 1 - flip : flip / 19.0;
                    const double mean = static_cast<double>(n) * prob;
                    const double sd = std::sqrt(mean * (1 - prob));
                    EXPECT_LE(std::fabs(static_cast<double>(t[c][k]) - mean), 5 * sd + 1)
                        << v.spec.name << ": " << c << " -> " << k << " (" << n << " voxels)";
                }
            }
            // Pooled over the occupied rows, the voxels that kept their class: Binomial(n, 1 -
            // eta), a bound tight enough to tell a draw that may return y itself (1 - eta +
            // eta / 20) apart.
            std::int64_t occupied = 0, kept = 0;
            for (std::size_t c = 1; c < kIgnored; ++c) {
                for (std::size_t k = 0; k < kIgnored; ++k) occupied += t[c][k];
                kept += t[c][c];
            }
            ASSERT_GT(occupied, 10000);
            const double n = static_cast<double>(occupied);
            EXPECT_LE(std::fabs(static_cast<double>(kept) - n * (1 - eta)),
                      5 * std::sqrt(n * eta * (1 - eta)) + 1)
                << v.spec.name << ": " << kept << " of " << occupied << " kept";
        } else {
            // Trailing: the clean classes mostly stay, and the largest change of an evaluated
            // voxel is empty -> a dynamic class (the trail of a moving object).
            std::int64_t best = 0;
            std::size_t bx = 0, by = 0;
            for (std::size_t x = 0; x < kIgnored; ++x)
                for (std::size_t y = 0; y < kIgnored; ++y)
                    if (x != y && t[x][y] > best) {
                        best = t[x][y];
                        bx = x;
                        by = y;
                    }
            EXPECT_EQ(bx, 0u) << v.spec.name << ": largest change " << bx << " -> " << by;
            EXPECT_TRUE(by >= 1 && by <= 8) << v.spec.name << ": empty -> " << by;
        }
    }
    EXPECT_EQ(noisy, 8);
    // The verifier checks the recorded matrices against the frames' class counts.
    test::TempDir dir;
    fs::copy(ReferencePack(), dir / "p", fs::copy_options::recursive);
    std::string text = io::ReadText(dir / "p" / "manifest.json");
    const std::size_t at = text.find("\"matrix\"");
    ASSERT_NE(at, std::string::npos);
    const std::size_t digit = text.find_first_of("123456789", at);
    text[digit] = text[digit] == '9' ? '8' : static_cast<char>(text[digit] + 1);
    test::WriteText(dir / "p" / "manifest.json", text);
    const VerifyReport r = VerifyPack(dir / "p");
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_NE(r.problems[0].what.find("transitions disagree"), std::string::npos)
        << r.problems[0].what;
}

TEST(PackFrameFile, DecodeRejectsBadHeadersAndValues) {
    const GridSpec g = test::PackTestGrid();
    PackFrame f;
    f.labels.assign(static_cast<std::size_t>(g.NumVoxels()), 0);
    f.invalid.assign(f.labels.size(), 0);
    f.labels[5] = 7;
    f.labels[6] = 255;
    f.invalid[6] = 1;
    const std::vector<std::uint8_t> bytes = EncodeFrame(f, g, 3);
    const PackFrame back = DecodeFrame(bytes, g, "x.occ");
    EXPECT_EQ(back.labels, f.labels);
    EXPECT_EQ(back.invalid, f.invalid);
    std::vector<std::uint8_t> b = bytes;
    b[0] = 'X';
    EXPECT_NE(
        test::ErrorOf([&] { DecodeFrame(b, g, "x.occ"); }).find("x.occ: not an OccNL pack frame"),
        std::string::npos);
    b = bytes;
    b[8] = 2;
    EXPECT_NE(test::ErrorOf([&] { DecodeFrame(b, g, "x.occ"); }).find("format version 2"),
              std::string::npos);
    GridSpec other = g;
    other.dims[2] = 8;
    EXPECT_NE(test::ErrorOf([&] { DecodeFrame(bytes, other, "x.occ"); }).find("grid dims"),
              std::string::npos);
    PackFrame wrong = f;
    wrong.labels[9] = 40;
    EXPECT_NE(test::ErrorOf([&] { EncodeFrame(wrong, g, 3); }).find("label 40"), std::string::npos);
    wrong = f;
    wrong.invalid[5] = 1;  // invalid but labelled 7
    EXPECT_NE(test::ErrorOf([&] { EncodeFrame(wrong, g, 3); }).find("must be 255"),
              std::string::npos);
}

TEST(PackExport, RoundTripsThroughTheSemanticKittiLayout) {
    const Pack p = Pack::Open(ReferencePack());
    test::TempDir out;
    const int n =
        ExportSemanticKitti(p, "asym-90", out.path(), Classes(), test::PackData::Get().Root());
    EXPECT_EQ(n, 5);
    const fs::path dir = out / "sequences/00/voxels";
    EXPECT_EQ(io::GridOfVoxelDir(dir), test::PackTestGrid());
    for (const int f : {0, 15}) {
        const VoxelFrame v = io::ReadVoxelFrame(dir, io::FrameName(f), test::PackTestGrid());
        EXPECT_EQ(Train(v), p.ReadFrame("asym-90", "00", f).labels);
        // The input occupancy came from the dataset.
        EXPECT_EQ(test::ReadRaw(dir / (io::FrameName(f) + ".bin")),
                  test::ReadRaw(test::PackData::Get().Root() / "sequences/00/voxels" /
                                (io::FrameName(f) + ".bin")));
    }
}

// A loader that reads only .label (SCPNet's SemKITTI_sk_multiscan) maps raw ids through the
// completion LUT, re-derived here from its rule: learning_map, then every raw id mapped to 0 but
// raw 0 itself becomes 255. With the scpnet layout it sees exactly the pack's labels, ignored
// voxels included; with the default layout it sees those as empty (it does not read .invalid).
TEST(PackExport, TheScpnetLayoutKeepsIgnoredVoxelsIgnoredForALabelOnlyLoader) {
    const Pack p = Pack::Open(ReferencePack());
    std::vector<std::uint8_t> lut(65536);
    for (std::size_t raw = 0; raw < lut.size(); ++raw) {
        const std::uint8_t t = Classes().TrainId(static_cast<std::uint16_t>(raw));
        lut[raw] = raw != 0 && t == 0 ? 255 : t;
    }
    const auto label_only = [&](const fs::path& root, int f) {
        const std::vector<std::uint16_t> raw = io::ReadVoxelLabels(
            root / "sequences/00/voxels" / (io::FrameName(f) + ".label"), test::PackTestGrid());
        std::vector<std::uint8_t> t(raw.size());
        for (std::size_t i = 0; i < t.size(); ++i) t[i] = lut[raw[i]];
        return t;
    };
    test::TempDir out;
    ExportSemanticKitti(p, "asym-90", out / "scpnet", Classes(), {}, {"00"}, false,
                        ExportLayout::kScpnet);
    ExportSemanticKitti(p, "asym-90", out / "default", Classes(), {}, {"00"});
    for (const int f : {0, 15}) {
        const std::vector<std::uint8_t> want = p.ReadFrame("asym-90", "00", f).labels;
        const long long ignored = std::count(want.begin(), want.end(), std::uint8_t{255});
        ASSERT_GT(ignored, 0);
        EXPECT_EQ(label_only(out / "scpnet", f), want) << f;
        const std::vector<std::uint8_t> seen = label_only(out / "default", f);
        long long empty_instead = 0;
        for (std::size_t i = 0; i < want.size(); ++i)
            empty_instead += want[i] == 255 && seen[i] == 0 ? 1 : 0;
        EXPECT_EQ(empty_instead, ignored) << f;
        // Loaders that read .invalid see the same labels from both.
        const VoxelFrame v =
            io::ReadVoxelFrame(out / "scpnet/sequences/00/voxels", io::FrameName(f),
                               test::PackTestGrid(), {"bin", "occluded"});
        EXPECT_EQ(Train(v), want) << f;
    }
    EXPECT_NE(test::ErrorOf([] {
                  ParseExportLayout("monoscene");
              }).find("expected semantickitti or scpnet"),
              std::string::npos);
}

TEST(PackEval, ScoresAgainstThePacksRefinedLabels) {
    const Pack p = Pack::Open(ReferencePack());
    test::TempDir out;
    // The refined valid labels, exported as a submission, score 1 on every class they contain.
    ExportSemanticKitti(p, "refined", out / "export", Classes(), {}, {"08"});
    fs::create_directories(out / "pred/sequences/08");
    fs::rename(out / "export/sequences/08/voxels", out / "pred/sequences/08/predictions");
    const auto gt = OpenPackGroundTruth(ReferencePack(), {"08"});
    EXPECT_EQ(gt->Frames().size(), 5u);
    const eval::EvalReport r = eval::Evaluate(*gt, out / "pred", Classes());
    EXPECT_EQ(r.scores.iou_completion, 1.0);
    for (int c = 1; c < 20; ++c) {
        const eval::ClassScore& s = r.scores.classes[static_cast<std::size_t>(c)];
        EXPECT_EQ(s.fp + s.fn, 0u) << c;
    }
    EXPECT_NE(test::ErrorOf([&] {
                  OpenPackGroundTruth(ReferencePack(), {"08"}, "asym-50");
              }).find("no frames of sequence 08"),
              std::string::npos);
}

TEST(PackDiff, TransitionsMatchTheRecordedFlips) {
    const Pack p = Pack::Open(ReferencePack());
    const Transition t = DiffVariants(p, "refined", p, "asym-50");
    EXPECT_EQ(t.frames, 5);
    EXPECT_EQ(t.only_a, 5);  // the valid frames have no noisy variant
    const labels::NoiseStats& n = p.GetManifest().Variant("asym-50").noise;
    std::int64_t occ_changed = 0, empty_changed = 0;
    for (std::size_t x = 0; x < 21; ++x) {
        for (std::size_t y = 0; y < 21; ++y) {
            if (x == y) continue;
            if (x == 0)
                empty_changed += t.counts[x][y];
            else if (x < 20)
                occ_changed += t.counts[x][y];
            if (x == 20 || y == 20) {
                EXPECT_EQ(t.counts[x][y], 0) << "ignored voxels never change";
            }
        }
    }
    EXPECT_EQ(occ_changed, n.occupied_flipped);
    EXPECT_EQ(empty_changed, n.empty_flipped);
    EXPECT_EQ(ParseVariantRef(ReferencePack().string() + "/asym-50").second, "asym-50");
    EXPECT_EQ(ParseVariantRef("/x/p:refined").second, "refined");
}

TEST(Recipe, BadRecipesNameTheProblem) {
    test::TempDir d;
    const std::string base =
        io::ReadText(std::string(OCCNL_SOURCE_DIR_FOR_TESTS) + "/benchmark/packs/occnl-v1.yaml");
    const auto error_of = [&](const std::string& from, const std::string& to) {
        std::string text = base;
        const auto at = text.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        text.replace(at, from.size(), to);
        test::WriteText(d / "r.yaml", text);
        return test::ErrorOf([&] { LoadRecipe(d / "r.yaml"); });
    };
    EXPECT_NE(error_of("rate: 0.5,", "rate: 1.5,").find("rate must be in [0, 1]"),
              std::string::npos);
    EXPECT_NE(error_of("preset: moderate", "preset: extreme").find("unknown trailing preset"),
              std::string::npos);
    EXPECT_NE(error_of("seed:", "sed:").find("unknown key 'sed'"), std::string::npos);
    EXPECT_NE(error_of("name: asym-20", "name: asym-0").find("listed twice"), std::string::npos);
    // #33 case 12: a variant named ../../victim-data wrote frames outside OUT. A name that
    // becomes a folder is one plain path component.
    for (const std::string bad : {"../../victim-data", "a/b", "..", ".hidden", "\"a\\nb\""}) {
        EXPECT_NE(error_of("name: asym-20", "name: " + bad).find(": variants.name: '"),
                  std::string::npos)
            << bad;
        EXPECT_NE(
            error_of("name: asym-20", "name: " + bad).find("' cannot name a folder (use 1-64"),
            std::string::npos)
            << bad;
    }
    EXPECT_NE(error_of("name: occnl", "name: ../up").find(": name: '../up' cannot name a folder"),
              std::string::npos);
    EXPECT_NE(
        error_of("kind: refined", "kind: clean").find("is not refined | asymmetric | trailing"),
        std::string::npos);
    EXPECT_EQ(ParseShard("1/4"), (std::pair<int, int>{1, 4}));
    EXPECT_NE(test::ErrorOf([] { ParseShard("4/4"); }), "");
    EXPECT_NE(test::ErrorOf([] { ParseShard("x"); }), "");
}

}  // namespace
}  // namespace occ::pack
