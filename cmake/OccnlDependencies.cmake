# Every dependency comes from a Debian 12 package; a missing one stops configuration with its name.
# A macro (not a function) so that the variables find_package sets stay visible to the caller.
macro(occnl_require name debian_package)
    find_package(${name} ${ARGN} QUIET)
    if(NOT ${name}_FOUND)
        message(FATAL_ERROR
            "OccNL needs ${name}, which was not found. Install the Debian package '${debian_package}' "
            "(apt-get install ${debian_package}) or run scripts/setup.sh.")
    endif()
endmacro()

occnl_require(Eigen3 libeigen3-dev 3.3 NO_MODULE)
occnl_require(yaml-cpp libyaml-cpp-dev)
occnl_require(nlohmann_json nlohmann-json3-dev 3.2)
occnl_require(CLI11 libcli11-dev)
occnl_require(zstd libzstd-dev)
occnl_require(TBB libtbb-dev)
occnl_require(PNG libpng-dev)
occnl_require(assimp libassimp-dev)
occnl_require(OpenCV libopencv-dev COMPONENTS core imgproc imgcodecs)
# Debian's PCL pulls in VTK, whose VTK::mpi target names MPI::MPI_C: define it first.
find_package(MPI QUIET COMPONENTS C)
occnl_require(PCL libpcl-dev COMPONENTS common io)
if(OCCNL_BUILD_TESTS)
    occnl_require(GTest libgtest-dev)
endif()
# LibTorch for the trainer, found here so that its imported targets are visible to the tests too.
if(OCCNL_BUILD_TRAINER)
    occnl_require(Torch libtorch-dev)
    # The trainer's programs allocate with tcmalloc: glibc returns every tensor above 32 MB to the
    # kernel when it is freed, so each loss temporary of a training step page-faults its memory
    # in again (docs/training.md "Memory allocator": 1.2-2x per step on CPU).
    find_library(OCCNL_TCMALLOC_LIBRARY NAMES tcmalloc_minimal libtcmalloc_minimal.so.4)
    if(NOT OCCNL_TCMALLOC_LIBRARY)
        message(FATAL_ERROR
            "OccNL's trainer needs tcmalloc, which was not found. Install the Debian package "
            "'libgoogle-perftools-dev' (apt-get install libgoogle-perftools-dev) or run scripts/setup.sh.")
    endif()
    add_library(occnl_allocator INTERFACE)
    target_link_libraries(occnl_allocator INTERFACE ${OCCNL_TCMALLOC_LIBRARY})
endif()
find_package(Threads REQUIRED)
