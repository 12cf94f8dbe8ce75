#include "occ/fusion/RayCaster.hpp"

#include <tbb/parallel_for.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>

#include "occ/core/Error.hpp"

namespace occ::fusion {

namespace {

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

// The official visiting order of a pass, column by column (each column's k = 0 .. nz-1 in turn):
// shells from the far x plane inward. Shells overlap (the j planes of earlier shells reach into
// later i planes), so some voxels are visited twice. The repeats matter: a later ray may have
// overwritten a voxel's cached result, and the repeat visit copies the new value (official
// updateOcclusions/updateInvalid).
template <typename F>
void ForEachVisitedColumn(const GridSpec& grid, F&& column) {
    const int nx = grid.dims[0];
    const int ny = grid.dims[1];
    const int shells = std::min(nx, static_cast<int>(std::ceil(0.5 * ny)));
    for (int o = 0; o < shells; ++o) {
        const int i_plane = nx - o - 1;
        for (int j = 0; j < ny; ++j) column(i_plane, j);
        for (int i = 0; i < nx - o - 1; ++i) column(i, o);
        for (int i = 0; i < nx - o - 1; ++i) column(i, ny - o - 1);
    }
}

// The official ray casting, fast form. One byte per cell of a grid padded by one cell on every
// side (z fastest) holds everything a ray or a visit reads or writes, so a step touches one cache
// line:
//   bits 0-1  the pass cache: unknown, seen (the ray reached the endpoint or left: -1) or hit (an
//             index >= 0; only seen versus hit matters downstream);
//   bit 2     occupied;
//   bit 3     stop: the padding (leaving the grid) and, during a pass, the endpoint's cell;
//   bits 5-7  index 0 on x, y, z: a -1 step arriving there ends the ray (official quirk: that
//             cell is never tested), so it is a stop for every ray that does not start there;
//   bit 4     the state: still blocked in every pass so far.
// With the stops as marks, a step is: pick the axis, move, load the byte, test it.
constexpr std::uint8_t kSeen = 1;
constexpr std::uint8_t kHit = 2;
constexpr std::uint8_t kCacheBits = 3;
constexpr std::uint8_t kOccupied = 4;
constexpr std::uint8_t kStop = 8;
constexpr std::uint8_t kBlocked = 16;
constexpr std::uint8_t kIndex0[3] = {32, 64, 128};

class OfficialPass {
  public:
    OfficialPass(const std::vector<std::uint8_t>& occupied, const GridSpec& grid)
        : n_{grid.dims[0], grid.dims[1], grid.dims[2]},
          py_(grid.dims[1] + 2),
          pz_(grid.dims[2] + 2),
          res_(grid.voxel_size),
          offset_(grid.origin),
          // 16 bytes of slack: a run of visits is read 16 cells at a time.
          cell_(static_cast<std::size_t>(grid.dims[0] + 2) * static_cast<std::size_t>(py_) *
                        static_cast<std::size_t>(pz_) +
                    16,
                kStop),
          xt_(static_cast<std::size_t>(n_[0] + n_[1] + 4)),
          xinc_(xt_.size()) {
        ForEachVoxel([&](std::size_t v, std::uint32_t c, int i, int j, int k) {
            std::uint8_t b = occupied[v] != 0 ? kOccupied : 0;
            if (i == 0) b |= kIndex0[0];
            if (j == 0) b |= kIndex0[1];
            if (k == 0) b |= kIndex0[2];
            cell_[c] = b;
        });
        centres_[0] = Centres(grid.origin.x(), grid.voxel_size, n_[0]);
        centres_[1] = Centres(grid.origin.y(), grid.voxel_size, n_[1]);
        centres_[2] = Centres(grid.origin.z(), grid.voxel_size, n_[2]);
        stride_[0] = static_cast<std::int64_t>(py_) * pz_;
        stride_[1] = pz_;
        stride_[2] = 1;
    }

    std::uint32_t Cell(int i, int j, int k) const {
        return static_cast<std::uint32_t>((static_cast<std::int64_t>(i + 1) * py_ + (j + 1)) * pz_ +
                                          (k + 1));
    }
    std::uint8_t* Cells() { return cell_.data(); }

    /// Every voxel in file order: f(file index, padded cell, i, j, k).
    template <typename F>
    void ForEachVoxel(F&& f) const {
        std::size_t v = 0;
        for (int i = 0; i < n_[0]; ++i) {
            for (int j = 0; j < n_[1]; ++j) {
                const std::uint32_t column = Cell(i, j, 0);
                for (int k = 0; k < n_[2]; ++k)
                    f(v++, column + static_cast<std::uint32_t>(k), i, j, k);
            }
        }
    }

    /// Starts a pass toward `e`: a fresh cache, the endpoint mark moved.
    void Begin(const Eigen::Vector3f& e) {
        for (std::uint8_t& b : cell_) b = static_cast<std::uint8_t>(b & ~kCacheBits);
        if (end_marked_) cell_[end_] = static_cast<std::uint8_t>(cell_[end_] & ~kStop);
        // Official position2voxel: (p - offset) / res converted to int, i.e. truncated toward zero.
        int end_cell[3];
        bool inside = true;
        for (int a = 0; a < 3; ++a) {
            end_cell[a] = static_cast<int>((e[a] - offset_[a]) / res_);
            inside = inside && end_cell[a] >= 0 && end_cell[a] < n_[a];
        }
        // An endpoint outside the grid is never reached: the ray stops on the padding or on an
        // index-0 plane first (both are "seen", as the endpoint would be).
        end_marked_ = inside;
        if (inside) {
            end_ = Cell(end_cell[0], end_cell[1], end_cell[2]);
            cell_[end_] |= kStop;
        }
        column_i_ = column_j_ = -1;
        // A ray's set-up depends per axis only on its start coordinate on that axis: tabulate it
        // once per pass (bit-identical to computing it per ray, without divisions per ray).
        const double half = 0.5 * res_;
        for (int a = 0; a < 3; ++a) {
            AxisTable& t = axis_[a];
            const std::size_t n = centres_[a].size();
            t.next.resize(n);
            t.delta.resize(n);
            t.inc.resize(n);
            for (std::size_t c = 0; c < n; ++c) {
                // Types as in the official code: dir in float, the first crossing from a double
                // half resolution, the increment in float.
                const float dir = e[a] - centres_[a][c];
                if (dir < 0) {
                    t.next[c] = static_cast<float>(-half / dir);
                    t.delta[c] = -res_ / dir;
                    t.inc[c] = -stride_[a];
                } else {
                    t.next[c] = static_cast<float>(half / dir);
                    t.delta[c] = res_ / dir;
                    t.inc[c] = stride_[a];
                }
            }
        }
    }

    /// Casts the ray of the voxel in cell c at (i, j, k), whose cache entry is unknown, and caches
    /// the result at c and along the ray. True = blocked.
    bool Cast(std::uint32_t c, int i, int j, int k) {
        ++casts_;
        // Nearly every ray is blocked (99 % on street scenes): write "hit" while walking, and walk
        // the same cells again with "seen" when it was not.
        const bool blocked = Walk<kHit>(c, i, j, k);
        if (!blocked) Walk<kSeen>(c, i, j, k);
        cell_[c] = static_cast<std::uint8_t>((cell_[c] & ~kCacheBits) | (blocked ? kHit : kSeen));
        return blocked;
    }

    std::int64_t casts_ = 0;
    std::int64_t steps_ = 0;

  private:
    // The x/y events of the rays of column (i, j) in this pass, merged in the official order (a
    // tie goes to y): each event's time and its cell increment. Every ray of the column shares
    // them, only its z events differ, so they are computed once per column, as far as the
    // longest ray needs. The per-ray work is then a well-predicted "does z come first" test.
    void Column(int i, int j) {
        if (i == column_i_ && j == column_j_) return;
        column_i_ = i;
        column_j_ = j;
        events_ = 0;
        n0_ = axis_[0].next[static_cast<std::size_t>(i)];
        n1_ = axis_[1].next[static_cast<std::size_t>(j)];
        Extend(8);
    }
    void Extend(std::size_t want) {
        const auto i = static_cast<std::size_t>(column_i_);
        const auto j = static_cast<std::size_t>(column_j_);
        const float d0 = axis_[0].delta[i];
        const float d1 = axis_[1].delta[j];
        const std::int64_t i0 = axis_[0].inc[i];
        const std::int64_t i1 = axis_[1].inc[j];
        float n0 = n0_;
        float n1 = n1_;
        float* xt = xt_.data();
        std::int64_t* xinc = xinc_.data();
        // A ray leaves the grid after at most nx + ny x/y steps, well inside the buffer.
        const std::size_t end = std::min(want, xt_.size() - 1);
        std::size_t s = events_;
        for (; s < end; ++s) {
            if (n1 <= n0) {
                xt[s] = n1;
                xinc[s] = i1;
                n1 += d1;
            } else {
                xt[s] = n0;
                xinc[s] = i0;
                n0 += d0;
            }
        }
        events_ = s;
        n0_ = n0;
        n1_ = n1;
    }

    // The official DDA (VoxelGrid::occludedBy) of the voxel in cell c: the start cell is tested
    // for occupancy only; after each step the stop marks end the ray as seen before the occupancy
    // test (the official "left the grid" and "endpoint" checks come first), otherwise an occupied
    // cell ends it as hit. The official axis choice (cmpToAxis, ties to z, then y) splits into
    // "z if n2 <= min(n0, n1)" and the column's x/y merge. Writes kCode into every cell before
    // the terminating one. True = blocked.
    template <std::uint8_t kCode>
    bool Walk(std::uint32_t c, int i, int j, int k) {
        std::uint8_t* const cell = cell_.data();
        if ((cell[c] & kOccupied) != 0) return true;
        Column(i, j);
        // A ray starting on an index-0 plane leaves it by its first step on that axis (to 1, or
        // to the padding), so that plane's mark does not apply to it.
        const auto stop = static_cast<std::uint8_t>(
            kStop | (i > 0 ? kIndex0[0] : 0) | (j > 0 ? kIndex0[1] : 0) | (k > 0 ? kIndex0[2] : 0));
        const auto end = static_cast<std::uint8_t>(stop | kOccupied);
        const auto uk = static_cast<std::size_t>(k);
        float n2 = axis_[2].next[uk];
        const float d2 = axis_[2].delta[uk];
        const std::int64_t i2 = axis_[2].inc[uk];
        const float* xt = xt_.data();
        const std::int64_t* xinc = xinc_.data();
        std::size_t events = events_;
        std::size_t s = 0;
        std::int64_t z_steps = 0;
        std::int64_t idx = c;
        std::uint8_t b = cell[c];
        for (;;) {
            cell[idx] = static_cast<std::uint8_t>((b & ~kCacheBits) | kCode);
            if (n2 <= xt[s]) {
                idx += i2;
                n2 += d2;
                ++z_steps;
            } else {
                idx += xinc[s];
                if (++s == events) {
                    Extend(events + 8);
                    events = events_;
                }
            }
            b = cell[idx];
            if ((b & end) != 0) break;
        }
        // One step per cell written: the x/y events taken and the z steps.
        if (kCode == kHit) steps_ += static_cast<std::int64_t>(s) + z_steps;
        return (b & stop) == 0;
    }

    int n_[3];
    int py_, pz_;
    float res_;
    Eigen::Vector3f offset_;
    std::vector<std::uint8_t> cell_;
    std::vector<float> centres_[3];
    std::int64_t stride_[3];
    struct AxisTable {
        std::vector<float> next, delta;
        std::vector<std::int64_t> inc;
    };
    AxisTable axis_[3];
    bool end_marked_ = false;
    std::uint32_t end_ = 0;
    int column_i_ = -1, column_j_ = -1;
    std::size_t events_ = 0;
    float n0_ = 0.0f, n1_ = 0.0f;
    std::vector<float> xt_;
    std::vector<std::int64_t> xinc_;
};

// Bit q set where cell c[q] (q < 16) is "still blocked, cached hit": a visit there changes nothing.
std::uint32_t BlockedHitLanes(const std::uint8_t* c) {
#if defined(__SSE2__)
    const __m128i state = _mm_and_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(c)),
                                        _mm_set1_epi8(static_cast<char>(kBlocked | kCacheBits)));
    return static_cast<std::uint32_t>(_mm_movemask_epi8(
        _mm_cmpeq_epi8(state, _mm_set1_epi8(static_cast<char>(kBlocked | kHit)))));
#else
    std::uint32_t lanes = 0;
    for (std::uint32_t q = 0; q < 16; ++q) {
        if ((c[q] & (kBlocked | kCacheBits)) == (kBlocked | kHit)) lanes |= 1u << q;
    }
    return lanes;
#endif
}

// Consecutive visits of one column's cells (k, k+1, ...), at most 16, in visiting order.
struct VisitRun {
    std::uint32_t cell;  // the run's first cell
    std::uint16_t live;  // bit q: cell + q is still visited (blocked so far)
    std::uint16_t i, j, k;
};

Masks OfficialMasks(const std::vector<std::uint8_t>& occupied, const GridSpec& grid,
                    const std::vector<Eigen::Vector3f>& origins) {
    const auto n = static_cast<std::size_t>(grid.NumVoxels());
    const std::int64_t padded =
        std::int64_t{grid.dims[0] + 2} * (grid.dims[1] + 2) * (grid.dims[2] + 2);
    if (padded + 16 >= (std::int64_t{1} << 32) || grid.dims[0] > 65535 || grid.dims[1] > 65535 ||
        grid.dims[2] > 65535) {
        Fail("ray casting: grid ", grid.Describe(), " is too large");
    }
    OfficialPass pass(occupied, grid);
    std::uint8_t* const cell = pass.Cells();
    const int nz = grid.dims[2];
    // Pass 0: toward the current origin (updateOcclusions); a repeat visit copies the cache again.
    pass.Begin(Eigen::Vector3f::Zero());
    ForEachVisitedColumn(grid, [&](int i, int j) {
        const std::uint32_t column = pass.Cell(i, j, 0);
        for (int k = 0; k < nz; ++k) {
            const std::uint32_t c = column + static_cast<std::uint32_t>(k);
            const bool blocked = (cell[c] & kCacheBits) != 0 ? (cell[c] & kCacheBits) == kHit
                                                             : pass.Cast(c, i, j, k);
            cell[c] =
                static_cast<std::uint8_t>(blocked ? (cell[c] | kBlocked) : (cell[c] & ~kBlocked));
        }
    });
    Masks masks;
    masks.occluded.resize(n);
    pass.ForEachVoxel([&](std::size_t v, std::uint32_t c, int, int, int) {
        masks.occluded[v] = (cell[c] & kBlocked) != 0 ? 1 : 0;
    });
    // Passes 1..: voxels already seen are skipped; the others become seen when this origin sees
    // them (updateInvalid: the state is the minimum over the passes). Only the visits of
    // still-blocked, unoccupied voxels are kept, in visiting order (repeats included): a voxel
    // seen in a pass is skipped in every later one, and an occupied one stays blocked while no
    // ray ever writes or reads its cache entry. They are kept as runs of one column's
    // consecutive cells, so that a visit finding "hit" in the cache (nearly all of them) costs a
    // 16-byte compare for the whole run.
    std::vector<VisitRun> runs;
    std::uint32_t extends = 0;  // the cell that would extend the last run
    std::uint32_t len = 16;     // the last run's length (16: none to extend)
    ForEachVisitedColumn(grid, [&](int i, int j) {
        const std::uint32_t column = pass.Cell(i, j, 0);
        for (int k = 0; k < nz; ++k) {
            const std::uint32_t c = column + static_cast<std::uint32_t>(k);
            if ((cell[c] & (kBlocked | kOccupied)) != kBlocked) continue;
            if (c == extends && len < 16) {
                runs.back().live = static_cast<std::uint16_t>(runs.back().live | (1u << len++));
            } else {
                runs.push_back({c, 1, static_cast<std::uint16_t>(i), static_cast<std::uint16_t>(j),
                                static_cast<std::uint16_t>(k)});
                len = 1;
            }
            extends = c + 1;
        }
    });
    // A lane leaves its run when its voxel is seen (its bit cleared in place); runs left empty
    // are dropped now and then, so a pass streams the run list once, reading.
    std::size_t dead = 0;
    for (const Eigen::Vector3f& origin : origins) {
        pass.Begin(origin);
        for (VisitRun& run : runs) {
            std::uint8_t* const c = cell + run.cell;
            const std::uint32_t live = run.live;
            // The live lanes that are not "blocked, cached hit" need a visit.
            std::uint32_t todo = ~BlockedHitLanes(c) & live;
            if (todo == 0) continue;
            std::uint32_t lost = 0;
            while (todo != 0) {
                const auto q = static_cast<std::uint32_t>(__builtin_ctz(todo));
                todo &= todo - 1u;
                const std::uint8_t b = c[q];
                if ((b & kBlocked) == 0) {
                    lost |= 1u << q;  // seen earlier in this pass (a repeat visit)
                } else if ((b & kCacheBits) == kSeen) {
                    c[q] = static_cast<std::uint8_t>(b & ~kBlocked);
                    lost |= 1u << q;
                } else if ((b & kCacheBits) == 0) {
                    if (!pass.Cast(run.cell + q, run.i, run.j, run.k + static_cast<int>(q))) {
                        c[q] = static_cast<std::uint8_t>(c[q] & ~kBlocked);
                        lost |= 1u << q;
                        // The ray cached "seen" along its path, maybe on later cells of this
                        // run that needed no visit before: read them again. (A blocked ray only
                        // turns cells to "hit", which the lanes still to do check themselves.)
                        todo = ~BlockedHitLanes(c) & live & ~((2u << q) - 1u);
                    }
                }
            }
            if (lost != 0) {
                run.live = static_cast<std::uint16_t>(live & ~lost);
                if (run.live == 0) ++dead;
            }
        }
        if (dead * 4 > runs.size()) {
            runs.erase(std::remove_if(runs.begin(), runs.end(),
                                      [](const VisitRun& r) { return r.live == 0; }),
                       runs.end());
            dead = 0;
        }
    }
    masks.invalid.resize(n);
    pass.ForEachVoxel([&](std::size_t v, std::uint32_t c, int, int, int) {
        masks.invalid[v] = (cell[c] & (kBlocked | kOccupied)) == kBlocked ? 1 : 0;
    });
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
    std::vector<std::uint32_t> order;
    ForEachVisitedColumn(grid, [&](int i, int j) {
        for (int k = 0; k < grid.dims[2]; ++k)
            order.push_back(static_cast<std::uint32_t>(grid.Linear(i, j, k)));
    });
    return order;
}

Masks ComputeMasks(const std::vector<std::uint8_t>& occupied, const GridSpec& grid,
                   const std::vector<Eigen::Vector3f>& origins, MaskMode mode) {
    if (occupied.size() != static_cast<std::size_t>(grid.NumVoxels())) {
        Fail("ray casting: ", occupied.size(), " occupancy values for a grid of ",
             grid.NumVoxels());
    }
    for (std::size_t o = 0; o < origins.size(); ++o) {
        if (!origins[o].allFinite()) Fail("ray casting: sensor origin ", o, " is not finite");
    }
    return mode == MaskMode::kOfficial ? OfficialMasks(occupied, grid, origins)
                                       : GeometricMasks(occupied, grid, origins);
}

}  // namespace occ::fusion
