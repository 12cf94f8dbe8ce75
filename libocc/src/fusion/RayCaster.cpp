#include "occ/fusion/RayCaster.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>

#include "occ/core/Error.hpp"

namespace occ::fusion {

namespace {

// Official cmpToAxis: index (T0<T1)<<2 | (T0<T2)<<1 | (T1<T2); ties prefer z over y over x.
constexpr int kCmpToAxis[8] = {2, 1, 2, 1, 2, 2, 0, 0};

// Voxel centres exactly as VoxelGrid::voxel2position: offset + i * res in float, plus 0.5 * res in
// double, rounded back to float.
std::vector<float> Centres(float offset, float res, int n) {
    std::vector<float> c(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        c[static_cast<std::size_t>(i)] =
            static_cast<float>(offset + static_cast<float>(i) * res + 0.5 * res);
    }
    return c;
}

// Occupancy as one bit per voxel (file order): 256 KiB for 256 x 256 x 32, so the rays' random
// reads stay in the core's L2 cache.
class BitGrid {
  public:
    explicit BitGrid(std::size_t n) : words_((n + 63) / 64, 0) {}
    void Set(std::uint32_t i) { words_[i >> 6] |= std::uint64_t{1} << (i & 63); }
    const std::uint64_t* Data() const { return words_.data(); }

  private:
    std::vector<std::uint64_t> words_;
};

// The official DDA of one ray (VoxelGrid::occludedBy), fast form: indices in file order, the
// traversed cells written to the pass cache with the ray's result. Only "seen" (-1) versus "hit
// something" (an index >= 0) matters downstream (occluded: > -1; invalid: min over passes > -1 and
// not the voxel itself, which only an occupied voxel can be), so a result is one of two codes.
class OfficialPass {
  public:
    OfficialPass(const std::vector<std::uint8_t>& occupied, const GridSpec& grid)
        : occ_(occupied.size()),
          cache_(occupied.size(), kUnknown),
          nx_(grid.dims[0]),
          ny_(grid.dims[1]),
          nz_(grid.dims[2]),
          res_(grid.voxel_size),
          offset_(grid.origin),
          cx_(Centres(grid.origin.x(), grid.voxel_size, grid.dims[0])),
          cy_(Centres(grid.origin.y(), grid.voxel_size, grid.dims[1])),
          cz_(Centres(grid.origin.z(), grid.voxel_size, grid.dims[2])),
          traversed_(static_cast<std::size_t>(nx_ + ny_ + nz_ + 8)) {
        for (std::size_t v = 0; v < occupied.size(); ++v) {
            if (occupied[v] != 0) occ_.Set(static_cast<std::uint32_t>(v));
        }
        stride_[0] = static_cast<std::int64_t>(ny_) * nz_;
        stride_[1] = nz_;
        stride_[2] = 1;
    }

    /// Starts a pass toward `e`: a fresh cache.
    void Begin(const Eigen::Vector3f& e) {
        std::fill(cache_.begin(), cache_.end(), kUnknown);
        end_ = e;
        // Official position2voxel: (p - offset) / res converted to int, i.e. truncated toward zero.
        end_cell_[0] = static_cast<int>((e[0] - offset_[0]) / res_);
        end_cell_[1] = static_cast<int>((e[1] - offset_[1]) / res_);
        end_cell_[2] = static_cast<int>((e[2] - offset_[2]) / res_);
        // A ray's set-up depends per axis only on its start coordinate on that axis: tabulate it
        // once per pass (bit-identical to computing it per ray, without divisions per ray).
        const double half = 0.5 * res_;
        const std::vector<float>* centres[3] = {&cx_, &cy_, &cz_};
        const int size[3] = {nx_, ny_, nz_};
        for (int a = 0; a < 3; ++a) {
            AxisTable& t = axis_[a];
            const std::size_t n = centres[a]->size();
            t.next.resize(n);
            t.delta.resize(n);
            t.step.resize(n);
            t.out.resize(n);
            for (std::size_t c = 0; c < n; ++c) {
                // Types as in the official code: dir in float, the first crossing from a double
                // half resolution, the increment in float.
                const float dir = e[a] - (*centres[a])[c];
                if (dir < 0) {
                    t.next[c] = static_cast<float>(-half / dir);
                    t.delta[c] = -res_ / dir;
                    t.step[c] = -1;
                    t.out[c] = 0;
                } else {
                    t.next[c] = static_cast<float>(half / dir);
                    t.delta[c] = res_ / dir;
                    t.step[c] = 1;
                    t.out[c] = size[a];
                }
            }
        }
    }

    /// The voxel's result in this pass: from the cache, or by casting its ray (which caches it and
    /// every cell the ray traversed). True = blocked.
    bool Visit(std::uint32_t index, int i, int j, int k) {
        if (cache_[index] != kUnknown) return cache_[index] == kHit;
        const bool result = Cast(index, i, j, k);
        cache_[index] = result ? kHit : kSeen;
        return result;
    }

    std::int64_t casts_ = 0;
    std::int64_t steps_ = 0;

  private:
    bool Cast(std::uint32_t index, int i, int j, int k) {
        const auto ui = static_cast<std::size_t>(i);
        const auto uj = static_cast<std::size_t>(j);
        const auto uk = static_cast<std::size_t>(k);
        // The loop state lives in scalars (no arrays indexed by the step axis, whose store-to-load
        // round trips would dominate); the axis update is branch-free selects.
        float n0 = axis_[0].next[ui], n1 = axis_[1].next[uj], n2 = axis_[2].next[uk];
        const float d0 = axis_[0].delta[ui], d1 = axis_[1].delta[uj], d2 = axis_[2].delta[uk];
        int p0 = i, p1 = j, p2 = k;
        const int s0 = axis_[0].step[ui], s1 = axis_[1].step[uj], s2 = axis_[2].step[uk];
        const int o0 = axis_[0].out[ui], o1 = axis_[1].out[uj], o2 = axis_[2].out[uk];
        const std::int64_t i0 = s0 * stride_[0], i1 = s1 * stride_[1], i2 = s2 * stride_[2];
        const int e0 = end_cell_[0], e1 = end_cell_[1], e2 = end_cell_[2];
        std::int64_t idx = index;
        std::size_t count = 0;
        bool result = false;
        const std::uint64_t* occ = occ_.Data();
        std::uint32_t* traversed = traversed_.data();
        for (;;) {
            const auto u = static_cast<std::uint32_t>(idx);
            if (((occ[u >> 6] >> (u & 63)) & 1u) != 0) {
                result = true;
                break;
            }
            traversed[count++] = u;
            const int bits = ((n0 < n1) << 2) + ((n0 < n2) << 1) + (n1 < n2);
            const int a = kCmpToAxis[bits];
            int moved;
            int limit;
            if (a == 0) {
                p0 += s0;
                n0 += d0;
                idx += i0;
                moved = p0;
                limit = o0;
            } else if (a == 1) {
                p1 += s1;
                n1 += d1;
                idx += i1;
                moved = p1;
                limit = o1;
            } else {
                p2 += s2;
                n2 += d2;
                idx += i2;
                moved = p2;
                limit = o2;
            }
            if (moved == limit) break;  // left the grid (or reached index 0 by a -1 step)
            if (p0 == e0 && p1 == e1 && p2 == e2) break;  // the endpoint's cell
            if (moved < 0) break;  // a -1 step from index 0 (the loop head's bounds test)
        }
        steps_ += static_cast<std::int64_t>(count);
        ++casts_;
        // Plain byte stores (a bit cache would need read-modify-writes, serialised when
        // neighbouring cells share a word).
        const std::uint8_t code = result ? kHit : kSeen;
        for (std::size_t n = 0; n < count; ++n) cache_[traversed_[n]] = code;
        return result;
    }

    static constexpr std::uint8_t kUnknown = 0;
    static constexpr std::uint8_t kSeen = 1;  // the ray reached the endpoint or left the grid: -1
    static constexpr std::uint8_t kHit = 2;   // the ray hit an occupied voxel: an index >= 0
    BitGrid occ_;
    std::vector<std::uint8_t> cache_;
    int nx_, ny_, nz_;
    float res_;
    Eigen::Vector3f offset_;
    std::vector<float> cx_, cy_, cz_;
    std::vector<std::uint32_t> traversed_;
    std::int64_t stride_[3];
    struct AxisTable {
        std::vector<float> next, delta;
        std::vector<int> step, out;
    };
    AxisTable axis_[3];
    Eigen::Vector3f end_ = Eigen::Vector3f::Zero();
    int end_cell_[3] = {0, 0, 0};
};

// A visit of the official order: the voxel's file index and its coordinates.
struct VisitEntry {
    std::uint32_t index;
    std::uint16_t i, j, k;
};

Masks OfficialMasks(const std::vector<std::uint8_t>& occupied, const GridSpec& grid,
                    const std::vector<Eigen::Vector3f>& origins) {
    const auto n = static_cast<std::size_t>(grid.NumVoxels());
    if (grid.NumVoxels() >= (std::int64_t{1} << 32) || grid.dims[0] > 65535 ||
        grid.dims[1] > 65535 || grid.dims[2] > 65535) {
        Fail("ray casting: grid ", grid.Describe(), " is too large");
    }
    std::vector<VisitEntry> order;
    {
        const std::vector<std::uint32_t> linear = OfficialVisitOrder(grid);
        order.reserve(linear.size());
        for (const std::uint32_t idx : linear) {
            const VoxelIndex v = grid.Unravel(idx);
            order.push_back({idx, static_cast<std::uint16_t>(v[0]),
                             static_cast<std::uint16_t>(v[1]), static_cast<std::uint16_t>(v[2])});
        }
    }
    std::vector<std::uint8_t> blocked(n, 0);  // the state: 1 while no pass has seen the voxel
    OfficialPass pass(occupied, grid);
    // Pass 0: toward the current origin (updateOcclusions); a repeat visit copies the cache again.
    pass.Begin(Eigen::Vector3f::Zero());
    for (const VisitEntry& v : order) blocked[v.index] = pass.Visit(v.index, v.i, v.j, v.k) ? 1 : 0;
    Masks masks;
    masks.occluded = blocked;
    // Passes 1..: voxels already seen are skipped; the others take min(state, result), i.e.
    // become seen when this origin sees them (updateInvalid). The visits of still-blocked voxels
    // are kept in visiting order (repeats included), so the skipped ones cost nothing: a voxel
    // seen after a pass would be skipped in every later one. Occupied voxels are left out too:
    // their ray stops at once on themselves, they stay blocked, and no other ray ever writes or
    // reads their cache entry, so visiting them changes nothing.
    std::vector<VisitEntry> active;
    active.reserve(order.size() / 2);
    for (const VisitEntry& v : order) {
        if (blocked[v.index] != 0 && occupied[v.index] == 0) active.push_back(v);
    }
    order = {};
    for (const Eigen::Vector3f& origin : origins) {
        pass.Begin(origin);
        for (const VisitEntry& v : active) {
            if (blocked[v.index] == 0) continue;  // seen earlier in this pass (a repeat visit)
            if (!pass.Visit(v.index, v.i, v.j, v.k)) blocked[v.index] = 0;
        }
        active.erase(std::remove_if(active.begin(), active.end(),
                                    [&](const VisitEntry& v) { return blocked[v.index] == 0; }),
                     active.end());
    }
    masks.invalid.resize(n);
    for (std::size_t v = 0; v < n; ++v) {
        masks.invalid[v] = (blocked[v] != 0 && occupied[v] == 0) ? 1 : 0;
    }
    masks.casts = pass.casts_;
    masks.steps = pass.steps_;
    return masks;
}

// Geometric visibility of voxel (i, j, k) from `end`: a full 3D DDA from the voxel centre, every
// cell tested (the start cell too), stopping at the endpoint's own cell (floor) or when the ray
// leaves the grid. No cache: each voxel's answer is its own ray's.
bool GeometricBlocked(const std::uint8_t* occ, const GridSpec& grid, int i, int j, int k,
                      const Eigen::Vector3d& end, const int end_cell[3], std::int64_t& steps) {
    const int size[3] = {grid.dims[0], grid.dims[1], grid.dims[2]};
    const std::int64_t stride[3] = {static_cast<std::int64_t>(size[1]) * size[2], size[2], 1};
    int pos[3] = {i, j, k};
    const double res = grid.voxel_size;
    double t_next[3];
    double t_delta[3];
    int step[3];
    for (int a = 0; a < 3; ++a) {
        const double start = grid.origin[a] + (pos[a] + 0.5) * res;
        const double dir = end[a] - start;
        if (dir == 0.0) {
            t_next[a] = std::numeric_limits<double>::infinity();
            t_delta[a] = std::numeric_limits<double>::infinity();
            step[a] = 0;
        } else {
            t_next[a] = 0.5 * res / std::abs(dir);
            t_delta[a] = res / std::abs(dir);
            step[a] = dir < 0 ? -1 : 1;
        }
    }
    std::int64_t idx = grid.Linear(i, j, k);
    if (occ[idx] != 0) return true;  // an occupied voxel is its own occluder
    for (;;) {
        if (pos[0] == end_cell[0] && pos[1] == end_cell[1] && pos[2] == end_cell[2]) return false;
        if (occ[idx] != 0) return true;
        int a = 0;
        if (t_next[1] < t_next[a]) a = 1;
        if (t_next[2] < t_next[a]) a = 2;
        if (t_next[a] > 1.0) return false;  // reached the endpoint's position inside this cell
        pos[a] += step[a];
        t_next[a] += t_delta[a];
        idx += step[a] * stride[a];
        ++steps;
        if (pos[a] < 0 || pos[a] >= size[a]) return false;
    }
}

Masks GeometricMasks(const std::vector<std::uint8_t>& occupied, const GridSpec& grid,
                     const std::vector<Eigen::Vector3f>& origins) {
    const auto n = static_cast<std::size_t>(grid.NumVoxels());
    std::vector<std::uint8_t> blocked(n, 0);
    std::vector<std::int64_t> active(n);
    for (std::size_t v = 0; v < n; ++v) active[v] = static_cast<std::int64_t>(v);
    std::atomic<std::int64_t> steps{0};
    Masks masks;
    std::vector<Eigen::Vector3f> all = {Eigen::Vector3f::Zero()};
    all.insert(all.end(), origins.begin(), origins.end());
    for (std::size_t o = 0; o < all.size(); ++o) {
        const Eigen::Vector3d end = all[o].cast<double>();
        int end_cell[3];
        for (int a = 0; a < 3; ++a) {
            end_cell[a] = static_cast<int>(std::floor((end[a] - grid.origin[a]) / grid.voxel_size));
        }
        std::vector<std::uint8_t> hit(active.size(), 0);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, active.size(), 4096),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              std::int64_t local = 0;
                              for (std::size_t m = r.begin(); m < r.end(); ++m) {
                                  const VoxelIndex v = grid.Unravel(active[m]);
                                  hit[m] = GeometricBlocked(occupied.data(), grid, v[0], v[1], v[2],
                                                            end, end_cell, local)
                                               ? 1
                                               : 0;
                              }
                              steps += local;
                          });
        masks.casts += static_cast<std::int64_t>(active.size());
        if (o == 0) {
            masks.occluded.assign(n, 0);
            for (std::size_t m = 0; m < active.size(); ++m)
                masks.occluded[static_cast<std::size_t>(active[m])] = hit[m];
        }
        std::size_t kept = 0;
        for (std::size_t m = 0; m < active.size(); ++m) {
            if (hit[m] != 0) active[kept++] = active[m];
        }
        active.resize(kept);
    }
    masks.invalid.assign(n, 0);
    for (const std::int64_t v : active) {
        if (occupied[static_cast<std::size_t>(v)] == 0)
            masks.invalid[static_cast<std::size_t>(v)] = 1;
    }
    masks.steps = steps.load();
    return masks;
}

}  // namespace

std::vector<std::uint32_t> OfficialVisitOrder(const GridSpec& grid) {
    const int nx = grid.dims[0];
    const int ny = grid.dims[1];
    const int nz = grid.dims[2];
    std::vector<std::uint32_t> order;
    // Shells overlap (the j planes of earlier shells reach into later i planes), so some voxels
    // are visited twice. The repeats matter: a later ray may have overwritten a voxel's cached
    // result, and the repeat visit copies the new value (official updateOcclusions/updateInvalid).
    const auto add_column = [&](int i, int j) {
        for (int k = 0; k < nz; ++k)
            order.push_back(static_cast<std::uint32_t>(grid.Linear(i, j, k)));
    };
    const int shells = std::min(nx, static_cast<int>(std::ceil(0.5 * ny)));
    for (int o = 0; o < shells; ++o) {
        const int i_plane = nx - o - 1;
        for (int j = 0; j < ny; ++j) add_column(i_plane, j);
        for (int i = 0; i < nx - o - 1; ++i) add_column(i, o);
        for (int i = 0; i < nx - o - 1; ++i) add_column(i, ny - o - 1);
    }
    return order;
}

Masks ComputeMasks(const std::vector<std::uint8_t>& occupied, const GridSpec& grid,
                   const std::vector<Eigen::Vector3f>& origins, MaskMode mode) {
    if (occupied.size() != static_cast<std::size_t>(grid.NumVoxels())) {
        Fail("ray casting: ", occupied.size(), " occupancy values for a grid of ",
             grid.NumVoxels());
    }
    return mode == MaskMode::kOfficial ? OfficialMasks(occupied, grid, origins)
                                       : GeometricMasks(occupied, grid, origins);
}

}  // namespace occ::fusion
