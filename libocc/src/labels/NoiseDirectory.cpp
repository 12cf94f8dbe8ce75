#include "occ/labels/NoiseDirectory.hpp"

#include <nlohmann/json.hpp>

#include "common/GridJson.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/labels/TrainIds.hpp"

namespace occ::labels {

namespace fs = std::filesystem;

NoiseRun NoiseVoxelDirectory(const fs::path& voxel_dir, const fs::path& out_dir, double eta,
                             std::uint64_t seed, int sequence, const ClassTable& classes) {
    const auto [grid, frames] = io::ListVoxelDir(voxel_dir);
    const std::optional<io::VoxelDirRecord> source = io::ReadVoxelDirRecord(voxel_dir);
    io::MakeDirectories(out_dir);
    NoiseRun run;
    nlohmann::json per_frame = nlohmann::json::array();
    for (const int f : frames) {
        const std::string name = io::FrameName(f);
        const fs::path label_path = voxel_dir / (name + ".label");
        std::vector<std::uint16_t> raw = io::ReadVoxelLabels(label_path, grid, &classes);
        const std::vector<std::uint8_t> invalid =
            io::ReadVoxelBits(voxel_dir / (name + ".invalid"), grid);
        std::vector<std::uint8_t> train = TrainIds(raw, invalid, classes);
        const std::vector<std::uint8_t> clean = train;
        const NoiseStats s =
            ApplyAsymmetricNoise(train.data(), train.size(), eta, seed, sequence, f);
        for (std::size_t v = 0; v < raw.size(); ++v) {
            if (train[v] != clean[v]) raw[v] = classes.RawOfTrain(train[v]);
        }
        io::WriteVoxelLabels(out_dir / (name + ".label"), raw, grid);
        for (const char* ext : {".invalid", ".bin", ".occluded"}) {
            const fs::path src = voxel_dir / (name + ext);
            std::error_code ec;
            if (fs::exists(src, ec)) io::WriteAtomic(out_dir / (name + ext), io::ReadBytes(src));
        }
        run.frames.emplace_back(f, s);
        run.total.Merge(s);
        per_frame.push_back({{"frame", f},
                             {"occupied", s.occupied},
                             {"occupied_flipped", s.occupied_flipped},
                             {"empty", s.empty},
                             {"empty_flipped", s.empty_flipped}});
    }
    const nlohmann::json report = {{"tool", ToolString("occnl")},
                                   {"voxels", voxel_dir.string()},
                                   {"sequence_id", source ? source->sequence_id : std::string()},
                                   {"rate", eta},
                                   {"seed", seed},
                                   {"sequence", sequence},
                                   {"rng", kNoiseRngName},
                                   {"grid", detail::GridToJson(grid)},
                                   {"realised_occupied_rate", run.total.OccupiedRate()},
                                   {"realised_empty_rate", run.total.EmptyRate()},
                                   {"occupied", run.total.occupied},
                                   {"occupied_flipped", run.total.occupied_flipped},
                                   {"empty", run.total.empty},
                                   {"empty_flipped", run.total.empty_flipped},
                                   {"frames", per_frame}};
    io::WriteAtomic(out_dir / "noise.json", report.dump(2) + "\n");
    return run;
}

}  // namespace occ::labels
