# Performance benchmark programs: each prints throughput and a ratio against a baseline measured in
# the same run. They are programs, not tests: nothing here asserts on time.
file(GLOB OCCNL_PERF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/perf/*.cpp)
foreach(src ${OCCNL_PERF_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE occ::synth occ::io)
    occnl_target_options(${name})
endforeach()
