# libocc: small libraries split by concern. Heavy third-party headers (PCL, OpenCV, assimp) are
# confined to the one target that needs them.

# occ_add_module(name SOURCES ... DEPS ...) -> target occ_<name>, alias occ::<name>.
function(occ_add_module name)
    cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
    add_library(occ_${name} ${ARG_SOURCES})
    add_library(occ::${name} ALIAS occ_${name})
    target_include_directories(occ_${name} PUBLIC
        $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
        $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(occ_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
    set_target_properties(occ_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
    occnl_target_options(occ_${name})
    install(TARGETS occ_${name} EXPORT OccNLTargets)
endfunction()

occ_add_module(core
    SOURCES src/core/GridSpec.cpp src/core/BitPack.cpp src/core/ClassTable.cpp src/core/DataPath.cpp
            src/core/Sha256.cpp src/core/Error.cpp
            ${OCCNL_VERSION_CPP}
    PUBLIC_DEPS Eigen3::Eigen)
add_dependencies(occ_core occnl_version_info)
target_compile_definitions(occ_core PRIVATE
    OCCNL_BUILD_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    OCCNL_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/occnl"
    OCCNL_INSTALL_REL_DATADIR="${CMAKE_INSTALL_DATADIR}"
    OCCNL_INSTALL_REL_LIBDIR="${CMAKE_INSTALL_LIBDIR}")

occ_add_module(io
    SOURCES src/io/Files.cpp src/io/TextParse.cpp src/io/PointCloudIo.cpp src/io/PoseIo.cpp src/io/StrictYaml.cpp
            src/io/VoxelIo.cpp src/io/ClassTableIo.cpp src/io/KittiSequence.cpp
            src/io/OutputDir.cpp src/io/JobScript.cpp src/io/Png.cpp
    PUBLIC_DEPS occ::core yaml-cpp  # yaml-cpp: occ/io/StrictYaml.hpp
    PRIVATE_DEPS nlohmann_json::nlohmann_json PNG::PNG ZLIB::ZLIB)  # libpng, zlib: image_2

# Camera geometry: KITTI's pinhole, what it sees of a voxel grid, ProtoOcc's augmentation and
# depth targets. Eigen only, no image library beyond occ::io's PNG.
occ_add_module(camera
    SOURCES src/camera/Pinhole.cpp src/camera/Augment.cpp
    PUBLIC_DEPS occ::core occ::io)

occ_add_module(synth
    SOURCES src/synth/Geometry.cpp src/synth/Street.cpp src/synth/World.cpp src/synth/Lidar.cpp
            src/synth/Scenario.cpp src/synth/SynthConfig.cpp src/synth/SequenceWriter.cpp
            src/synth/Camera.cpp
    PUBLIC_DEPS occ::core occ::io occ::camera
    PRIVATE_DEPS yaml-cpp TBB::tbb)

occ_add_module(fusion
    SOURCES src/fusion/FusionConfig.cpp src/fusion/ScanWindow.cpp src/fusion/ScanStore.cpp src/fusion/Fuser.cpp
            src/fusion/RayCaster.cpp src/fusion/Reference.cpp src/fusion/Voxelizer.cpp
            src/fusion/VoxelRelease.cpp
    PUBLIC_DEPS occ::core occ::io
    PRIVATE_DEPS yaml-cpp TBB::tbb nlohmann_json::nlohmann_json)

occ_add_module(labels
    SOURCES src/labels/Refiner.cpp src/labels/RefineDirectory.cpp src/labels/Scpnet.cpp src/labels/Noise.cpp
            src/labels/NoiseDirectory.cpp src/labels/TrainIds.cpp
    PUBLIC_DEPS occ::core occ::io occ::fusion
    PRIVATE_DEPS nlohmann_json::nlohmann_json)

occ_add_module(eval
    SOURCES src/eval/Confusion.cpp src/eval/Scores.cpp src/eval/GroundTruth.cpp src/eval/Evaluator.cpp
            src/eval/Reference.cpp
    PUBLIC_DEPS occ::core occ::io
    PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json)

occ_add_module(pack
    SOURCES src/pack/FrameFile.cpp src/pack/Recipe.cpp src/pack/Pack.cpp src/pack/Builder.cpp
            src/pack/Tools.cpp
    PUBLIC_DEPS occ::core occ::io occ::eval occ::labels occ::fusion
    PRIVATE_DEPS zstd::libzstd_shared yaml-cpp TBB::tbb nlohmann_json::nlohmann_json)

# The viz back end (PCD export, rendering, mesh export), one static target per heavy library, and
# the plug-in module occnl-viz.so that holds all three. Programs link occ::viz, which loads the
# module with dlopen at first use: a command that writes no PCD, PNG or mesh never maps PCL, VTK,
# OpenCV, GDAL or assimp (about 180 shared objects, most of a process's start-up).
# PCD export: the only target that includes PCL headers.
occ_add_module(viz_pcd
    SOURCES src/viz/PcdExport.cpp
    PUBLIC_DEPS occ::fusion
    PRIVATE_DEPS occ::io ${PCL_LIBRARIES})
target_include_directories(occ_viz_pcd SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(occ_viz_pcd PRIVATE ${PCL_DEFINITIONS})

# Rendering (class-distribution figure, bird's-eye views, plots): the only target that includes OpenCV.
occ_add_module(viz_render
    SOURCES src/viz/Render.cpp
    PUBLIC_DEPS occ::core occ::pack
    PRIVATE_DEPS occ::io opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(occ_viz_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# Mesh export of occupied voxels (PLY, glTF): the only target that includes assimp.
occ_add_module(viz_mesh
    SOURCES src/viz/Mesh.cpp
    PUBLIC_DEPS occ::core
    PRIVATE_DEPS occ::io assimp::assimp)

# The module exports one symbol (occnl_viz_plugin); the copies of libocc inside it stay local.
add_library(occnl_viz_plugin MODULE src/viz/Plugin.cpp)
target_include_directories(occnl_viz_plugin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(occnl_viz_plugin PRIVATE occ_viz_pcd occ_viz_render occ_viz_mesh)
target_link_options(occnl_viz_plugin PRIVATE -Wl,--exclude-libs,ALL $<$<NOT:$<BOOL:${OCCNL_SANITIZE}>>:-Wl,--no-undefined>)
set_target_properties(occnl_viz_plugin PROPERTIES
    OUTPUT_NAME occnl-viz PREFIX "" CXX_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/occnl)
occnl_target_options(occnl_viz_plugin)
install(TARGETS occnl_viz_plugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/occnl)

# What programs link: the functions of occ/viz/*.hpp, forwarding to the module.
occ_add_module(viz
    SOURCES src/viz/Viz.cpp
    PUBLIC_DEPS occ::core occ::fusion occ::pack
    PRIVATE_DEPS ${CMAKE_DL_LIBS})
target_compile_definitions(occ_viz PRIVATE
    OCCNL_VIZ_BUILD_PLUGIN="$<TARGET_FILE:occnl_viz_plugin>"
    OCCNL_VIZ_INSTALL_PLUGIN="${CMAKE_INSTALL_FULL_LIBDIR}/occnl/occnl-viz.so")
add_dependencies(occ_viz occnl_viz_plugin)

install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/occnl)
install(EXPORT OccNLTargets NAMESPACE occ:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/OccNL)
