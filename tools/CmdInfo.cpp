// occnl info: what a SemanticKITTI sequence directory holds, and (with --check) a full validation
// of every scan and label file.
#include <cstdio>
#include <map>
#include <memory>
#include <optional>

#include "ClassesOption.hpp"
#include "Commands.hpp"
#include "Progress.hpp"
#include "occ/core/Error.hpp"
#include "occ/fusion/VoxelRelease.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/Png.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::cli {

namespace {

struct InfoOptions {
    std::string sequence_dir;
    bool check = false;
    ClassesOption classes;
};

// Label ids not in the class table: how many of each, and where each was first seen.
struct UnknownIds {
    struct Seen {
        long long count = 0;
        std::string first;
    };
    std::map<std::uint16_t, Seen> ids;
    void Add(std::uint16_t raw, const std::filesystem::path& file, std::size_t index) {
        Seen& s = ids[raw];
        if (s.count++ == 0) s.first = io::ShortPath(file) + " #" + std::to_string(index);
    }
    void Throw(const std::string& where, const char* what) const {
        if (ids.empty()) return;
        std::string list;
        for (const auto& [raw, s] : ids) {
            list += Str(list.empty() ? "" : ", ", raw, " (", s.count, " ", what,
                        s.count == 1 ? "" : "s", ", first ", s.first, ")");
        }
        Fail(where, ": ", ids.size(), " semantic id", ids.size() == 1 ? "" : "s",
             " not in the class table: ", list);
    }
};

// image_2/: how many images, and the size of the first (the reference the check compares with).
struct ImageSummary {
    int count = 0;
    std::optional<io::PngHeader> first;
    std::string first_error;
};

ImageSummary SummariseImages(const io::KittiSequence& seq) {
    ImageSummary s;
    if (!seq.HasImages()) return s;
    const std::vector<int> frames = io::ListFrames(seq.Dir() / "image_2", ".png");
    s.count = static_cast<int>(frames.size());
    if (frames.empty()) return s;
    try {
        s.first = io::ReadPngHeader(seq.ImagePath(std::min(frames.front(), seq.NumScans() - 1)));
    } catch (const Error& e) {
        s.first_error = e.what();
    }
    return s;
}

void PrintImages(const io::KittiSequence& seq, const ImageSummary& s) {
    if (!seq.HasImages()) {
        std::printf("image_2/      absent (camera models need it)\n");
        return;
    }
    std::printf("image_2/      %d of %d scans", s.count, seq.NumScans());
    if (s.first)
        std::printf(", %d x %d %s", s.first->width, s.first->height, s.first->Describe().c_str());
    std::printf("\n");
    const auto p2 = seq.GetCalib().matrices.find("P2");
    std::printf("P2            %s\n",
                p2 == seq.GetCalib().matrices.end()
                    ? "missing from calib.txt"
                    : Str("focal ", p2->second(0, 0), " px, principal point (", p2->second(0, 2),
                          ", ", p2->second(1, 2), ")")
                          .c_str());
}

// Decodes the image of every voxel frame and compares its size with the sequence's first image;
// every problem is listed, then one error names them all.
void CheckImages(const io::KittiSequence& seq, const ImageSummary& s, Progress& bar, int offset) {
    if (!seq.HasImages()) return;
    std::vector<std::string> problems;
    if (!s.first_error.empty()) problems.push_back(s.first_error);
    if (seq.GetCalib().matrices.count("P2") == 0)
        problems.push_back(io::ShortPath(seq.Dir() / "calib.txt") + ": no P2 line");
    const std::vector<int> frames = seq.VoxelFrames();
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const std::filesystem::path path = seq.ImagePath(frames[i]);
        std::error_code ec;
        if (!std::filesystem::is_regular_file(path, ec)) {
            problems.push_back(io::ShortPath(path) + ": missing");
        } else {
            try {
                const io::RgbImage img = io::ReadRgbPng(path);
                if (s.first && (img.width != s.first->width || img.height != s.first->height))
                    problems.push_back(Str(io::ShortPath(path), ": ", img.width, " x ", img.height,
                                           ", but the sequence's images are ", s.first->width,
                                           " x ", s.first->height));
            } catch (const Error& e) {
                problems.push_back(e.what());
            }
        }
        bar.Update(offset + static_cast<int>(i) + 1);
    }
    if (problems.empty()) return;
    std::string list;
    for (std::size_t i = 0; i < problems.size() && i < 20; ++i)
        list += (i ? "; " : "") + problems[i];
    if (problems.size() > 20) list += Str("; and ", problems.size() - 20, " more");
    Fail(seq.Name(), "/image_2: ", problems.size(), " bad image", problems.size() == 1 ? "" : "s",
         " of ", frames.size(), " voxel frames: ", list);
}

void RunInfo(InfoOptions& opt) {
    const io::KittiSequence seq = io::KittiSequence::Open(opt.sequence_dir);
    const ClassTable& classes = opt.classes.Get();
    double path_length = 0.0;
    for (int s = 1; s < seq.NumScans(); ++s) {
        path_length += (seq.Pose(s).block<3, 1>(0, 3) - seq.Pose(s - 1).block<3, 1>(0, 3)).norm();
    }
    std::printf("sequence      %s (%s)\n", seq.Name().c_str(), seq.Dir().string().c_str());
    std::printf("scans         %d\n", seq.NumScans());
    std::printf("voxel frames  %zu (every 5th scan from 0)\n", seq.VoxelFrames().size());
    std::printf("point labels  %s\n", seq.HasLabels() ? "yes" : "no (unlabelled split)");
    std::printf("times         %s\n", seq.HasTimes() ? "yes" : "no");
    std::printf("trajectory    %.1f m\n", path_length);
    std::error_code ec;
    std::printf("voxels/       %s\n",
                std::filesystem::is_directory(seq.Dir() / "voxels", ec) ? "present" : "absent");
    const ImageSummary images = SummariseImages(seq);
    PrintImages(seq, images);
    if (!opt.check) return;

    long long points = 0;
    std::vector<long long> per_class(65536, 0);
    // Ids not in the class table are counted over the whole sequence, so one run lists them all.
    UnknownIds unknown_points, unknown_voxels;
    const std::filesystem::path voxels = seq.Dir() / "voxels";
    std::vector<int> voxel_frames;
    if (std::filesystem::is_directory(voxels, ec)) {
        io::CheckVoxelsOfSequence(voxels, seq);  // a voxelize output of another sequence
        voxel_frames = io::ListFrames(voxels, ".label");
    }
    const int image_checks = seq.HasImages() ? static_cast<int>(seq.VoxelFrames().size()) : 0;
    Progress bar("checking", seq.NumScans() + static_cast<int>(voxel_frames.size()) + image_checks);
    for (int s = 0; s < seq.NumScans(); ++s) {
        const io::LabeledScan scan = seq.Load(s);
        points += scan.points.rows();
        if (seq.HasLabels()) {
            for (std::size_t n = 0; n < scan.labels.size(); ++n) {
                const std::uint16_t raw = SemanticOf(scan.labels[n]);
                ++per_class[raw];
                if (!classes.IsKnown(raw)) unknown_points.Add(raw, seq.LabelPath(s), n);
            }
        }
        bar.Update(s + 1);
    }
    // voxels/: every frame's four files, with their sizes, and its labels.
    const GridSpec grid =
        voxel_frames.empty() ? GridSpec::SemanticKitti() : io::GridOfVoxelDir(voxels);
    for (std::size_t i = 0; i < voxel_frames.size(); ++i) {
        const std::string name = io::FrameName(voxel_frames[i]);
        const VoxelFrame f = io::ReadVoxelFrame(voxels, name, grid);
        for (std::size_t v = 0; v < f.labels.size(); ++v) {
            if (!classes.IsKnown(f.labels[v]))
                unknown_voxels.Add(f.labels[v], voxels / (name + ".label"), v);
        }
        bar.Update(seq.NumScans() + static_cast<int>(i) + 1);
    }
    CheckImages(seq, images, bar, seq.NumScans() + static_cast<int>(voxel_frames.size()));
    // Which release voxels/ is: the .bin of a few frames against their scans voxelized here.
    const fusion::ReleaseCheck release =
        voxel_frames.empty() ? fusion::ReleaseCheck{} : fusion::CheckVoxelRelease(seq, voxels);
    bar.Finish();
    unknown_points.Throw(seq.Name() + "/labels", "point");
    unknown_voxels.Throw(seq.Name() + "/voxels", "voxel");
    std::printf("points        %lld (%.0f per scan)\n", points,
                static_cast<double>(points) / seq.NumScans());
    if (!voxel_frames.empty())
        std::printf(
            "voxel files   %zu frames, each with .bin .label .invalid .occluded of the right "
            "size\n",
            voxel_frames.size());
    if (seq.HasLabels()) {
        std::printf("labels by raw class:\n");
        for (const RawClass& c : classes.RawClasses()) {
            if (per_class[c.raw] == 0) continue;
            std::printf(
                "  %3u %-22s %12lld  %6.2f %%\n", unsigned{c.raw}, c.name.c_str(), per_class[c.raw],
                100.0 * static_cast<double>(per_class[c.raw]) / static_cast<double>(points));
        }
    }
    if (seq.HasImages())
        std::printf("images        %zu voxel frames' images decoded, all %d x %d 8-bit RGB\n",
                    seq.VoxelFrames().size(), images.first->width, images.first->height);
    if (!voxel_frames.empty()) {
        if (release.release == fusion::VoxelRelease::kShifted ||
            release.release == fusion::VoxelRelease::kMixed)
            Fail(release.Describe(voxels));
        std::printf("voxel release %s\n", release.Describe(voxels).c_str());
    }
    std::printf("check         ok: every scan, label, voxel file and image is valid\n");
}

}  // namespace

void RegisterInfo(CLI::App& app) {
    auto opt = std::make_shared<InfoOptions>();
    CLI::App* cmd = app.add_subcommand("info", "Summarise (and with --check validate) a sequence");
    cmd->add_option("SEQUENCE_DIR", opt->sequence_dir,
                    "A sequence directory, e.g. ROOT/sequences/08")
        ->required();
    cmd->add_flag("--check", opt->check, "Read every scan and label file and validate it");
    opt->classes.AddTo(cmd);
    cmd->footer("Example:\n  occnl info /data/kitti/dataset/sequences/08 --check");
    cmd->callback([opt] { RunInfo(*opt); });
}

}  // namespace occ::cli
