// bench_camera_loader: frames per second of the camera data path (CameraData.hpp) on this
// machine's cores, stage by stage: PNG decode alone (the reference, measured in the same run),
// then decode + ProtoOcc's augmentation (resize, crop, flip, rotation as one bilinear warp to
// 384 x 1280), then the whole sample (also the LiDAR depth targets from the frame's scan and the
// normalised tensor). A ProtoOcc step consumes about 4 frames per second on one GPU.
//   bench_camera_loader [--input ROOT --sequence XX] [--frames 12] [--passes 3]
// Without --input it writes a synthetic sequence (dense-traffic preset, 1241 x 376 images) first.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "BenchTimer.hpp"
#include "CameraData.hpp"
#include "occ/camera/Augment.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/Png.hpp"
#include "occ/synth/Scenario.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace {

namespace fs = std::filesystem;
using occ::train::CameraDataConfig;

enum class Stage { kDecode, kAugment, kSample };

double Work(const occ::io::KittiSequence& seq, int frame, Stage stage, const CameraDataConfig& c,
            std::uint64_t key) {
    const occ::io::RgbImage photo = occ::io::ReadRgbPng(seq.ImagePath(frame));
    if (stage == Stage::kDecode) return photo.rgb[0];
    const occ::camera::ImageAug aug =
        occ::camera::SampleImageAug(c.image, photo.width, photo.height, true, key);
    const occ::io::RgbImage warped =
        occ::camera::WarpImage(photo, aug, c.image.width, c.image.height);
    if (stage == Stage::kAugment) return warped.rgb[0];
    const occ::camera::Pinhole cam(seq.P2(), seq.GetCalib().Tr(), photo.width, photo.height);
    const auto depth = occ::camera::DepthTargets(seq.LoadScan(frame), cam, aug, c.image.width,
                                                 c.image.height, c.depth);
    const torch::Tensor t = occ::train::NormaliseImage(warped, c);
    return t[0][0][0].item<float>() + depth[0];
}

// Seconds for every frame once, on `threads` threads (frames dealt round-robin).
double Pass(const occ::io::KittiSequence& seq, const std::vector<int>& frames, Stage stage,
            const CameraDataConfig& c, int threads) {
    return occ::bench::MedianSeconds(1, [&] {
        std::vector<std::thread> pool;
        for (int t = 0; t < threads; ++t) {
            pool.emplace_back([&, t] {
                for (std::size_t i = static_cast<std::size_t>(t); i < frames.size();
                     i += static_cast<std::size_t>(threads))
                    Work(seq, frames[i], stage, c, i);
            });
        }
        for (std::thread& th : pool) th.join();
    });
}

}  // namespace

int main(int argc, char** argv) {
    std::string input, sequence = "00";
    int frames = 12, passes = 3;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (std::strcmp(argv[i], "--input") == 0) input = argv[i + 1];
        if (std::strcmp(argv[i], "--sequence") == 0) sequence = argv[i + 1];
        if (std::strcmp(argv[i], "--frames") == 0) frames = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--passes") == 0) passes = std::stoi(argv[i + 1]);
    }
    torch::set_num_threads(1);
    fs::path tmp;
    if (input.empty()) {
        tmp = fs::temp_directory_path() / ("occnl-bench-camera-" + std::to_string(::getpid()));
        const occ::synth::Scenario sc(occ::synth::LoadSynthPreset("dense-traffic"), 1, frames);
        occ::synth::WriteSyntheticSequence(tmp, sc, {});
        input = tmp.string();
    }
    const occ::io::KittiSequence seq =
        occ::io::KittiSequence::Open(fs::path(input) / "sequences" / sequence);
    std::vector<int> list;
    for (int f = 0; f < seq.NumScans() && static_cast<int>(list.size()) < frames; ++f)
        list.push_back(f);
    const CameraDataConfig c;  // 384 x 1280, ProtoOcc's ranges
    const occ::io::PngHeader h = occ::io::ReadPngHeader(seq.ImagePath(0));
    std::printf("CPU %s, %u hardware threads; %zu frames of %s (%d x %d) -> %d x %d, %d passes\n",
                occ::bench::CpuModel().c_str(), std::thread::hardware_concurrency(), list.size(),
                seq.Dir().string().c_str(), h.width, h.height, c.image.width, c.image.height,
                passes);
    const auto per_frame = [&](Stage stage, int threads) {
        std::vector<double> t;
        for (int p = 0; p < passes; ++p)
            t.push_back(Pass(seq, list, stage, c, threads) / static_cast<double>(list.size()));
        std::sort(t.begin(), t.end());
        return std::array<double, 3>{t.front(), t[t.size() / 2], t.back()};
    };
    const auto decode = per_frame(Stage::kDecode, 1);
    std::printf("decode (reference)          %6.1f ms/frame  (min %.1f, max %.1f)\n",
                1e3 * decode[1], 1e3 * decode[0], 1e3 * decode[2]);
    for (const auto& [stage, name] : {std::pair{Stage::kAugment, "decode + augment"},
                                      std::pair{Stage::kSample, "whole sample"}}) {
        const auto one = per_frame(stage, 1);
        const auto two = per_frame(stage, 2);
        std::printf(
            "%-27s %6.1f ms/frame  (min %.1f, max %.1f), %.2fx the reference; "
            "%.1f frames/s on 1 core, %.1f on 2\n",
            name, 1e3 * one[1], 1e3 * one[0], 1e3 * one[2], one[1] / decode[1], 1.0 / one[1],
            1.0 / two[1]);
    }
    std::printf("target: more than 4 frames/s (one ProtoOcc step on one GPU)\n");
    if (!tmp.empty()) fs::remove_all(tmp);
    return 0;
}
