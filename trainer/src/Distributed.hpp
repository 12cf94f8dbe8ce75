#pragma once

// Data-parallel training over LibTorch's c10d (docs/scale-out.md): N processes, one per device,
// each training on its share of every epoch's frames, gradients averaged before each optimizer
// step. This header is LibTorch-level but c10d-free; Distributed.cpp is the one translation unit
// that includes the c10d headers.
#include <torch/torch.h>

#include <chrono>
#include <memory>
#include <string>

namespace occ::train {

/// Where this process stands in a multi-process run, from the environment.
struct DistEnv {
    int rank = 0;
    int world = 1;
    int local_rank = 0;
    std::string addr;    ///< the rendezvous host (rank 0's TCPStore)
    int port = 0;        ///< the rendezvous port
    std::string source;  ///< "torchrun", "slurm" or "" (one process)
};

/// torchrun's variables (RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR, MASTER_PORT), else Slurm's
/// (SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID; MASTER_ADDR / MASTER_PORT, or on one node its
/// name and a port from SLURM_JOB_ID), else one process. Throws occ::Error when they disagree or
/// are incomplete.
DistEnv DistEnvFromEnvironment();

/// The collectives the trainer needs. Every rank calls them in the same order; each returns once
/// all ranks took part, or throws occ::Error when a rank is gone or the time-out passed.
class Collective {
  public:
    virtual ~Collective() = default;
    virtual int Rank() const = 0;
    virtual int World() const = 0;
    /// In place: the sum over ranks (every rank ends with the same bytes).
    virtual void AllReduceSum(torch::Tensor& t) = 0;
    /// In place: rank `root`'s tensor on every rank.
    virtual void Broadcast(torch::Tensor& t, int root) = 0;
};

/// World 1: every collective is the identity.
std::unique_ptr<Collective> LocalCollective();

/// Joins the process group of `env` (Gloo on the CPU; NCCL for CUDA where LibTorch has it), with
/// `timeout` for the rendezvous and for every collective.
std::unique_ptr<Collective> Connect(const DistEnv& env, std::chrono::seconds timeout,
                                    const torch::Device& device);

/// Fails every rank together: each says whether it failed (`failed`); if any did, the others
/// throw occ::Error naming the first failed rank and `what`. Returns normally when none failed.
void AgreeNoFailure(Collective& c, bool failed, const std::string& what);

/// Throws on every rank when `text` (a digest of a configuration or a state) differs between
/// ranks; `what` names it.
void CheckSameOnAllRanks(Collective& c, const std::string& text, const std::string& what);

}  // namespace occ::train
