#include "Downsample.hpp"

#include <array>

#include "occ/core/Error.hpp"

namespace occ::train {

GridSpec Coarsen(const GridSpec& grid, int factor) {
    if (factor < 1) Fail("downsample factor ", factor, " must be >= 1");
    GridSpec g = grid;
    for (int a = 0; a < 3; ++a) {
        const auto u = static_cast<std::size_t>(a);
        if (grid.dims[u] % factor != 0)
            Fail("downsample factor ", factor, " does not divide the grid ", grid.Describe());
        g.dims[u] = grid.dims[u] / factor;
    }
    g.voxel_size = grid.voxel_size * static_cast<float>(factor);
    return g;
}

namespace {

template <typename F>
void ForBlocks(const GridSpec& fine, int factor, F&& f) {
    const GridSpec coarse = Coarsen(fine, factor);
    for (int i = 0; i < coarse.dims[0]; ++i) {
        for (int j = 0; j < coarse.dims[1]; ++j) {
            for (int k = 0; k < coarse.dims[2]; ++k) {
                f(static_cast<std::size_t>(coarse.Linear(i, j, k)), i * factor, j * factor,
                  k * factor);
            }
        }
    }
}

}  // namespace

std::vector<std::uint8_t> DownsampleLabels(const std::vector<std::uint8_t>& labels,
                                           const GridSpec& grid, int factor) {
    if (labels.size() != static_cast<std::size_t>(grid.NumVoxels()))
        Fail("downsample: labels do not fit the grid");
    if (factor == 1) return labels;
    const GridSpec coarse = Coarsen(grid, factor);
    std::vector<std::uint8_t> out(static_cast<std::size_t>(coarse.NumVoxels()));
    const int block = factor * factor * factor;
    ForBlocks(grid, factor, [&](std::size_t c, int i0, int j0, int k0) {
        std::array<int, 21> count{};
        for (int i = i0; i < i0 + factor; ++i) {
            for (int j = j0; j < j0 + factor; ++j) {
                for (int k = k0; k < k0 + factor; ++k) {
                    const std::uint8_t l = labels[static_cast<std::size_t>(grid.Linear(i, j, k))];
                    ++count[l < 20 ? l : 20];
                }
            }
        }
        const int empty_or_ignored = count[0] + count[20];
        if (static_cast<double>(empty_or_ignored) > 0.95 * block) {
            out[c] = count[0] >= count[20] ? 0 : 255;
            return;
        }
        int best = 1;
        for (int l = 2; l < 20; ++l) {
            if (count[static_cast<std::size_t>(l)] > count[static_cast<std::size_t>(best)])
                best = l;
        }
        out[c] = static_cast<std::uint8_t>(best);
    });
    return out;
}

std::vector<std::uint8_t> DownsampleOccupancy(const std::vector<std::uint8_t>& occupied,
                                              const GridSpec& grid, int factor) {
    if (occupied.size() != static_cast<std::size_t>(grid.NumVoxels()))
        Fail("downsample: occupancy does not fit the grid");
    if (factor == 1) return occupied;
    const GridSpec coarse = Coarsen(grid, factor);
    std::vector<std::uint8_t> out(static_cast<std::size_t>(coarse.NumVoxels()), 0);
    ForBlocks(grid, factor, [&](std::size_t c, int i0, int j0, int k0) {
        for (int i = i0; i < i0 + factor; ++i) {
            for (int j = j0; j < j0 + factor; ++j) {
                for (int k = k0; k < k0 + factor; ++k) {
                    if (occupied[static_cast<std::size_t>(grid.Linear(i, j, k))] != 0) {
                        out[c] = 1;
                        return;
                    }
                }
            }
        }
    });
    return out;
}

std::vector<std::uint8_t> Upsample(const std::vector<std::uint8_t>& coarse_values,
                                   const GridSpec& fine, int factor) {
    const GridSpec coarse = Coarsen(fine, factor);
    if (coarse_values.size() != static_cast<std::size_t>(coarse.NumVoxels()))
        Fail("upsample: values do not fit the grid");
    std::vector<std::uint8_t> out(static_cast<std::size_t>(fine.NumVoxels()));
    for (int i = 0; i < fine.dims[0]; ++i) {
        for (int j = 0; j < fine.dims[1]; ++j) {
            for (int k = 0; k < fine.dims[2]; ++k) {
                out[static_cast<std::size_t>(fine.Linear(i, j, k))] =
                    coarse_values[static_cast<std::size_t>(
                        coarse.Linear(i / factor, j / factor, k / factor))];
            }
        }
    }
    return out;
}

}  // namespace occ::train
