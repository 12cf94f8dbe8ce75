#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "occ/synth/Scenario.hpp"

namespace occ::synth {

/// Where and how to write a synthetic sequence.
struct SynthWriteOptions {
    std::string sequence = "00";  ///< two-digit sequence name: ROOT/sequences/<sequence>
    int threads = 0;              ///< worker threads (0 = all cores); output does not depend on it
    bool force = false;           ///< replace an existing sequence directory
    /// Also write the camera's class and depth buffers: truth/camera/NNNNNN.label (uint32 per
    /// pixel, semantic | instance << 16, 0 = sky) and NNNNNN.depth (float32 per pixel, metres along
    /// the optical axis, +inf = sky), row-major.
    bool save_camera_truth = false;
};

/// What was written.
struct SynthSummary {
    std::filesystem::path sequence_dir;
    int scans = 0;
    std::int64_t points = 0;
    std::int64_t min_points = 0;  ///< fewest points of a scan
    std::int64_t max_points = 0;
    std::map<std::uint16_t, std::int64_t> points_per_class;  ///< raw semantic id -> points
    int objects = 0;                                         ///< things with an instance id
    int moving_objects = 0;                                  ///< of which move at some scan
    int images = 0;                                          ///< image_2/ files written
    double seconds = 0.0;
};

/// Writes ROOT/sequences/XX/{velodyne/, labels/, image_2/ (unless the preset's camera is off),
/// poses.txt, calib.txt, times.txt} exactly as
/// SemanticKITTI lays them out, and truth/{boxes.txt, scenario.yaml}. The sequence is built in a
/// temporary sibling directory and renamed into place at the end, so a failure leaves nothing
/// half-written. Throws occ::Error if the directory exists and `force` is not set.
/// `progress(done)` is called (from one thread at a time) as scans complete.
SynthSummary WriteSyntheticSequence(const std::filesystem::path& root, const Scenario& scenario,
                                    const SynthWriteOptions& options,
                                    const std::function<void(int)>& progress = {});

}  // namespace occ::synth
