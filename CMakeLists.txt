cmake_minimum_required(VERSION 3.25)
project(OccNL VERSION 0.1.0 DESCRIPTION "SemanticKITTI semantic occupancy under label noise" LANGUAGES C CXX)

# Never force a build type; default to Release only when none was given.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(OCCNL_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(OCCNL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(OCCNL_BUILD_TRAINER "Build occnl-train (needs LibTorch)" ON)
option(OCCNL_BUILD_BENCHMARKS "Build the performance benchmark programs" ON)
option(OCCNL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/check.sh)" OFF)

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(OccnlOptions)
if(OCCNL_SANITIZE)
    # Every translation unit and the link, so that ASan sees all allocations. -O1 keeps the
    # ray-caster tests fast enough, -g1 (line tables) keeps the build short and the reports
    # readable; any report aborts the test (no recovery).
    add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                        -fno-omit-frame-pointer -O1 -g1)
    add_link_options(-fsanitize=address,undefined)
endif()
include(OccnlDependencies)
include(OccnlVersion)

add_subdirectory(libocc)
add_subdirectory(tools)
if(OCCNL_BUILD_TRAINER)
    add_subdirectory(trainer)
endif()
if(OCCNL_BUILD_BENCHMARKS)
    add_subdirectory(benchmark)
endif()
if(OCCNL_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
include(OccnlPackaging)
