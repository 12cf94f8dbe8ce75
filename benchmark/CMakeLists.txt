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
occnl_add_benchmark(bench_eval SOURCES perf/BenchEval.cpp DEPS occ::eval)
occnl_add_benchmark(bench_pack SOURCES perf/BenchPack.cpp DEPS occ::pack occ::labels TBB::tbb)
if(TARGET occnl_trainer)
    occnl_add_benchmark(bench_train_step SOURCES perf/BenchTrainStep.cpp DEPS occnl_trainer)
    target_compile_options(bench_train_step PRIVATE -Wno-conversion -Wno-sign-conversion -Wno-old-style-cast -Wno-shadow)
    target_compile_definitions(bench_train_step PRIVATE OCCNL_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    occnl_add_benchmark(bench_methods SOURCES perf/BenchMethods.cpp DEPS occnl_trainer)
    # bench_train_step allocates as occnl-train does; bench_methods preloads tcmalloc into the
    # children that measure it, and runs others on glibc's allocator for the comparison.
    target_link_libraries(bench_train_step PRIVATE occnl_allocator)
    target_compile_options(bench_methods PRIVATE -Wno-conversion -Wno-sign-conversion -Wno-old-style-cast -Wno-shadow)
    target_compile_definitions(bench_methods PRIVATE OCCNL_TCMALLOC_PATH="${OCCNL_TCMALLOC_LIBRARY}")
    target_compile_options(bench_methods PRIVATE -Wno-conversion -Wno-sign-conversion -Wno-old-style-cast -Wno-shadow)
endif()
