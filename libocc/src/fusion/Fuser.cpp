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

    // Pass 1: the voxel of every point (official VoxelGrid::insert arithmetic), and the first
    // sweep of the plurality: most voxels hold a single label, so each keeps its first label (+1,
    // so 0 means empty) and a flag once another label falls in.
    constexpr std::uint32_t kMixed = 0x80000000u;
    std::vector<std::uint32_t> state(num_voxels, 0);
    std::size_t total = 0;
    for (const FilteredScan* s : scans) total += s->Size();
    std::vector<std::uint32_t> voxel_of;
    std::vector<std::uint16_t> label_of;
    voxel_of.reserve(total);
    label_of.reserve(total);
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
            voxel_of.push_back(v);
            label_of.push_back(label);
            std::uint32_t& st = state[v];
            const std::uint32_t mine = std::uint32_t{label} + 1u;
            if (st == 0) {
                st = mine;
            } else if ((st & ~kMixed) != mine) {
                st |= kMixed;
            }
            if (cloud != nullptr) {
                cloud->push_back({p.x(), p.y(), p.z(),
                                  static_cast<std::uint32_t>(scan.semantic[n]) |
                                      (static_cast<std::uint32_t>(scan.instance[n]) << 16)});
            }
        }
    }

    // Pass 2: the plurality per voxel. Only the mixed voxels get their labels gathered (a
    // counting sort over the mixed voxels alone), sorted and counted.
    FusedGrid out;
    out.points = static_cast<std::int64_t>(voxel_of.size());
    out.labels.assign(num_voxels, 0);
    out.occupied.assign(num_voxels, 0);
    std::vector<std::uint32_t> mixed;  // the mixed voxels; state becomes kMixed | their rank
    for (std::size_t v = 0; v < num_voxels; ++v) {
        const std::uint32_t st = state[v];
        if (st == 0) continue;
        out.occupied[v] = 1;
        if ((st & kMixed) == 0) {
            out.labels[v] = static_cast<std::uint16_t>(st - 1u);
        } else {
            state[v] = kMixed | static_cast<std::uint32_t>(mixed.size());
            mixed.push_back(static_cast<std::uint32_t>(v));
        }
    }
    if (mixed.empty()) return out;
    std::vector<std::uint32_t> start(mixed.size() + 1, 0);
    for (const std::uint32_t v : voxel_of) {
        if ((state[v] & kMixed) != 0) ++start[(state[v] & ~kMixed) + 1];
    }
    for (std::size_t m = 0; m < mixed.size(); ++m) start[m + 1] += start[m];
    std::vector<std::uint16_t> bucket(start.back());
    {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t n = 0; n < voxel_of.size(); ++n) {
            const std::uint32_t st = state[voxel_of[n]];
            if ((st & kMixed) != 0) bucket[fill[st & ~kMixed]++] = label_of[n];
        }
    }
    for (std::size_t m = 0; m < mixed.size(); ++m) {
        std::uint16_t* first = bucket.data() + start[m];
        std::uint16_t* last = bucket.data() + start[m + 1];
        std::sort(first, last);
        out.labels[mixed[m]] = PluralityOfSorted(first, last);
    }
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
