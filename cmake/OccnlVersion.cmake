# Generates occ/core/VersionInfo.cpp at build time, so `occnl --version` always names the commit that
# was built (the file is rewritten only when its content changes, so no-op builds stay no-op).
set(OCCNL_VERSION_CPP "${PROJECT_BINARY_DIR}/generated/VersionInfo.cpp")
add_custom_target(occnl_version_info
    COMMAND ${CMAKE_COMMAND}
        -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
        -DOUTPUT=${OCCNL_VERSION_CPP}
        -DVERSION=${PROJECT_VERSION}
        -P ${PROJECT_SOURCE_DIR}/cmake/WriteVersionInfo.cmake
    BYPRODUCTS ${OCCNL_VERSION_CPP}
    COMMENT "Recording the git commit"
    VERBATIM)
# Also write it once now, so the first configure has the source file.
execute_process(COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${OCCNL_VERSION_CPP}
    -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/WriteVersionInfo.cmake)

# The version as macros in an installed header (occ/core/VersionMacros.hpp), for method plugins.
set(OCCNL_GENERATED_INCLUDE_DIR "${PROJECT_BINARY_DIR}/generated/include")
configure_file(${PROJECT_SOURCE_DIR}/cmake/VersionMacros.hpp.in
    ${OCCNL_GENERATED_INCLUDE_DIR}/occ/core/VersionMacros.hpp @ONLY)
