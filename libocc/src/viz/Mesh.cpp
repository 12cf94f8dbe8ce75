// The only translation unit that includes assimp.
#include <assimp/scene.h>
#include <unistd.h>

#include <assimp/Exporter.hpp>
#include <memory>

#include "occ/core/Error.hpp"
#include "occ/io/OutputDir.hpp"
#include "viz/Backend.hpp"

namespace occ::viz::backend {

std::size_t WriteVoxelMesh(const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                           const ClassTable& classes, const std::filesystem::path& path) {
    if (labels.size() != static_cast<std::size_t>(grid.NumVoxels()))
        Fail("mesh: labels do not fit the grid ", grid.Describe());
    const std::string ext = path.extension().string();
    const char* format = ext == ".ply"    ? "plyb"
                         : ext == ".glb"  ? "glb2"
                         : ext == ".gltf" ? "gltf2"
                                          : nullptr;
    if (format == nullptr)
        Fail(path.string(), ": unknown mesh format '", ext, "' (use .ply, .glb or .gltf)");
    const auto occupied = [&](int i, int j, int k) {
        if (i < 0 || j < 0 || k < 0 || i >= grid.dims[0] || j >= grid.dims[1] || k >= grid.dims[2])
            return false;
        const std::uint8_t l = labels[static_cast<std::size_t>(grid.Linear(i, j, k))];
        return l >= 1 && l < ClassTable::kNumTrain;
    };
    // Faces: normal axis a, side s (0 = -, 1 = +); the quad's corners in unit-cube coordinates.
    static const int kCorners[6][4][3] = {
        {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}}, {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}},
        {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}}, {{0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0}},
        {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}}, {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}};
    static const int kStep[6][3] = {{-1, 0, 0}, {1, 0, 0},  {0, -1, 0},
                                    {0, 1, 0},  {0, 0, -1}, {0, 0, 1}};
    std::vector<aiVector3D> vertices;
    std::vector<aiColor4D> colours;
    for (int i = 0; i < grid.dims[0]; ++i) {
        for (int j = 0; j < grid.dims[1]; ++j) {
            for (int k = 0; k < grid.dims[2]; ++k) {
                if (!occupied(i, j, k)) continue;
                const Rgb c =
                    classes.TrainRgb(labels[static_cast<std::size_t>(grid.Linear(i, j, k))]);
                const aiColor4D colour(c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f, 1.0f);
                for (int f = 0; f < 6; ++f) {
                    if (occupied(i + kStep[f][0], j + kStep[f][1], k + kStep[f][2])) continue;
                    for (const auto& corner : kCorners[f]) {
                        vertices.emplace_back(
                            grid.origin.x() + static_cast<float>(i + corner[0]) * grid.voxel_size,
                            grid.origin.y() + static_cast<float>(j + corner[1]) * grid.voxel_size,
                            grid.origin.z() + static_cast<float>(k + corner[2]) * grid.voxel_size);
                        colours.push_back(colour);
                    }
                }
            }
        }
    }
    if (vertices.empty()) Fail(path.string(), ": the frame has no occupied voxel to mesh");
    const std::size_t quads = vertices.size() / 4;
    // The scene owns its arrays (aiScene's destructor deletes them).
    auto scene = std::make_unique<aiScene>();
    scene->mRootNode = new aiNode();
    scene->mRootNode->mNumMeshes = 1;
    scene->mRootNode->mMeshes = new unsigned int[1]{0};
    scene->mNumMaterials = 1;
    scene->mMaterials = new aiMaterial* [1] { new aiMaterial() };
    scene->mNumMeshes = 1;
    scene->mMeshes = new aiMesh* [1] { new aiMesh() };
    aiMesh* mesh = scene->mMeshes[0];
    mesh->mName = "occupied voxels";
    mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    mesh->mMaterialIndex = 0;
    mesh->mNumVertices = static_cast<unsigned int>(vertices.size());
    mesh->mVertices = new aiVector3D[vertices.size()];
    mesh->mColors[0] = new aiColor4D[vertices.size()];
    std::copy(vertices.begin(), vertices.end(), mesh->mVertices);
    std::copy(colours.begin(), colours.end(), mesh->mColors[0]);
    mesh->mNumFaces = static_cast<unsigned int>(2 * quads);
    mesh->mFaces = new aiFace[2 * quads];
    for (std::size_t q = 0; q < quads; ++q) {
        const auto b = static_cast<unsigned int>(4 * q);
        for (int t = 0; t < 2; ++t) {
            aiFace& face = mesh->mFaces[2 * q + static_cast<std::size_t>(t)];
            face.mNumIndices = 3;
            face.mIndices = t == 0 ? new unsigned int[3]{b, b + 1, b + 2}
                                   : new unsigned int[3]{b, b + 2, b + 3};
        }
    }
    // The exporter picks nothing from the name, but the extension keeps tools that look at it
    // happy.
    const std::filesystem::path tmp = io::TempPathFor(path).string() + ext;
    Assimp::Exporter exporter;
    if (exporter.Export(scene.get(), format, tmp.string()) != aiReturn_SUCCESS) {
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
        Fail(path.string(), ": mesh export failed (", exporter.GetErrorString(), ")");
    }
    std::filesystem::rename(tmp, path);
    return 2 * quads;
}

}  // namespace occ::viz::backend
