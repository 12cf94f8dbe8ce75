#include "occ/io/VoxelIo.hpp"

#include <algorithm>

#include "common/GridJson.hpp"
#include "occ/core/BitPack.hpp"
#include "occ/core/ClassTable.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/OutputDir.hpp"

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

namespace {

// The record of an OccNL output in `dir`, parsed; null when there is none.
std::pair<fs::path, nlohmann::json> ReadRecord(const fs::path& dir) {
    const OutputKind* kind = RecordedKind(dir);
    if (kind == nullptr) return {};
    const fs::path manifest = dir / kind->record;
    try {
        return {manifest, nlohmann::json::parse(ReadText(manifest))};
    } catch (const nlohmann::json::exception& e) {
        Fail(ShortPath(manifest), ": not valid JSON (", e.what(), ")");
    }
}

}  // namespace

GridSpec GridOfVoxelDir(const fs::path& dir) {
    const auto [manifest, j] = ReadRecord(dir);
    if (j.is_null()) return GridSpec::SemanticKitti();
    if (!j.contains("grid")) Fail(ShortPath(manifest), ": no \"grid\" entry");
    return detail::GridFromJson(j.at("grid"), ShortPath(manifest));
}

std::optional<VoxelDirRecord> ReadVoxelDirRecord(const fs::path& dir) {
    const auto [manifest, j] = ReadRecord(dir);
    if (j.is_null()) return std::nullopt;
    VoxelDirRecord r;
    r.file = manifest;
    try {
        r.sequence_id = j.value("sequence_id", std::string());
        if (j.contains("frames_written")) {
            r.frames = j.at("frames_written").get<std::vector<int>>();
            r.lists_frames = true;
        } else if (j.contains("frames") && j.at("frames").is_array()) {
            for (const nlohmann::json& f : j.at("frames"))
                r.frames.push_back(f.is_object() ? f.at("frame").get<int>() : f.get<int>());
            r.lists_frames = true;
        }
    } catch (const nlohmann::json::exception& e) {
        Fail(ShortPath(manifest), ": malformed (", e.what(), ")");
    }
    return r;
}

VoxelDir ListVoxelDir(const fs::path& dir) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) Fail(dir.string(), ": not a directory");
    const fs::path named = dir.filename().empty() ? dir.parent_path() : dir;
    if (const std::optional<TempOwner> owner = ParseTempName(named.filename().string())) {
        Fail(dir.string(), ": unfinished output of an interrupted occnl run (process ", owner->pid,
             "); run that command again");
    }
    VoxelDir d{GridOfVoxelDir(dir), ListFrames(dir, ".label")};
    if (d.frames.empty()) Fail(dir.string(), ": no NNNNNN.label voxel files");
    // An OccNL output is whole as its record lists it: a directory changed since (frames added or
    // removed, a half-copied set) is refused instead of being read as a smaller or mixed set.
    if (const std::optional<VoxelDirRecord> rec = ReadVoxelDirRecord(dir);
        rec && rec->lists_frames) {
        std::vector<int> recorded = rec->frames;
        std::sort(recorded.begin(), recorded.end());
        if (recorded != d.frames) {
            std::vector<int> missing, extra;
            std::set_difference(recorded.begin(), recorded.end(), d.frames.begin(), d.frames.end(),
                                std::back_inserter(missing));
            std::set_difference(d.frames.begin(), d.frames.end(), recorded.begin(), recorded.end(),
                                std::back_inserter(extra));
            Fail(ShortPath(rec->file), ": lists ", recorded.size(),
                 " frames but the directory holds ", d.frames.size(), " (",
                 missing.empty() ? Str("frame ", FrameName(extra.front()), " is not in the record")
                                 : Str("frame ", FrameName(missing.front()), " is missing"),
                 "); the directory was changed after it was written");
        }
        for (const int f : d.frames) {
            const fs::path companion = dir / (FrameName(f) + ".invalid");
            std::error_code missing_ec;
            if (!fs::exists(companion, missing_ec))
                Fail(ShortPath(companion), ": missing; frame ", FrameName(f),
                     " of this directory is incomplete");
        }
    }
    return d;
}

void CheckVoxelsOfSequence(const fs::path& voxel_dir, const KittiSequence& seq) {
    if (const std::optional<VoxelDirRecord> rec = ReadVoxelDirRecord(voxel_dir)) {
        if (!rec->sequence_id.empty() && rec->sequence_id != seq.Identity())
            Fail(voxel_dir.string(), ": made from another sequence (", rec->sequence_id, ", says ",
                 ShortPath(rec->file, 1), "), not from ", seq.Dir().string(), " (", seq.Identity(),
                 "); give the sequence the voxels were made from");
        return;
    }
    // The dataset's own voxels/: the sequence directory it sits in.
    const fs::path dir = voxel_dir.filename().empty() ? voxel_dir.parent_path() : voxel_dir;
    std::error_code ec;
    const fs::path owner = ResolvedPath(dir).parent_path();
    const fs::path given = ResolvedPath(seq.Dir());
    if (owner != given && fs::exists(owner / "poses.txt", ec) &&
        fs::is_directory(owner / "velodyne", ec))
        Fail(voxel_dir.string(), ": belongs to the sequence ", owner.string(), ", not to ",
             seq.Dir().string(), "; give the sequence the voxels were made from");
}

}  // namespace occ::io
