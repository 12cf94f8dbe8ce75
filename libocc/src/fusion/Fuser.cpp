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

    // Pass 1: the voxel of every point (official VoxelGrid::insert arithmetic).
    std::size_t total = 0;
    for (const FilteredScan* s : scans) total += s->Size();
    std::vector<std::uint32_t> voxel_of;
    std::vector<std::uint16_t> label_of;
    voxel_of.reserve(total / 4);
    label_of.reserve(total / 4);
    for (std::size_t s = 0; s < scans.size(); ++s) {
        const FilteredScan& scan = *scans[s];
        const Eigen::Matrix4f& ap = transforms[s];
        for (std::size_t n = 0; n < scan.Size(); ++n) {
            const float* q = &scan.xyz[3 * n];
            const Eigen::Vector4f p = ap * Eigen::Vector4f(q[0], q[1], q[2], 1.0f);
            const Eigen::Vector4f tp = p - offset;
            const float fi = std::floor(tp.x() / res);
            const float fj = std::floor(tp.y() / res);
            const float fk = std::floor(tp.z() / res);
            if (!(fi >= 0.0f && fj >= 0.0f && fk >= 0.0f && fi < static_cast<float>(nx) &&
                  fj < static_cast<float>(ny) && fk < static_cast<float>(nz))) {
                continue;
            }
            const auto i = static_cast<std::uint32_t>(fi);
            const auto j = static_cast<std::uint32_t>(fj);
            const auto k = static_cast<std::uint32_t>(fk);
            voxel_of.push_back(
                (i * static_cast<std::uint32_t>(ny) + j) * static_cast<std::uint32_t>(nz) + k);
            label_of.push_back(scan.semantic[n]);
            if (cloud != nullptr) {
                cloud->push_back({p.x(), p.y(), p.z(),
                                  static_cast<std::uint32_t>(scan.semantic[n]) |
                                      (static_cast<std::uint32_t>(scan.instance[n]) << 16)});
            }
        }
    }

    // Pass 2: counting sort of the labels by voxel, then the plurality per voxel.
    FusedGrid out;
    out.points = static_cast<std::int64_t>(voxel_of.size());
    out.labels.assign(num_voxels, 0);
    out.occupied.assign(num_voxels, 0);
    std::vector<std::uint32_t> start(num_voxels + 1, 0);
    for (std::uint32_t v : voxel_of) ++start[v + 1];
    for (std::size_t v = 0; v < num_voxels; ++v) start[v + 1] += start[v];
    std::vector<std::uint16_t> bucket(voxel_of.size());
    {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t n = 0; n < voxel_of.size(); ++n) bucket[fill[voxel_of[n]]++] = label_of[n];
    }
    for (std::size_t v = 0; v < num_voxels; ++v) {
        const std::uint32_t b = start[v];
        const std::uint32_t e = start[v + 1];
        if (b == e) continue;
        out.occupied[v] = 1;
        std::uint16_t* first = bucket.data() + b;
        std::uint16_t* last = bucket.data() + e;
        if (std::all_of(first + 1, last, [&](std::uint16_t l) { return l == *first; })) {
            out.labels[v] = *first;
            continue;
        }
        std::sort(first, last);
        out.labels[v] = PluralityOfSorted(first, last);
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
