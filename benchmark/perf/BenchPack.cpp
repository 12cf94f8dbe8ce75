// bench_pack: noise plus compression of full-size frames (256 x 256 x 32) on 1 and 2 threads, the
// size of a pack frame against the raw SemanticKITTI .label (4 MiB), and a baseline measured in the
// same run: serialising the same frame as the raw .label + .invalid files would be.
//   bench_pack [--frames 64] [--voxels DIR]   (DIR: SemanticKITTI voxel frames to use instead of
//                                              generated street frames)
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <string>

#include "BenchTimer.hpp"
#include "StreetFrames.hpp"
#include "occ/core/BitPack.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/labels/Noise.hpp"
#include "occ/pack/FrameFile.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
    int frames = 64;
    std::string voxels;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (std::strcmp(argv[i], "--frames") == 0) frames = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--voxels") == 0) voxels = argv[i + 1];
    }
    const occ::ClassTable& classes = occ::io::DefaultClassTable();
    occ::GridSpec grid = occ::GridSpec::SemanticKitti();
    std::vector<occ::pack::PackFrame> clean;
    if (voxels.empty()) {
        std::vector<std::uint16_t> gt, pred;
        std::vector<std::uint8_t> invalid;
        for (int f = 0; f < frames; ++f) {
            occ::bench::MakeStreetFrame(f, grid, gt, invalid, pred);
            occ::pack::PackFrame p;
            p.invalid = invalid;
            p.labels.resize(gt.size());
            for (std::size_t v = 0; v < gt.size(); ++v)
                p.labels[v] = invalid[v] ? 255 : classes.EvalId(gt[v]);
            clean.push_back(std::move(p));
        }
    } else {
        grid = occ::io::GridOfVoxelDir(voxels);
        for (const int f : occ::io::ListFrames(voxels, ".label")) {
            if (static_cast<int>(clean.size()) == frames) break;
            const occ::VoxelFrame v =
                occ::io::ReadVoxelFrame(voxels, occ::io::FrameName(f), grid, {"bin", "occluded"});
            occ::pack::PackFrame p;
            p.invalid = v.invalid;
            p.labels.resize(v.labels.size());
            for (std::size_t i = 0; i < v.labels.size(); ++i)
                p.labels[i] = v.invalid[i] ? 255 : classes.EvalId(v.labels[i]);
            clean.push_back(std::move(p));
        }
        frames = static_cast<int>(clean.size());
    }
    const auto n = static_cast<std::size_t>(grid.NumVoxels());
    std::atomic<std::uint64_t> bytes{0};
    const auto noise_and_pack = [&](double eta, int threads, bool compress) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                  static_cast<std::size_t>(threads));
        bytes = 0;
        return occ::bench::MedianSeconds(3, [&] {
            tbb::parallel_for(0, frames, [&](int f) {
                occ::pack::PackFrame p = clean[static_cast<std::size_t>(f)];
                occ::labels::ApplyAsymmetricNoise(p.labels.data(), n, eta, 1, 0, f);
                if (compress) bytes += occ::pack::EncodeFrame(p, grid, 3).size();
            });
        });
    };
    const auto baseline = [&](int threads) {
        // What the raw format costs: uint16 raw ids (learning_map_inv) and the packed invalid bits.
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                  static_cast<std::size_t>(threads));
        return occ::bench::MedianSeconds(3, [&] {
            tbb::parallel_for(0, frames, [&](int f) {
                const occ::pack::PackFrame& p = clean[static_cast<std::size_t>(f)];
                std::vector<std::uint16_t> raw(n);
                for (std::size_t v = 0; v < n; ++v)
                    raw[v] = p.labels[v] == 255 ? 0 : classes.RawOfTrain(p.labels[v]);
                const std::vector<std::uint8_t> packed = occ::PackBits(p.invalid);
                bytes += raw.size() * 2 + packed.size();
            });
        });
    };
    std::printf("%d frames of %s (%s)\n", frames, grid.Describe().c_str(),
                voxels.empty() ? "generated street frames" : voxels.c_str());
    const double raw_1 = baseline(1) / frames;
    const double noise_1 = noise_and_pack(0.5, 1, false) / frames;
    const double both_1 = noise_and_pack(0.5, 1, true) / frames;
    const double both_2 = noise_and_pack(0.5, 2, true) / frames;
    std::printf("baseline: raw .label + .invalid serialisation, 1 thread: %6.2f ms/frame\n",
                1e3 * raw_1);
    std::printf("noise (eta 0.5) alone, 1 thread:                 %6.2f ms/frame\n", 1e3 * noise_1);
    std::printf(
        "noise + zstd pack frame, 1 thread:               %6.2f ms/frame  %6.1f frames/s  %.2fx "
        "the baseline's time\n",
        1e3 * both_1, 1.0 / both_1, both_1 / raw_1);
    std::printf("noise + zstd pack frame, 2 threads:              %6.2f ms/frame  %6.1f frames/s\n",
                1e3 * both_2, 1.0 / both_2);
    const double raw_label = 2.0 * static_cast<double>(n);
    for (const double eta : {0.0, 0.5, 0.9}) {
        noise_and_pack(eta, 2, true);
        const double per =
            static_cast<double>(bytes.load()) / 3.0 / frames;  // MedianSeconds ran 3 times
        std::printf(
            "pack frame at eta %.1f: %8.1f KiB/frame = %5.2f %% of the raw .label (%.0f KiB), "
            "%.0fx smaller\n",
            eta, per / 1024.0, 100.0 * per / raw_label, raw_label / 1024.0, raw_label / per);
    }
    return 0;
}
