#include "Downsample.hpp"

#include <array>

#include "occ/core/ClassTable.hpp"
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

LabelDownscale ParseLabelDownscale(const std::string& name) {
    if (name == "lmscnet") return LabelDownscale::kLmscnet;
    if (name == "monoscene") return LabelDownscale::kMonoScene;
    if (name == "protoocc") return LabelDownscale::kProtoOcc;
    Fail("label downscale rule '", name, "': expected lmscnet, monoscene or protoocc");
}

namespace {

// The most frequent class 1..19 of a block's histogram (lowest id on a tie), or 0 when none.
int MostFrequentClass(const std::array<int, 21>& count) {
    int best = 0, best_count = 0;
    for (int l = 1; l < ClassTable::kNumTrain; ++l) {
        const int c = count[static_cast<std::size_t>(l)];
        if (c > best_count) {
            best = l;
            best_count = c;
        }
    }
    return best;
}

std::uint8_t LmscnetBlock(const std::array<int, 21>& count) {
    // labels_downscale.py: np.unique + argmax over the classes other than 0 and 255 first.
    const int best = MostFrequentClass(count);
    if (best > 0) return static_cast<std::uint8_t>(best);
    return count[0] > 0 ? 0 : 255;
}

std::uint8_t MonoSceneBlock(const std::array<int, 21>& count, int block) {
    // _downsample_label: "empty_t > 0.95 * ds^3", then 0 only if strictly more empty than ignored.
    if (static_cast<double>(count[0] + count[20]) > 0.95 * block)
        return count[0] > count[20] ? 0 : 255;
    return static_cast<std::uint8_t>(MostFrequentClass(count));
}

std::uint8_t ProtoOccBlock(const std::array<int, 21>& count) {
    // cnn3d_decoder.downsample_voxel: a block with any class 1..19 takes the largest of them;
    // one of empty and ignored voxels only takes torch.mode of them, on a tie the smaller value.
    for (int l = ClassTable::kNumTrain - 1; l >= 1; --l)
        if (count[static_cast<std::size_t>(l)] > 0) return static_cast<std::uint8_t>(l);
    return count[20] > count[0] ? 255 : 0;
}

}  // namespace

std::vector<std::uint8_t> DownsampleLabels(const std::vector<std::uint8_t>& labels,
                                           const GridSpec& grid, int factor, LabelDownscale rule) {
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
                    ++count[l < ClassTable::kNumTrain ? l : ClassTable::kNumTrain];
                }
            }
        }
        out[c] = rule == LabelDownscale::kLmscnet     ? LmscnetBlock(count)
                 : rule == LabelDownscale::kMonoScene ? MonoSceneBlock(count, block)
                                                      : ProtoOccBlock(count);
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
