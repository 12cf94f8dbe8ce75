# occnl-train: the only targets that include LibTorch (Debian's libtorch-dev for CPU, or the CUDA
# LibTorch inside PyTorch through CMAKE_PREFIX_PATH=$(python3 -c 'import torch;print(torch.utils.cmake_prefix_path)')).
# torch/torch.h is included by the occnl_trainer sources only (the model, losses, data, trainer and
# methods); main.cpp sees the LibTorch-free Trainer.hpp.

# The method configuration (methods/MethodConfig, dpr_occ/KSchedule) is LibTorch-free so that the
# benchmark runner can resolve and hash configurations without it.
add_library(occnl_train_config STATIC
    src/Config.cpp src/methods/MethodConfig.cpp src/methods/MethodYaml.cpp src/methods/dpr_occ/KSchedule.cpp
    src/protoocc/Matching.cpp)
target_include_directories(occnl_train_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(occnl_train_config PUBLIC occ::core occ::camera PRIVATE occ::io yaml-cpp)
occnl_target_options(occnl_train_config)

add_library(occnl_trainer STATIC
    src/Downsample.cpp src/Model.cpp src/Losses.cpp src/Data.cpp src/CameraData.cpp src/Trainer.cpp src/Distributed.cpp
    src/methods/Method.cpp src/methods/RobustLosses.cpp src/methods/Sntd.cpp
    src/methods/dpr_occ/Prototypes.cpp src/methods/dpr_occ/CandidateSets.cpp
    src/methods/dpr_occ/DprOcc.cpp src/methods/Plugin.cpp src/protoocc/ResNet.cpp
    src/protoocc/ViewTransform.cpp src/protoocc/Neck.cpp src/protoocc/VoxelHead.cpp
    src/protoocc/DepthNet.cpp src/protoocc/DualBranch.cpp src/protoocc/Prototypes.cpp
    src/protoocc/QueryDecoder.cpp src/protoocc/QueryLoss.cpp src/protoocc/ProtoOccModel.cpp src/RunData.cpp src/Amp.cpp)
target_include_directories(occnl_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${OCCNL_GENERATED_INCLUDE_DIR})
target_link_libraries(occnl_trainer
    PUBLIC occnl_train_config occ::pack occ::eval occ::fusion occ::camera ${TORCH_LIBRARIES}
    PRIVATE yaml-cpp nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
occnl_target_options(occnl_trainer)
# Multi-process training (src/Distributed.cpp, the one file with c10d's headers): Debian's
# libtorch_cpu.so has ProcessGroupGloo; its header wants USE_C10D_GLOO and Gloo's own headers
# (libgloo-dev). The symbols are in the libraries LibTorch already links.
find_path(OCCNL_GLOO_INCLUDE gloo/algorithm.h)
if(NOT OCCNL_GLOO_INCLUDE)
    message(FATAL_ERROR "Gloo headers not found: apt-get install libgloo-dev (scripts/setup.sh)")
endif()
set_source_files_properties(src/Distributed.cpp PROPERTIES COMPILE_DEFINITIONS USE_C10D_GLOO)
# at::parallel_for is a header template over OpenMP (Debian's LibTorch backend): without -fopenmp
# the CPU kernels of the methods would run on one thread.
find_package(OpenMP REQUIRED)
target_link_libraries(occnl_trainer PRIVATE OpenMP::OpenMP_CXX)

add_executable(occnl-train main.cpp)
target_link_libraries(occnl-train PRIVATE occnl_trainer CLI11::CLI11 occnl_allocator)
occnl_target_options(occnl-train)
# Method plugins (methods/Plugin.hpp) resolve the trainer's symbols (Method, LossMethod, the
# losses) from the executable: export them, and keep every object of the trainer library in it.
set_target_properties(occnl-train PROPERTIES ENABLE_EXPORTS ON)
target_link_options(occnl-train PRIVATE
    "LINKER:--whole-archive" $<TARGET_FILE:occnl_trainer> $<TARGET_FILE:occnl_train_config> "LINKER:--no-whole-archive")
install(TARGETS occnl-train)
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/occnl/trainer-configs)

# The method plugin package: the trainer's headers and find_package(OccNL) with
# occnl_add_method_plugin() (docs/benchmark.md "Plugins").
install(DIRECTORY src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/occnl/trainer FILES_MATCHING PATTERN "*.hpp")
install(FILES ${OCCNL_GENERATED_INCLUDE_DIR}/occ/core/VersionMacros.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/occ/core)
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/OccNLConfig.cmake.in
    ${PROJECT_BINARY_DIR}/generated/OccNLConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/OccNL
    PATH_VARS CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/generated/OccNLConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY ExactVersion)
install(FILES ${PROJECT_BINARY_DIR}/generated/OccNLConfig.cmake
              ${PROJECT_BINARY_DIR}/generated/OccNLConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/OccNL)
