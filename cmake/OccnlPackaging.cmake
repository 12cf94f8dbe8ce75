# The Debian package: `cmake --build build --target package` writes occnl_<version>_<arch>.deb
# with the programs (occnl, occnl-train, occnl-bench, occnl-reproduce), the viz plug-in, the data (class tables,
# presets, pack recipes, benchmark tables, profiles, reference numbers, trainer configurations),
# the method-plugin CMake package and the Python reader (occnl_pack, on python3's path).
# Installed into a prefix instead (cmake --install build --prefix P), the same tree works from
# P wherever it is moved: the programs find their files beside them (occ::InstalledPrefix).

# The Python reader: scripts/occnl_pack/ as a module of Debian's python3.
set(OCCNL_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where the occnl_pack Python module is installed, relative to the prefix")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/occnl_pack DESTINATION ${OCCNL_PYTHON_INSTALL_DIR}
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)

# scripts/reproduce.sh as `occnl-reproduce`: from an installed tree it runs the programs beside it.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/reproduce.sh DESTINATION ${CMAKE_INSTALL_BINDIR}
        RENAME occnl-reproduce)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME occnl)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION
    "OccNL makes SemanticKITTI into a benchmark for 3D semantic occupancy under label noise: it regenerates and refines the semantic-scene-completion labels, builds the noisy label packs, trains the paper's methods and reproduces its tables.")
set(CPACK_PACKAGE_CONTACT "OccNL developers <occnl@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# The shared libraries the programs and the plug-in link (readelf NEEDED; checked against the
# installed files by tests/install/installed_flow.sh), the Python reader's modules, and bubblewrap
# for occnl-bench's sandbox.
set(OCCNL_DEB_DEPENDS
    libc6 libstdc++6 libgcc-s1 libgomp1 zlib1g libzstd1 libpng16-16 libtbb12 libyaml-cpp0.7
    libassimp5 libpcl-common1.13 libpcl-io1.13 libopencv-core406 libopencv-imgproc406
    libopencv-imgcodecs406 libtorch1.13 libtcmalloc-minimal4
    python3 python3-numpy python3-zstandard bubblewrap)
list(JOIN OCCNL_DEB_DEPENDS ", " CPACK_DEBIAN_PACKAGE_DEPENDS)
# occnl_pack.torch needs PyTorch; method plugins build against LibTorch's and OccNL's headers.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-torch, libopenblas0-pthread")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "cmake, g++, ninja-build, libtorch-dev, libeigen3-dev")
include(CPack)
