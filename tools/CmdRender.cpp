// occnl render: a bird's-eye PNG of a voxel frame and a mesh of its occupied voxels.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>

#include "ClassesOption.hpp"
#include "Commands.hpp"
#include "occ/camera/Pinhole.hpp"
#include "occ/core/Error.hpp"
#include "occ/eval/GroundTruth.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/io/Png.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/labels/TrainIds.hpp"
#include "occ/pack/Pack.hpp"
#include "occ/viz/Mesh.hpp"
#include "occ/viz/Plugin.hpp"
#include "occ/viz/Render.hpp"

namespace occ::cli {

namespace {

struct RenderCli {
    std::string source, variant = "refined", sequence = "08", bev, mesh, camera, input;
    int frame = 0;
    int scale = 3;
    double alpha = 0.6;
    bool force = false;
    ClassesOption classes;
};

// --camera needs the frame's sequence: ROOT/sequences/XX from --input, or (for a dataset's own
// voxels/ directory) the directory that holds it.
io::KittiSequence CameraSequence(const RenderCli& o) {
    if (!o.input.empty())
        return io::KittiSequence::Open(std::filesystem::path(o.input) / "sequences" /
                                       io::NormalizeSequence(o.sequence));
    if (pack::IsPack(o.source))
        throw CLI::ValidationError(
            "render --camera: give --input ROOT, the dataset with sequences/XX/image_2 and "
            "calib.txt of the pack's frames");
    const std::filesystem::path dir = std::filesystem::absolute(o.source).lexically_normal();
    const std::filesystem::path owner =
        (dir.filename().empty() ? dir.parent_path() : dir).parent_path();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(owner / "calib.txt", ec))
        throw CLI::ValidationError("render --camera: " + o.source +
                                   " is not inside a sequence directory (no calib.txt beside it); "
                                   "give --input ROOT and --sequence XX");
    return io::KittiSequence::Open(owner);
}

void RenderCamera(const RenderCli& o, const io::KittiSequence& seq,
                  const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                  const ClassTable& classes, const std::string& what) {
    if (!seq.HasImages())
        Fail(io::ShortPath(seq.Dir() / "image_2"), ": missing (render --camera draws over it)");
    const io::RgbImage photo = io::ReadRgbPng(seq.ImagePath(o.frame));
    const camera::Pinhole cam(seq.P2(), seq.GetCalib().Tr(), photo.width, photo.height);
    const std::vector<std::uint8_t> pixels = camera::VisibleVoxelClasses(labels, grid, cam);
    const auto visible =
        std::count_if(pixels.begin(), pixels.end(), [](std::uint8_t l) { return l != 255; });
    viz::RenderCameraOverlay(photo, pixels, classes, o.alpha,
                             what + " over " + io::ShortPath(seq.ImagePath(o.frame)), o.camera);
    std::printf("%s: camera view (%d x %d, %.1f %% of pixels show a voxel) -> %s\n", what.c_str(),
                photo.width, photo.height,
                100.0 * static_cast<double>(visible) / static_cast<double>(pixels.size()),
                o.camera.c_str());
}

void RunRender(RenderCli& o) {
    if (o.bev.empty() && o.mesh.empty() && o.camera.empty())
        throw CLI::ValidationError(
            "render: nothing to do (give --bev PNG, --mesh FILE and/or --camera PNG)");
    // The sequence with image_2 and calib.txt, needed only for --camera; opened before any work.
    std::optional<io::KittiSequence> seq;
    if (!o.camera.empty()) seq = CameraSequence(o);
    std::vector<std::filesystem::path> inputs = {o.source};
    if (seq) inputs.push_back(seq->Dir());
    for (const std::string& file : {o.bev, o.mesh, o.camera}) {
        if (!file.empty()) io::CheckFileOutput(file, inputs, o.force);
    }
    viz::LoadVizPlugin();  // a missing or mismatched plug-in fails before any work
    const ClassTable& classes = o.classes.Get();
    std::vector<std::uint8_t> labels;
    GridSpec grid;
    std::string what;
    if (pack::IsPack(o.source)) {
        const pack::Pack p = pack::Pack::Open(o.source);
        pack::CheckClassTable(p, classes);
        const std::string name = io::NormalizeSequence(o.sequence);
        labels = p.ReadFrame(o.variant, name, o.frame).labels;
        grid = p.Grid();
        what =
            p.GetManifest().pack_id + " " + o.variant + " " + name + "/" + io::FrameName(o.frame);
    } else {
        // A SemanticKITTI voxel directory: raw labels through the evaluation LUT, invalid -> 255.
        grid = io::ListVoxelDir(o.source).grid;  // refuses unfinished or changed outputs
        const std::string name = io::FrameName(o.frame);
        if (seq) io::CheckVoxelsOfSequence(o.source, *seq);
        const VoxelFrame v = io::ReadVoxelFrame(o.source, name, grid, {"bin", "occluded"});
        labels = labels::TrainIds(v.labels, v.invalid, classes);
        what = io::ShortPath(std::filesystem::path(o.source) / (name + ".label"));
    }
    if (!o.bev.empty()) {
        viz::RenderBirdsEye(labels, grid, classes, o.bev, o.scale);
        std::printf("%s: bird's-eye view -> %s\n", what.c_str(), o.bev.c_str());
    }
    if (!o.mesh.empty()) {
        const std::size_t faces = viz::WriteVoxelMesh(labels, grid, classes, o.mesh);
        std::printf("%s: %zu triangles -> %s\n", what.c_str(), faces, o.mesh.c_str());
    }
    if (seq) RenderCamera(o, *seq, labels, grid, classes, what);
}

}  // namespace

void RegisterRender(CLI::App& app) {
    auto o = std::make_shared<RenderCli>();
    CLI::App* cmd = app.add_subcommand(
        "render", "Bird's-eye PNG, mesh (PLY / glTF) and camera overlay of a voxel frame");
    cmd->add_option("SOURCE", o->source,
                    "An OccNL pack, or a directory of SemanticKITTI voxel frames")
        ->required();
    cmd->add_option("--frame", o->frame, "Frame number")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_option("--sequence", o->sequence, "Sequence (packs)")->capture_default_str();
    cmd->add_option("--variant", o->variant, "Variant (packs)")->capture_default_str();
    cmd->add_option("--bev", o->bev,
                    "Write a bird's-eye PNG (class colours of the top voxel of each column)");
    cmd->add_option("--mesh", o->mesh,
                    "Write the occupied voxels as a mesh: .ply, .glb or .gltf (MeshLab, Blender)");
    cmd->add_option("--camera", o->camera,
                    "Write the frame's voxels over its image_2 photo (P2 and Tr of calib.txt; "
                    "occluded voxels left out)");
    cmd->add_option("--input", o->input,
                    "Dataset root with sequences/XX/{image_2,calib.txt} (--camera; needed for "
                    "packs, default for a voxels/ directory: its sequence)");
    cmd->add_option("--alpha", o->alpha, "Opacity of the class colours over the photo (--camera)")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    cmd->add_option("--scale", o->scale, "Pixels per voxel in the PNG")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    cmd->add_flag("--force", o->force, "Replace the PNG / mesh files when they exist");
    o->classes.AddTo(cmd);
    cmd->footer(
        "Example:\n  occnl render /data/occnl-v1 --variant asym-50 --sequence 00 --frame 0 --bev "
        "f0.png --mesh f0.glb\n"
        "  occnl render /data/kitti/dataset/sequences/08/voxels --frame 0 --camera f0-camera.png\n"
        "  occnl render /data/occnl-v1 --sequence 08 --frame 0 --camera f0.png --input "
        "/data/kitti/dataset");
    cmd->callback([o] { RunRender(*o); });
}

}  // namespace occ::cli
