// bench_synth: time to simulate one scan of a synthetic preset on one core, the fast path
// (azimuth-bucketed ray casting) against the brute-force reference (every primitive for every
// ray), measured in the same run; and the camera's photograph of a scan against that scan.
//   bench_synth [--preset standard] [--scans 5]
#include <cstdio>
#include <cstring>
#include <string>

#include "BenchTimer.hpp"
#include "occ/io/Png.hpp"
#include "occ/synth/Scenario.hpp"

int main(int argc, char** argv) {
    std::string preset = "standard";
    int scans = 5;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (std::strcmp(argv[i], "--preset") == 0) preset = argv[i + 1];
        if (std::strcmp(argv[i], "--scans") == 0) scans = std::stoi(argv[i + 1]);
    }
    const occ::synth::Scenario sc(occ::synth::LoadSynthPreset(preset), 1, scans);
    long long points = 0;
    const auto run = [&](occ::synth::CastMode mode) {
        points = 0;
        for (int i = 0; i < scans; ++i) points += sc.Scan(i, mode).points.rows();
    };
    const double fast =
        occ::bench::MedianSeconds(3, [&] { run(occ::synth::CastMode::kBinned); }) / scans;
    const double slow =
        occ::bench::MedianSeconds(1, [&] { run(occ::synth::CastMode::kBruteForce); }) / scans;
    const auto& l = sc.Config().lidar;
    const double rays = static_cast<double>(l.beams) * l.azimuth_steps;
    const double per_scan = static_cast<double>(points) / scans;
    std::printf("preset %s: %.0f rays, %.0f points per scan, %zu scenery primitives, %zu objects\n",
                preset.c_str(), rays, per_scan, sc.GetWorld().Scenery().size(),
                sc.GetWorld().Objects().size());
    std::printf("fast path (binned):     %8.1f ms/scan  %6.2f Mpoints/s  %6.2f Mrays/s\n",
                1e3 * fast, per_scan / fast * 1e-6, rays / fast * 1e-6);
    std::printf("reference (brute force): %7.1f ms/scan  %6.2f Mpoints/s\n", 1e3 * slow,
                per_scan / slow * 1e-6);
    std::printf("speed-up over the reference: %.1fx (one core)\n", slow / fast);
    if (sc.Config().camera.enabled) {
        const double photo = occ::bench::MedianSeconds(3,
                                                       [&] {
                                                           for (int i = 0; i < scans; ++i)
                                                               sc.Photograph(i);
                                                       }) /
                             scans;
        const double png =
            occ::bench::MedianSeconds(3, [&] { occ::io::EncodeRgbPng(sc.Photograph(0).image); }) -
            photo;
        const auto& c = sc.Config().camera;
        std::printf(
            "camera (%d x %d): %8.1f ms/scan to render, %.1f ms to encode the PNG; "
            "%.2fx the LiDAR scan\n",
            c.width, c.height, 1e3 * photo, 1e3 * png, photo / fast);
    }
    return 0;
}
