#include "occ/labels/Scpnet.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/PoseIo.hpp"

namespace occ::labels {

namespace {

// A text line's numbers as Python's float() reads them (correctly rounded doubles).
std::vector<double> Doubles(const std::string& text) {
    std::vector<double> v;
    const char* p = text.c_str();
    char* end = nullptr;
    for (double x = std::strtod(p, &end); end != p; x = std::strtod(p, &end)) {
        v.push_back(x);
        p = end;
    }
    return v;
}

Eigen::Matrix4d Homogeneous12(const std::vector<double>& v, const std::string& what) {
    if (v.size() != 12) Fail(what, ": expected 12 numbers, got ", v.size());
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(4 * r + c)];
    }
    m(3, 3) = 1.0;
    return m;
}

// pc_dataset.py parse_calibration / parse_poses: inv(Tr) (P Tr) in float64, then float32.
std::vector<Eigen::Matrix4f> ReadScpnetPoses(const io::KittiSequence& seq) {
    Eigen::Matrix4d tr = Eigen::Matrix4d::Identity();
    bool found = false;
    std::istringstream calib(io::ReadText(seq.Dir() / "calib.txt"));
    for (std::string line; std::getline(calib, line);) {
        const auto colon = line.find(':');
        if (colon == std::string::npos || line.substr(0, colon) != "Tr") continue;
        tr = Homogeneous12(Doubles(line.substr(colon + 1)), io::ShortPath(seq.Dir() / "calib.txt"));
        found = true;
    }
    if (!found) Fail(io::ShortPath(seq.Dir() / "calib.txt"), ": ", io::kNoTrLine);
    const Eigen::Matrix4d tr_inv = tr.inverse();
    std::vector<Eigen::Matrix4f> poses;
    std::istringstream text(io::ReadText(seq.Dir() / "poses.txt"));
    for (std::string line; std::getline(text, line);) {
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        const Eigen::Matrix4d p =
            Homogeneous12(Doubles(line), io::ShortPath(seq.Dir() / "poses.txt"));
        const Eigen::Matrix4d inner = p * tr;
        poses.push_back((tr_inv * inner).cast<float>());
    }
    return poses;
}

// SCPNet's volume, before its x shift (the config's min/max_volume_space).
struct Volume {
    double lo[3], hi[3];
};

Volume ScpnetVolume(const GridSpec& grid) {
    if (grid == GridSpec::SemanticKitti()) return {{0.0, -25.6, -2.0}, {51.2, 25.6, 4.4}};
    Volume v{};
    for (int a = 0; a < 3; ++a) {
        const auto u = static_cast<std::size_t>(a);
        v.lo[a] = static_cast<double>(grid.origin[a]);
        v.hi[a] = v.lo[a] + static_cast<double>(grid.voxel_size) * grid.dims[u];
    }
    return v;
}

// Each point's voxel index (i, j, k), or a negative i for a point that is cut.
std::vector<std::array<int, 3>> PointVoxels(const ScpnetPoints& pts, const GridSpec& grid,
                                            bool scpnet_grid) {
    const std::size_t n = pts.labels.size();
    std::vector<std::array<int, 3>> out(n, {-1, -1, -1});
    if (!scpnet_grid) {
        for (std::size_t p = 0; p < n; ++p) {
            const auto v = grid.VoxelOf(
                Eigen::Vector3f(pts.xyz[3 * p], pts.xyz[3 * p + 1], pts.xyz[3 * p + 2]));
            if (v) out[p] = {(*v)[0], (*v)[1], (*v)[2]};
        }
        return out;
    }
    const Volume vol = ScpnetVolume(grid);
    // The cut compares float32 coordinates with the bounds as float32 (NumPy 1.x value-based
    // casting of a float64 scalar against a float32 array).
    float lo32[3], hi32[3];
    for (int a = 0; a < 3; ++a) {
        lo32[a] = static_cast<float>(vol.lo[a]);
        hi32[a] = static_cast<float>(vol.hi[a]);
    }
    // trans_x: the x range is centred; the point's x is shifted in float32, the bounds in float64.
    const double x_bias = (vol.hi[0] - vol.lo[0]) / 2;
    const float x_bias32 = static_cast<float>(x_bias);
    double min_b[3] = {vol.lo[0] - x_bias, vol.lo[1], vol.lo[2]};
    double max_b[3] = {vol.hi[0] - x_bias, vol.hi[1], vol.hi[2]};
    double interval[3];
    for (int a = 0; a < 3; ++a)
        interval[a] =
            (max_b[a] - min_b[a]) / static_cast<double>(grid.dims[static_cast<std::size_t>(a)] - 1);
    for (std::size_t p = 0; p < n; ++p) {
        float x[3] = {pts.xyz[3 * p], pts.xyz[3 * p + 1], pts.xyz[3 * p + 2]};
        bool cut = false;
        for (int a = 0; a < 3; ++a) cut = cut || x[a] < lo32[a] || x[a] > hi32[a];
        if (cut) continue;
        x[0] = x[0] - x_bias32;
        for (int a = 0; a < 3; ++a) {
            const double c = std::clamp(static_cast<double>(x[a]), min_b[a], max_b[a]);
            out[p][static_cast<std::size_t>(a)] =
                static_cast<int>(std::floor((c - min_b[a]) / interval[a]));
        }
    }
    return out;
}

}  // namespace

const std::vector<std::string>& ScpnetQuirkNames() {
    static const std::vector<std::string> names = {"slab", "exclusive-bounds", "scpnet-grid",
                                                   "semantic-groups"};
    return names;
}

ScpnetQuirks ScpnetQuirksWithout(const std::vector<std::string>& off) {
    ScpnetQuirks q;
    for (const std::string& name : off) {
        if (name == "slab") {
            q.slab = false;
        } else if (name == "exclusive-bounds") {
            q.exclusive_bounds = false;
        } else if (name == "scpnet-grid") {
            q.scpnet_grid = false;
        } else if (name == "semantic-groups") {
            q.semantic_groups = false;
        } else {
            Fail("unknown SCPNet quirk '", name,
                 "' (slab, exclusive-bounds, scpnet-grid, semantic-groups)");
        }
    }
    return q;
}

std::vector<std::uint8_t> CompletionTrainIds(const std::vector<std::uint16_t>& raw,
                                             const ClassTable& classes) {
    std::vector<std::uint8_t> out(raw.size());
    for (std::size_t v = 0; v < raw.size(); ++v) {
        const std::uint8_t t = classes.TrainId(raw[v]);
        out[v] = raw[v] == 0 ? std::uint8_t{0} : t == 0 ? ClassTable::kIgnore : t;
    }
    return out;
}

std::vector<Eigen::Matrix4f> ScpnetPoses(const io::KittiSequence& seq) {
    std::vector<Eigen::Matrix4f> poses = ReadScpnetPoses(seq);
    if (static_cast<int>(poses.size()) != seq.NumScans())
        Fail(io::ShortPath(seq.Dir() / "poses.txt"), ": ", poses.size(), " poses for ",
             seq.NumScans(), " scans");
    return poses;
}

ScpnetPoints ScpnetFusePoints(const io::KittiSequence& seq, int frame, int following) {
    return ScpnetFusePoints(seq, ScpnetPoses(seq), frame, following);
}

ScpnetPoints ScpnetFusePoints(const io::KittiSequence& seq,
                              const std::vector<Eigen::Matrix4f>& poses, int frame, int following) {
    if (!seq.HasLabels())
        Fail(io::ShortPath(seq.Dir() / "labels", 2),
             ": missing; SCPNet's rectification needs point labels");
    if (static_cast<int>(poses.size()) != seq.NumScans() || frame < 0 || frame >= seq.NumScans())
        Fail(seq.Name(), ": frame ", frame, " and ", poses.size(), " poses for ", seq.NumScans(),
             " scans");
    ScpnetPoints out;
    const Eigen::Matrix4f& p0 = poses[static_cast<std::size_t>(frame)];
    for (int t = frame; t <= frame + following && t < seq.NumScans(); ++t) {
        const io::LabeledScan scan = seq.Load(t);
        const Eigen::Matrix4f& p = poses[static_cast<std::size_t>(t)];
        for (Eigen::Index n = 0; n < scan.points.rows(); ++n) {
            const float h[4] = {scan.points(n, 0), scan.points(n, 1), scan.points(n, 2), 1.0f};
            if (t == frame) {
                out.xyz.insert(out.xyz.end(), {h[0], h[1], h[2]});
            } else {
                // fuse_multi_scan: world = h P^T summed over j in order; then (world - t0) R0.
                float world[3], local[3];
                for (int i = 0; i < 3; ++i) {
                    float s = h[0] * p(i, 0);
                    for (int j = 1; j < 4; ++j) s = s + h[j] * p(i, j);
                    world[i] = s - p0(i, 3);
                }
                for (int i = 0; i < 3; ++i) {
                    float s = world[0] * p0(0, i);
                    for (int j = 1; j < 3; ++j) s = s + world[j] * p0(j, i);
                    local[i] = s;
                }
                out.xyz.insert(out.xyz.end(), {local[0], local[1], local[2]});
            }
            out.labels.push_back(scan.labels[static_cast<std::size_t>(n)]);
        }
    }
    return out;
}

void ScpnetRectify(std::vector<std::uint8_t>& train, const ScpnetPoints& points,
                   const GridSpec& grid, const ScpnetQuirks& quirks) {
    if (train.size() != static_cast<std::size_t>(grid.NumVoxels()))
        Fail("scpnet rectification: ", train.size(), " labels for the grid ", grid.Describe());
    const std::vector<std::array<int, 3>> vox = PointVoxels(points, grid, quirks.scpnet_grid);
    const std::size_t n = points.labels.size();
    // The point's class: that of its voxel before any change (segmentation_label).
    std::vector<int> seg(n, -1);
    for (std::size_t p = 0; p < n; ++p) {
        if (vox[p][0] >= 0)
            seg[p] = train[static_cast<std::size_t>(grid.Linear(vox[p][0], vox[p][1], vox[p][2]))];
    }
    const int nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
    for (const std::uint8_t c : kScpnetDynamic) {
        std::map<std::uint32_t, std::pair<std::array<int, 3>, std::array<int, 3>>> boxes;
        for (std::size_t p = 0; p < n; ++p) {
            if (seg[p] != c) continue;
            const std::uint32_t key =
                quirks.semantic_groups ? (points.labels[p] & 0xFFFFu) : points.labels[p];
            auto [it, fresh] = boxes.try_emplace(key, vox[p], vox[p]);
            for (std::size_t a = 0; a < 3 && !fresh; ++a) {
                it->second.first[a] = std::min(it->second.first[a], vox[p][a]);
                it->second.second[a] = std::max(it->second.second[a], vox[p][a]);
            }
        }
        std::size_t of_class = 0;
        for (const std::uint8_t t : train) of_class += t == c ? 1 : 0;
        if (boxes.empty()) {
            if (quirks.slab) {
                // voxel_label[pos] = 255 with pos the class's 0/1 integer array indexes the first
                // axis: slab x = 0 when some voxel is not of the class, x = 1 when some voxel is.
                for (const int i : {0, 1}) {
                    if ((i == 0 && of_class == train.size()) || (i == 1 && of_class == 0)) continue;
                    for (int j = 0; j < ny; ++j) {
                        for (int k = 0; k < nz; ++k)
                            train[static_cast<std::size_t>(grid.Linear(i, j, k))] = 255;
                    }
                }
            } else {
                for (std::uint8_t& t : train) t = t == c ? std::uint8_t{255} : t;
            }
            continue;
        }
        if (of_class == 0)
            continue;  // the released code re-applies the previous class's set: a no-op
        std::vector<std::uint8_t> mask(train.size(), 0);
        const int extra = quirks.exclusive_bounds ? 0 : 1;
        for (const auto& [key, box] : boxes) {
            const auto& [lo, hi] = box;
            for (int i = lo[0]; i < std::min(nx, hi[0] + extra); ++i) {
                for (int j = lo[1]; j < std::min(ny, hi[1] + extra); ++j) {
                    for (int k = lo[2]; k < std::min(nz, hi[2] + extra); ++k)
                        mask[static_cast<std::size_t>(grid.Linear(i, j, k))] = 1;
                }
            }
        }
        for (std::size_t v = 0; v < train.size(); ++v) {
            if (train[v] == c && mask[v] == 0) train[v] = 255;
        }
    }
}

}  // namespace occ::labels
