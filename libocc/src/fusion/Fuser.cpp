#include "occ/fusion/Fuser.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "occ/core/Error.hpp"

namespace occ::fusion {

namespace {

// The plurality of a sorted range of raw ids, ties to the lowest (official std::map order with a
// strict comparison).
std::uint16_t PluralityOfSorted(const std::uint16_t* first, const std::uint16_t* last) {
    std::uint16_t best = *first;
    std::ptrdiff_t best_count = 0;
    for (const std::uint16_t* run = first; run != last;) {
        const std::uint16_t* run_end = run;
        while (run_end != last && *run_end == *run) ++run_end;
        if (run_end - run > best_count) {
            best_count = run_end - run;
            best = *run;
        }
        run = run_end;
    }
    return best;
}

// The labels of a voxel that holds more than one, with their counts.
class LabelHistogram {
  public:
    void Add(std::uint16_t label, std::uint32_t count) {
        for (auto& [l, c] : entries_) {
            if (l == label) {
                c += count;
                return;
            }
        }
        entries_.emplace_back(label, count);
    }
    /// The plurality, ties to the lowest raw id (official std::map order, strict comparison).
    std::uint16_t Plurality() const {
        std::uint16_t best = entries_.front().first;
        std::uint32_t best_count = 0;
        for (const auto& [l, c] : entries_) {
            if (c > best_count || (c == best_count && l < best)) {
                best = l;
                best_count = c;
            }
        }
        return best;
    }

  private:
    std::vector<std::pair<std::uint16_t, std::uint32_t>> entries_;
};

}  // namespace

Eigen::Matrix4f AnchorTransform(const Eigen::Matrix4f& anchor_pose,
                                const Eigen::Matrix4f& scan_pose) {
    // Official fillVoxelGrid: Eigen::Matrix4f ap = anchor_pose.inverse() * points[t]->pose.
    const Eigen::Matrix4f inv = anchor_pose.inverse();
    return inv * scan_pose;
}

FusedGrid Fuse(const std::vector<const FilteredScan*>& scans,
               const std::vector<Eigen::Matrix4f>& transforms, const GridSpec& grid,
               std::vector<FusedPoint>* cloud) {
    if (scans.size() != transforms.size())
        Fail("fusion: ", scans.size(), " scans but ", transforms.size(), " poses");
    const auto num_voxels = static_cast<std::size_t>(grid.NumVoxels());
    const int nx = grid.dims[0];
    const int ny = grid.dims[1];
    const int nz = grid.dims[2];
    const float res = grid.voxel_size;
    const Eigen::Vector4f offset(grid.origin.x(), grid.origin.y(), grid.origin.z(), 1.0f);
    const auto fnx = static_cast<float>(nx);
    const auto fny = static_cast<float>(ny);
    const auto fnz = static_cast<float>(nz);

    // One pass: the voxel of every point (official VoxelGrid::insert arithmetic) and its vote.
    // Most voxels hold a single label, so a voxel's state is that label and its count (0 =
    // empty); when a second label falls in (or the count would overflow), the voxel gets a
    // histogram and its state the histogram's index with the top bit set.
    constexpr std::uint32_t kMixed = 0x80000000u;
    constexpr std::uint32_t kOne = 1u << 16;
    constexpr std::uint32_t kMaxCount = 0x7FFFu;
    // The state lives on with the thread (it is all zero again when Fuse returns): a fresh 8 MB
    // per call would cost a page fault per 4 KB, which is more than the fusion itself on small
    // windows.
    thread_local std::vector<std::uint32_t> state;
    if (state.size() != num_voxels) state.assign(num_voxels, 0);
    struct ZeroUnlessDone {  // an exception on the way (bad_alloc) must not leave it dirty
        std::vector<std::uint32_t>& state;
        bool done = false;
        ~ZeroUnlessDone() {
            if (!done) std::fill(state.begin(), state.end(), 0u);
        }
    } guard{state};
    std::vector<LabelHistogram> mixed;
    std::int64_t points = 0;
    for (std::size_t s = 0; s < scans.size(); ++s) {
        const FilteredScan& scan = *scans[s];
        const Eigen::Matrix4f& ap = transforms[s];
        for (std::size_t n = 0; n < scan.Size(); ++n) {
            const float* q = &scan.xyz[3 * n];
            const Eigen::Vector4f p = ap * Eigen::Vector4f(q[0], q[1], q[2], 1.0f);
            // (p - offset) / res per lane (IEEE division, as the official scalar code), then
            // floor. floor(x) is in [0, n) exactly when x is (n an integer; NaN is neither), and
            // there floor equals truncation, so the bounds test comes first and the conversion
            // truncates.
            const Eigen::Vector4f q4 = (p - offset) / res;
            if (!(q4.x() >= 0.0f && q4.y() >= 0.0f && q4.z() >= 0.0f && q4.x() < fnx &&
                  q4.y() < fny && q4.z() < fnz)) {
                continue;
            }
            const auto i = static_cast<std::uint32_t>(q4.x());
            const auto j = static_cast<std::uint32_t>(q4.y());
            const auto k = static_cast<std::uint32_t>(q4.z());
            const std::uint32_t v =
                (i * static_cast<std::uint32_t>(ny) + j) * static_cast<std::uint32_t>(nz) + k;
            const std::uint16_t label = scan.semantic[n];
            ++points;
            std::uint32_t& st = state[v];
            if (st == 0) {
                st = kOne | label;
            } else if ((st & kMixed) != 0) {
                mixed[st & ~kMixed].Add(label, 1);
            } else if ((st & 0xFFFFu) == label && (st >> 16) < kMaxCount) {
                st += kOne;
            } else {
                mixed.emplace_back();
                mixed.back().Add(static_cast<std::uint16_t>(st & 0xFFFFu), st >> 16);
                mixed.back().Add(label, 1);
                st = kMixed | static_cast<std::uint32_t>(mixed.size() - 1);
            }
            if (cloud != nullptr) {
                cloud->push_back({p.x(), p.y(), p.z(),
                                  static_cast<std::uint32_t>(label) |
                                      (static_cast<std::uint32_t>(scan.instance[n]) << 16)});
            }
        }
    }

    FusedGrid out;
    out.points = points;
    out.labels.assign(num_voxels, 0);
    out.occupied.assign(num_voxels, 0);
    for (std::size_t v = 0; v < num_voxels; ++v) {
        const std::uint32_t st = state[v];
        if (st == 0) continue;
        state[v] = 0;
        out.occupied[v] = 1;
        out.labels[v] = (st & kMixed) == 0 ? static_cast<std::uint16_t>(st & 0xFFFFu)
                                           : mixed[st & ~kMixed].Plurality();
    }
    guard.done = true;
    return out;
}

std::vector<std::int64_t> DilateDynamic(std::vector<std::uint16_t>& labels, const GridSpec& grid,
                                        const std::vector<std::uint8_t>& is_dynamic) {
    const int nx = grid.dims[0];
    const int ny = grid.dims[1];
    const int nz = grid.dims[2];
    std::vector<std::pair<std::int64_t, std::uint16_t>> grown;
    for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < ny; ++j) {
            for (int k = 0; k < nz; ++k) {
                const std::int64_t n = grid.Linear(i, j, k);
                if (labels[static_cast<std::size_t>(n)] != 0) continue;
                std::uint16_t found[6];
                int count = 0;
                const auto consider = [&](int a, int b, int c) {
                    if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) return;
                    const std::uint16_t l = labels[static_cast<std::size_t>(grid.Linear(a, b, c))];
                    if (is_dynamic[l] != 0) found[count++] = l;
                };
                consider(i - 1, j, k);
                consider(i + 1, j, k);
                consider(i, j - 1, k);
                consider(i, j + 1, k);
                consider(i, j, k - 1);
                consider(i, j, k + 1);
                if (count == 0) continue;
                for (int a = 1; a < count; ++a) {  // insertion sort of at most 6 labels
                    for (int b = a; b > 0 && found[b - 1] > found[b]; --b)
                        std::swap(found[b - 1], found[b]);
                }
                grown.emplace_back(n, PluralityOfSorted(found, found + count));
            }
        }
    }
    std::vector<std::int64_t> indices;
    indices.reserve(grown.size());
    for (const auto& [n, l] : grown) {
        labels[static_cast<std::size_t>(n)] = l;
        indices.push_back(n);
    }
    return indices;
}

}  // namespace occ::fusion
