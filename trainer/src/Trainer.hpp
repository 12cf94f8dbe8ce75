#pragma once

// The training run, behind a LibTorch-free interface (main.cpp and the tools see only this).
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "Config.hpp"

namespace occ::train {

struct RunPaths {
    std::filesystem::path pack;   ///< an OccNL pack (targets)
    std::filesystem::path input;  ///< the SemanticKITTI root (input occupancy, scans)
    std::filesystem::path out;    ///< the run directory
};

struct RunOptions {
    std::string device = "cpu";  ///< cpu | cuda | cuda:N
    bool resume = false;         ///< continue from RUN/checkpoints/last.pt
    bool predict = false;        ///< write predictions of the valid sequences (submission layout)
    bool predict_ema = false;    ///< predict with the EMA teacher instead of the trained model
    /// With resume: score the checkpoint's student and EMA teacher on the valid frames (sharded
    /// over the processes of a multi-process run), write nothing, stop.
    bool validate_only = false;
    int stop_after = 0;  ///< stop after this many epochs of this invocation (0 = all); for tests
    bool quiet = false;  ///< no progress line
    /// Multi-process runs (docs/scale-out.md): seconds a rank waits for the others, at the
    /// rendezvous and in every collective, before it gives up.
    int dist_timeout = 1800;
};

/// What one epoch did (also in RUN/log.json).
struct EpochRecord {
    int epoch = 0;
    double lr = 0.0;
    double loss = 0.0;        ///< mean training loss
    double first_loss = 0.0;  ///< loss of the epoch's first step
    double seconds = 0.0;
    double samples_per_second = 0.0;  ///< of all processes together
    int processes = 1;                ///< the world size the epoch ran with
    std::int64_t steps = 0;           ///< optimizer steps
    double sync_seconds = 0.0;        ///< time in the gradient all-reduce (multi-process runs)
    bool validated = false;
    double iou = 0.0, miou = 0.0;          ///< student on the valid frames
    double ema_iou = 0.0, ema_miou = 0.0;  ///< EMA teacher
    std::map<std::string, double> terms;   ///< the method's logged terms, epoch means
};

struct RunResult {
    std::vector<EpochRecord> epochs;  ///< every epoch of the run so far (resumed ones included)
    std::int64_t parameters = 0;
    std::filesystem::path predictions;      ///< set when predictions were written
    int rank = 0, world = 1;                ///< this process in a multi-process run
    std::optional<EpochRecord> validation;  ///< set by --validate-only
};

/// Trains (or resumes) the configured model with the configured method on the pack, validating
/// through occ::eval, with a checkpoint and a log entry after every epoch. A resumed run may have a
/// larger train.epochs than recorded (the schedule then extends); any other difference is refused.
/// Throws occ::Error on bad input.
///
/// Run as N processes (torchrun's or Slurm's variables, DistEnvFromEnvironment), each trains on
/// its share of every epoch with gradients averaged across them; rank 0 alone writes the run
/// directory.
RunResult RunTraining(const TrainConfig& config, const RunPaths& paths, const RunOptions& options);

/// "LibTorch 1.13.1, CUDA available (1 device)".
std::string DeviceReport();

}  // namespace occ::train
