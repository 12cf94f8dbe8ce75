// The naive references of the official voxelizer (voting and ray casting): plain transcriptions of
// the rules in shared/spec/semantickitti.md section 4 (VoxelGrid::updateOcclusions, updateInvalid,
// occludedBy) with none of the fast path's shortcuts. Used as the oracle in tests and the baseline
// in benchmarks.
#include <algorithm>
#include <cmath>
#include <map>

#include "occ/core/Error.hpp"
#include "occ/fusion/Fuser.hpp"
#include "occ/fusion/RayCaster.hpp"

namespace occ::fusion::reference {

namespace {

class Grid {
  public:
    Grid(const std::vector<std::uint8_t>& occupied, const GridSpec& spec) : spec_(spec) {
        sx_ = spec.dims[0];
        sy_ = spec.dims[1];
        sz_ = spec.dims[2];
        // The official grid: one Voxel (label histogram + count) per cell; "occupied" is count > 0.
        voxels_.resize(static_cast<std::size_t>(sx_) * static_cast<std::size_t>(sy_) *
                       static_cast<std::size_t>(sz_));
        // The official grid indexes x fastest: i + j * sx + k * sx * sy.
        for (int i = 0; i < sx_; ++i) {
            for (int j = 0; j < sy_; ++j) {
                for (int k = 0; k < sz_; ++k) {
                    voxels_[Index(i, j, k)].count =
                        occupied[static_cast<std::size_t>(spec.Linear(i, j, k))] != 0 ? 1u : 0u;
                }
            }
        }
        occluded_by_.assign(voxels_.size(), -2);
        occlusions_.assign(voxels_.size(), -1);
    }

    std::size_t Index(int i, int j, int k) const {
        const auto sx = static_cast<std::size_t>(sx_);
        const auto sy = static_cast<std::size_t>(sy_);
        return static_cast<std::size_t>(i) + static_cast<std::size_t>(j) * sx +
               static_cast<std::size_t>(k) * sx * sy;
    }

    Eigen::Vector3f VoxelToPosition(int i, int j, int k) const {
        const float r = spec_.voxel_size;
        // offset + i * res in float, + 0.5 * res in double, back to float (official
        // voxel2position).
        return Eigen::Vector3f(
            static_cast<float>(spec_.origin[0] + static_cast<float>(i) * r + 0.5 * r),
            static_cast<float>(spec_.origin[1] + static_cast<float>(j) * r + 0.5 * r),
            static_cast<float>(spec_.origin[2] + static_cast<float>(k) * r + 0.5 * r));
    }

    int OccludedBy(int i, int j, int k, const Eigen::Vector3f& endpoint) {
        float next_t[3];
        float delta_t[3];
        int step[3];
        int out[3];
        int pos[3] = {i, j, k};
        const int size[3] = {sx_, sy_, sz_};
        const Eigen::Vector3f start = VoxelToPosition(i, j, k);
        const double half = 0.5 * spec_.voxel_size;
        const float res = spec_.voxel_size;
        float dir[3];
        for (int a = 0; a < 3; ++a) dir[a] = endpoint[a] - start[a];
        for (int a = 0; a < 3; ++a) {
            if (dir[a] < 0) {
                next_t[a] = static_cast<float>(-half / dir[a]);
                delta_t[a] = -res / dir[a];
                step[a] = -1;
                out[a] = 0;
            } else {
                next_t[a] = static_cast<float>(half / dir[a]);
                delta_t[a] = res / dir[a];
                step[a] = 1;
                out[a] = size[a];
            }
        }
        const int end_i = static_cast<int>((endpoint[0] - spec_.origin[0]) / res);
        const int end_j = static_cast<int>((endpoint[1] - spec_.origin[1]) / res);
        const int end_k = static_cast<int>((endpoint[2] - spec_.origin[2]) / res);
        static const int kAxis[8] = {2, 1, 2, 1, 2, 2, 0, 0};
        std::vector<std::uint32_t> traversed;  // per ray, as the official occludedBy
        traversed.reserve(static_cast<std::size_t>(std::max(sx_, std::max(sy_, sz_))));
        for (;;) {
            if (pos[0] < 0 || pos[1] < 0 || pos[2] < 0) break;
            if (pos[0] >= sx_ || pos[1] >= sy_ || pos[2] >= sz_) break;
            const std::size_t idx = Index(pos[0], pos[1], pos[2]);
            if (voxels_[idx].count > 0) {
                for (std::uint32_t t : traversed) occluded_by_[t] = static_cast<int>(idx);
                return static_cast<int>(idx);
            }
            traversed.push_back(static_cast<std::uint32_t>(idx));
            const int bits = ((next_t[0] < next_t[1]) << 2) + ((next_t[0] < next_t[2]) << 1) +
                             (next_t[1] < next_t[2]);
            const int a = kAxis[bits];
            pos[a] += step[a];
            next_t[a] += delta_t[a];
            if (pos[a] == out[a]) break;
            if (pos[0] == end_i && pos[1] == end_j && pos[2] == end_k) break;
        }
        for (std::uint32_t t : traversed) occluded_by_[t] = -1;
        return -1;
    }

    // Visits every voxel in the official shell order, calling f(i, j, k).
    template <typename F>
    void Shells(F&& f) {
        const int shells = std::min(sx_, static_cast<int>(std::ceil(0.5 * sy_)));
        for (int o = 0; o < shells; ++o) {
            const int i = sx_ - o - 1;
            for (int j = 0; j < sy_; ++j) {
                for (int k = 0; k < sz_; ++k) f(i, j, k);
            }
            for (int ii = 0; ii < sx_ - o - 1; ++ii) {
                for (int k = 0; k < sz_; ++k) f(ii, o, k);
            }
            for (int ii = 0; ii < sx_ - o - 1; ++ii) {
                for (int k = 0; k < sz_; ++k) f(ii, sy_ - o - 1, k);
            }
        }
    }

    void UpdateOcclusions() {
        std::fill(occluded_by_.begin(), occluded_by_.end(), -2);
        std::fill(occlusions_.begin(), occlusions_.end(), -1);
        Shells([&](int i, int j, int k) {
            const std::size_t idx = Index(i, j, k);
            if (occluded_by_[idx] == -2)
                occluded_by_[idx] = OccludedBy(i, j, k, Eigen::Vector3f::Zero());
            occlusions_[idx] = occluded_by_[idx];
        });
        invalid_ = occlusions_;
    }

    void UpdateInvalid(const Eigen::Vector3f& position) {
        std::fill(occluded_by_.begin(), occluded_by_.end(), -2);
        Shells([&](int i, int j, int k) {
            const std::size_t idx = Index(i, j, k);
            if (invalid_[idx] == -1) return;
            if (occluded_by_[idx] == -2) occluded_by_[idx] = OccludedBy(i, j, k, position);
            invalid_[idx] = std::min(invalid_[idx], occluded_by_[idx]);
        });
    }

    bool IsOccluded(int i, int j, int k) const { return occlusions_[Index(i, j, k)] > -1; }
    bool IsInvalid(int i, int j, int k) const {
        const std::size_t idx = Index(i, j, k);
        return invalid_[idx] > -1 && invalid_[idx] != static_cast<int>(idx);
    }

  private:
    GridSpec spec_;
    int sx_, sy_, sz_;
    struct Voxel {
        std::map<std::uint32_t, std::uint32_t> labels;
        std::uint32_t count = 0;
    };
    std::vector<Voxel> voxels_;
    std::vector<int> occluded_by_;
    std::vector<int> occlusions_;
    std::vector<int> invalid_;
};

}  // namespace

Masks ComputeMasksOfficial(const std::vector<std::uint8_t>& occupied, const GridSpec& spec,
                           const std::vector<Eigen::Vector3f>& origins) {
    if (occupied.size() != static_cast<std::size_t>(spec.NumVoxels()))
        Fail("reference ray casting: size mismatch");
    Grid grid(occupied, spec);
    grid.UpdateOcclusions();
    for (const Eigen::Vector3f& o : origins) grid.UpdateInvalid(o);
    Masks masks;
    const auto n = static_cast<std::size_t>(spec.NumVoxels());
    masks.occluded.assign(n, 0);
    masks.invalid.assign(n, 0);
    for (int i = 0; i < spec.dims[0]; ++i) {
        for (int j = 0; j < spec.dims[1]; ++j) {
            for (int k = 0; k < spec.dims[2]; ++k) {
                const auto v = static_cast<std::size_t>(spec.Linear(i, j, k));
                masks.occluded[v] = grid.IsOccluded(i, j, k) ? 1 : 0;
                masks.invalid[v] = grid.IsInvalid(i, j, k) ? 1 : 0;
            }
        }
    }
    return masks;
}

}  // namespace occ::fusion::reference

namespace occ::fusion::reference {

FusedGrid FuseOfficial(const std::vector<const FilteredScan*>& scans,
                       const std::vector<Eigen::Matrix4f>& transforms, const GridSpec& spec) {
    // One std::map histogram per voxel, as the official VoxelGrid::Voxel; plurality in map order
    // with a strict comparison.
    std::vector<std::map<std::uint32_t, std::uint32_t>> voxels(
        static_cast<std::size_t>(spec.NumVoxels()));
    FusedGrid out;
    const Eigen::Vector4f offset(spec.origin.x(), spec.origin.y(), spec.origin.z(), 1.0f);
    for (std::size_t s = 0; s < scans.size(); ++s) {
        for (std::size_t n = 0; n < scans[s]->Size(); ++n) {
            const float* q = &scans[s]->xyz[3 * n];
            const Eigen::Vector4f p = transforms[s] * Eigen::Vector4f(q[0], q[1], q[2], 1.0f);
            const Eigen::Vector4f tp = p - offset;
            const auto i = static_cast<std::int32_t>(std::floor(tp.x() / spec.voxel_size));
            const auto j = static_cast<std::int32_t>(std::floor(tp.y() / spec.voxel_size));
            const auto k = static_cast<std::int32_t>(std::floor(tp.z() / spec.voxel_size));
            if (i >= spec.dims[0] || j >= spec.dims[1] || k >= spec.dims[2] || i < 0 || j < 0 ||
                k < 0)
                continue;
            voxels[static_cast<std::size_t>(spec.Linear(i, j, k))][scans[s]->semantic[n]] += 1;
            ++out.points;
        }
    }
    out.labels.assign(voxels.size(), 0);
    out.occupied.assign(voxels.size(), 0);
    for (std::size_t v = 0; v < voxels.size(); ++v) {
        std::uint32_t max_count = 0;
        for (const auto& [label, count] : voxels[v]) {
            if (count > max_count) {
                max_count = count;
                out.labels[v] = static_cast<std::uint16_t>(label);
            }
        }
        out.occupied[v] = voxels[v].empty() ? 0 : 1;
    }
    return out;
}

}  // namespace occ::fusion::reference
