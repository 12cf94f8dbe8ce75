// occnl render: a bird's-eye PNG of a voxel frame and a mesh of its occupied voxels.
#include <cstdio>
#include <memory>

#include "ClassesOption.hpp"
#include "Commands.hpp"
#include "occ/core/Error.hpp"
#include "occ/eval/GroundTruth.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/labels/TrainIds.hpp"
#include "occ/pack/Pack.hpp"
#include "occ/viz/Mesh.hpp"
#include "occ/viz/Plugin.hpp"
#include "occ/viz/Render.hpp"

namespace occ::cli {

namespace {

struct RenderCli {
    std::string source, variant = "refined", sequence = "08", bev, mesh;
    int frame = 0;
    int scale = 3;
    bool force = false;
    ClassesOption classes;
};

void RunRender(RenderCli& o) {
    if (o.bev.empty() && o.mesh.empty())
        throw CLI::ValidationError("render: nothing to do (give --bev PNG and/or --mesh FILE)");
    for (const std::string& file : {o.bev, o.mesh}) {
        if (!file.empty()) io::CheckFileOutput(file, {o.source}, o.force);
    }
    viz::LoadVizPlugin();  // a missing or mismatched plug-in fails before any work
    const ClassTable& classes = o.classes.Get();
    std::vector<std::uint8_t> labels;
    GridSpec grid;
    std::string what;
    if (pack::IsPack(o.source)) {
        const pack::Pack p = pack::Pack::Open(o.source);
        pack::CheckClassTable(p, classes);
        const std::string seq = io::NormalizeSequence(o.sequence);
        labels = p.ReadFrame(o.variant, seq, o.frame).labels;
        grid = p.Grid();
        what = p.GetManifest().pack_id + " " + o.variant + " " + seq + "/" + io::FrameName(o.frame);
    } else {
        // A SemanticKITTI voxel directory: raw labels through the evaluation LUT, invalid -> 255.
        grid = io::ListVoxelDir(o.source).grid;  // refuses unfinished or changed outputs
        const std::string name = io::FrameName(o.frame);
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
}

}  // namespace

void RegisterRender(CLI::App& app) {
    auto o = std::make_shared<RenderCli>();
    CLI::App* cmd =
        app.add_subcommand("render", "Bird's-eye PNG and mesh (PLY / glTF) of a voxel frame");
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
    cmd->add_option("--scale", o->scale, "Pixels per voxel in the PNG")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    cmd->add_flag("--force", o->force, "Replace the PNG / mesh files when they exist");
    o->classes.AddTo(cmd);
    cmd->footer(
        "Example:\n  occnl render /data/occnl-v1 --variant asym-50 --sequence 00 --frame 0 --bev "
        "f0.png --mesh f0.glb");
    cmd->callback([o] { RunRender(*o); });
}

}  // namespace occ::cli
