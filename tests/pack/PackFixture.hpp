#pragma once

// A small synthetic SemanticKITTI tree for the pack tests, built once per test program: sequences
// 00 (train) and 08 (valid) of the `tiny` preset, 21 scans each, with voxels/ made by the official
// voxelizer on a reduced grid (128 x 128 x 16 at 0.4 m, recorded in voxelize.json), and the
// occnl-v1 recipe on that grid and those sequences.
#include <memory>

#include "TestUtil.hpp"
#include "occ/fusion/Voxelizer.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/pack/Recipe.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace occ::test {

inline GridSpec PackTestGrid() {
    GridSpec g;
    g.voxel_size = 0.4f;
    g.dims = {128, 128, 16};
    return g;
}

class PackData {
  public:
    static const PackData& Get() {
        static const std::unique_ptr<PackData> data(new PackData());
        return *data;
    }
    fs::path Root() const { return dir_.path() / "kitti"; }
    pack::Recipe MakeRecipe() const {
        pack::Recipe r = pack::LoadRecipe(std::string(OCCNL_SOURCE_DIR_FOR_TESTS) +
                                          "/benchmark/packs/occnl-v1.yaml");
        r.grid = PackTestGrid();
        r.train = {"00"};
        r.valid = {"08"};
        return r;
    }

  private:
    PackData() {
        for (const auto& [seq, seed] :
             {std::pair<std::string, std::uint64_t>{"00", 1}, {"08", 8}}) {
            const synth::Scenario sc(synth::LoadSynthPreset("tiny"), seed, 21);
            synth::SynthWriteOptions o;
            o.sequence = seq;
            synth::WriteSyntheticSequence(Root(), sc, o);
            const io::KittiSequence s = io::KittiSequence::Open(Root() / "sequences" / seq);
            fusion::FusionConfig fc;
            fc.grid = PackTestGrid();
            fusion::VoxelizeSequence(s, Root() / "sequences" / seq / "voxels", fc,
                                     io::DefaultClassTable());
        }
    }
    TempDir dir_;
};

/// Every regular file under dir, relative path -> bytes.
// The occnl-v1 recipe on the test grid and sequences, as a file for the command line.
inline std::string RecipeFile(const fs::path& dir) {
    std::string text =
        io::ReadText(std::string(OCCNL_SOURCE_DIR_FOR_TESTS) + "/benchmark/packs/occnl-v1.yaml");
    const auto replace = [&](const std::string& from, const std::string& to) {
        const auto at = text.find(from);
        if (at == std::string::npos) throw std::logic_error("recipe: no " + from);
        text.replace(at, from.size(), to);
    };
    replace("voxel_size: 0.2", "voxel_size: 0.4");
    replace("dims: [256, 256, 32]", "dims: [128, 128, 16]");
    replace("train: [0, 1, 2, 3, 4, 5, 6, 7, 9, 10]", "train: [0]");
    const fs::path path = dir / "recipe.yaml";
    test::WriteText(path, text);
    return path.string();
}

/// Every file of a pack directory with its bytes, but the build journal (journal/HOST.PID.log:
/// which process wrote which frame, named by process, so it differs between equal builds).
inline std::map<std::string, std::vector<std::uint8_t>> Tree(const fs::path& dir) {
    std::map<std::string, std::vector<std::uint8_t>> out;
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
        const std::string rel = fs::relative(e.path(), dir).generic_string();
        if (e.is_regular_file() && rel.rfind("journal/", 0) != 0) out[rel] = ReadRaw(e.path());
    }
    return out;
}

}  // namespace occ::test
