# Performance benchmark programs (benchmark/perf/): each prints throughput and a ratio against a
# baseline measured in the same run. They are programs, not tests: nothing here asserts on time.
function(occnl_add_benchmark name)
    cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_DEPS})
    occnl_target_options(${name})
endfunction()

occnl_add_benchmark(bench_synth SOURCES perf/BenchSynth.cpp DEPS occ::synth)
occnl_add_benchmark(bench_voxelize SOURCES perf/BenchVoxelize.cpp DEPS occ::fusion occ::synth TBB::tbb)
occnl_add_benchmark(bench_voxelize_command SOURCES perf/BenchVoxelizeCommand.cpp DEPS occ::fusion occ::synth)
target_compile_definitions(bench_voxelize_command PRIVATE OCCNL_TOOL_PATH="$<TARGET_FILE:occnl>")
add_dependencies(bench_voxelize_command occnl)
occnl_add_benchmark(bench_eval SOURCES perf/BenchEval.cpp DEPS occ::eval)
occnl_add_benchmark(bench_pack SOURCES perf/BenchPack.cpp DEPS occ::pack occ::labels TBB::tbb)
# bench_startup runs the programs as processes; its definitions name them (the trainer's and the
# runner's below, when they are built).
occnl_add_benchmark(bench_startup SOURCES perf/BenchStartup.cpp)
target_compile_definitions(bench_startup PRIVATE
    OCCNL_TOOL_PATH="$<TARGET_FILE:occnl>"
    OCCNL_VIZ_PLUGIN_PATH="$<TARGET_FILE:occnl_viz_plugin>")
add_dependencies(bench_startup occnl occnl_viz_plugin)
if(TARGET occnl-train)
    target_compile_definitions(bench_startup PRIVATE OCCNL_TRAIN_PATH="$<TARGET_FILE:occnl-train>")
    add_dependencies(bench_startup occnl-train)
endif()
if(TARGET occnl_trainer)
    occnl_add_benchmark(bench_train_step SOURCES perf/BenchTrainStep.cpp DEPS occnl_trainer)
    target_compile_options(bench_train_step PRIVATE -Wno-conversion -Wno-sign-conversion -Wno-old-style-cast -Wno-shadow)
    target_compile_definitions(bench_train_step PRIVATE OCCNL_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
        OCCNL_TCMALLOC_PATH="${OCCNL_TCMALLOC_LIBRARY}")
    occnl_add_benchmark(bench_methods SOURCES perf/BenchMethods.cpp DEPS occnl_trainer)
    occnl_add_benchmark(bench_allreduce SOURCES perf/BenchAllReduce.cpp DEPS occnl_trainer)
    occnl_add_benchmark(bench_camera_loader SOURCES perf/BenchCameraLoader.cpp DEPS occnl_trainer occ::synth)
    occnl_add_benchmark(bench_protoocc_step SOURCES perf/BenchProtoOccStep.cpp DEPS occnl_trainer)
    target_link_libraries(bench_protoocc_step PRIVATE occnl_allocator)
    target_compile_definitions(bench_protoocc_step PRIVATE OCCNL_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
        OCCNL_TCMALLOC_PATH="${OCCNL_TCMALLOC_LIBRARY}")
    # bench_train_step allocates as occnl-train does; bench_methods preloads tcmalloc into the
    # children that measure it, and runs others on glibc's allocator for the comparison.
    target_link_libraries(bench_train_step PRIVATE occnl_allocator)
    target_compile_options(bench_methods PRIVATE -Wno-conversion -Wno-sign-conversion -Wno-old-style-cast -Wno-shadow)
    target_compile_definitions(bench_methods PRIVATE OCCNL_TCMALLOC_PATH="${OCCNL_TCMALLOC_LIBRARY}")
    target_compile_options(bench_methods PRIVATE -Wno-conversion -Wno-sign-conversion -Wno-old-style-cast -Wno-shadow)
endif()

# occnl-bench: the benchmark runner. It does not include LibTorch: it resolves configurations
# through the trainer's LibTorch-free configuration library and runs one occnl-train process per
# row. Its plots go through occ::viz (the OpenCV code is in the plug-in module, loaded when a plot is drawn).
if(TARGET occnl_train_config)
    add_library(occnl_bench STATIC
        runner/Util.cpp runner/YamlUtil.cpp runner/Spec.cpp runner/Plan.cpp runner/Runs.cpp runner/Report.cpp
        runner/Findings.cpp runner/Leaderboard.cpp runner/Stats.cpp)
    target_include_directories(occnl_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runner)
    target_link_libraries(occnl_bench
        PUBLIC occnl_train_config occ::pack occ::eval yaml-cpp
        PRIVATE occ::viz nlohmann_json::nlohmann_json)
    target_compile_definitions(occnl_bench PRIVATE
        OCCNL_BENCH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
        OCCNL_BENCH_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/occnl/benchmark"
        OCCNL_TRAINER_CONFIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}/trainer/configs"
        OCCNL_TRAINER_CONFIG_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/occnl/trainer-configs")
    occnl_target_options(occnl_bench)

    add_executable(occnl-bench runner/main.cpp)
    target_compile_definitions(bench_startup PRIVATE OCCNL_BENCH_PATH="$<TARGET_FILE:occnl-bench>")
    add_dependencies(bench_startup occnl-bench)
    target_link_libraries(occnl-bench PRIVATE occnl_bench CLI11::CLI11)
    occnl_target_options(occnl-bench)
    install(TARGETS occnl-bench)
    install(DIRECTORY tables profiles reference leaderboard DESTINATION ${CMAKE_INSTALL_DATADIR}/occnl/benchmark
            FILES_MATCHING PATTERN "*.yaml")
    # The example method plugin, to build against the installed package (docs/benchmark.md).
    install(DIRECTORY leaderboard/plugin-example DESTINATION ${CMAKE_INSTALL_DATADIR}/occnl/benchmark/leaderboard)
endif()
