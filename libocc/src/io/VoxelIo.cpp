#include "occ/io/VoxelIo.hpp"

#include <algorithm>

#include "common/GridJson.hpp"
#include "occ/core/BitPack.hpp"
#include "occ/core/ClassTable.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"

namespace occ::io {

namespace {

void CheckCount(const fs::path& path, std::size_t got, std::size_t want, const GridSpec& grid) {
    if (got != want) {
        Fail(ShortPath(path), ": ", got, " voxels but the grid ", grid.Describe(), " has ", want);
    }
}

}  // namespace

std::vector<std::uint8_t> ReadVoxelBits(const fs::path& path, const GridSpec& grid) {
    const std::vector<std::uint8_t> packed = ReadArray<std::uint8_t>(path, 1, "packed bits");
    if (packed.size() != grid.PackedBytes()) {
        Fail(ShortPath(path), ": ", packed.size(), " bytes, expected ", grid.PackedBytes(),
             " (1 bit per voxel of ", grid.Describe(), ")");
    }
    return UnpackBits(packed, static_cast<std::size_t>(grid.NumVoxels()));
}

void WriteVoxelBits(const fs::path& path, const std::vector<std::uint8_t>& bits,
                    const GridSpec& grid) {
    CheckCount(path, bits.size(), static_cast<std::size_t>(grid.NumVoxels()), grid);
    WriteAtomic(path, PackBits(bits));
}

std::vector<std::uint16_t> ReadVoxelLabels(const fs::path& path, const GridSpec& grid,
                                           const ClassTable* classes) {
    std::vector<std::uint16_t> labels = ReadArray<std::uint16_t>(path, 1, "uint16 per voxel");
    CheckCount(path, labels.size(), static_cast<std::size_t>(grid.NumVoxels()), grid);
    if (classes != nullptr) CheckVoxelLabels(labels, *classes, path, grid);
    return labels;
}

void CheckVoxelLabels(const std::vector<std::uint16_t>& labels, const ClassTable& classes,
                      const fs::path& path, const GridSpec& grid) {
    const auto bad = std::find_if(labels.begin(), labels.end(),
                                  [&](std::uint16_t v) { return !classes.IsKnown(v); });
    if (bad != labels.end()) {
        const auto n = bad - labels.begin();
        const VoxelIndex v = grid.Unravel(n);
        Fail(ShortPath(path), ": voxel ", n, " (", v[0], ",", v[1], ",", v[2],
             ") has unknown raw id ", *bad);
    }
}

void WriteVoxelLabels(const fs::path& path, const std::vector<std::uint16_t>& labels,
                      const GridSpec& grid) {
    CheckCount(path, labels.size(), static_cast<std::size_t>(grid.NumVoxels()), grid);
    WriteAtomic(path, labels.data(), labels.size() * sizeof(std::uint16_t));
}

VoxelFrame ReadVoxelFrame(const fs::path& dir, const std::string& name, const GridSpec& grid,
                          const std::vector<std::string>& skip) {
    const auto wanted = [&](const char* ext) {
        return std::find(skip.begin(), skip.end(), ext) == skip.end();
    };
    VoxelFrame frame;
    if (wanted("bin")) frame.input = ReadVoxelBits(dir / (name + ".bin"), grid);
    if (wanted("label")) frame.labels = ReadVoxelLabels(dir / (name + ".label"), grid);
    if (wanted("invalid")) frame.invalid = ReadVoxelBits(dir / (name + ".invalid"), grid);
    if (wanted("occluded")) frame.occluded = ReadVoxelBits(dir / (name + ".occluded"), grid);
    return frame;
}

void WriteVoxelFrame(const fs::path& dir, const std::string& name, const VoxelFrame& frame,
                     const GridSpec& grid) {
    WriteVoxelBits(dir / (name + ".bin"), frame.input, grid);
    WriteVoxelLabels(dir / (name + ".label"), frame.labels, grid);
    WriteVoxelBits(dir / (name + ".invalid"), frame.invalid, grid);
    WriteVoxelBits(dir / (name + ".occluded"), frame.occluded, grid);
}

GridSpec GridOfVoxelDir(const fs::path& dir) {
    for (const char* name : {"voxelize.json", "refine.json", "export.json"}) {
        const fs::path manifest = dir / name;
        std::error_code ec;
        if (!fs::exists(manifest, ec)) continue;
        nlohmann::json j;
        try {
            j = nlohmann::json::parse(ReadText(manifest));
        } catch (const nlohmann::json::exception& e) {
            Fail(ShortPath(manifest), ": not valid JSON (", e.what(), ")");
        }
        if (!j.contains("grid")) Fail(ShortPath(manifest), ": no \"grid\" entry");
        return detail::GridFromJson(j.at("grid"), ShortPath(manifest));
    }
    return GridSpec::SemanticKitti();
}

VoxelDir ListVoxelDir(const fs::path& dir) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) Fail(dir.string(), ": not a directory");
    VoxelDir d{GridOfVoxelDir(dir), ListFrames(dir, ".label")};
    if (d.frames.empty()) Fail(dir.string(), ": no NNNNNN.label voxel files");
    return d;
}

}  // namespace occ::io
