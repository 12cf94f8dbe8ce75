// occnl noise: occupancy-asymmetric label noise on a directory of voxel frames.
#include <cstdio>
#include <memory>

#include "ClassesOption.hpp"
#include "Commands.hpp"
#include "OutputOption.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/labels/NoiseDirectory.hpp"

namespace occ::cli {

namespace {

struct NoiseCli {
    std::string voxel_dir, out_dir, sequence;
    double rate = 0.5;
    std::uint64_t seed = 20250101;
    bool force = false;
    ClassesOption classes;
};

void RunNoise(NoiseCli& o) {
    std::string seq = o.sequence;
    if (seq.empty()) {
        // .../sequences/08/voxels: the sequence is the directory above.
        const std::filesystem::path p = std::filesystem::path(o.voxel_dir).lexically_normal();
        const std::filesystem::path dir = p.filename().empty() ? p.parent_path() : p;
        seq = dir.parent_path().filename().string();
        try {
            seq = io::NormalizeSequence(seq);
        } catch (const Error&) {
            FailUsage(o.voxel_dir, ": cannot tell the sequence from the path; give --sequence");
        }
    }
    const int number = std::stoi(io::NormalizeSequence(seq));
    labels::NoiseRun run;
    WriteStaged(o.out_dir, io::NoiseOutput(), {o.voxel_dir}, o.force,
                [&](const std::filesystem::path& dir) {
                    run = labels::NoiseVoxelDirectory(o.voxel_dir, dir, o.rate, o.seed, number,
                                                      o.classes.Get());
                });
    std::printf("noise eta %.3f (seed %llu, sequence %02d) on %zu frames -> %s\n", o.rate,
                static_cast<unsigned long long>(o.seed), number, run.frames.size(),
                o.out_dir.c_str());
    std::printf(
        "realised: %.4f of %lld occupied voxels flipped (eta %.4f), %.6f of %lld empty (1e-3 eta "
        "%.6f)\n",
        run.total.OccupiedRate(), static_cast<long long>(run.total.occupied), o.rate,
        run.total.EmptyRate(), static_cast<long long>(run.total.empty), 1e-3 * o.rate);
    std::printf("report: %s/noise.json\n", o.out_dir.c_str());
}

}  // namespace

void RegisterNoise(CLI::App& app) {
    auto o = std::make_shared<NoiseCli>();
    CLI::App* cmd = app.add_subcommand("noise", "Occupancy-asymmetric label noise on voxel frames");
    cmd->add_option("VOXEL_DIR", o->voxel_dir,
                    "voxels/ of a sequence, or an occnl voxelize/refine output")
        ->required();
    cmd->add_option("OUT_DIR", o->out_dir, "Where the noisy frames and noise.json go")->required();
    cmd->add_option("--rate", o->rate,
                    "eta: occupied voxels flip with eta, empty ones with 1e-3 eta")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    cmd->add_option("--seed", o->seed, "Seed of the counter-based RNG")->capture_default_str();
    cmd->add_option("--sequence", o->sequence,
                    "Sequence number keying the randomness (default: from the path)");
    AddForce(cmd, o->force, "noise.json");
    o->classes.AddTo(cmd);
    cmd->footer(
        "An occupied voxel (class 1..19) becomes, with probability eta, a uniform draw from the "
        "other 19\n"
        "categories (empty included); an empty voxel becomes, with probability 1e-3 eta, a uniform "
        "class.\n"
        "Ignored and invalid voxels never change. The result depends only on seed, sequence, frame "
        "and voxel.\n"
        "Example:\n  occnl noise /data/refined/00 /data/asym-50/00 --rate 0.5 --sequence 00");
    cmd->callback([o] { RunNoise(*o); });
}

}  // namespace occ::cli
