# Tests mirror libocc/: tests/<module>/<Thing>Test.cpp, one executable per module, registered with CTest.
include(GoogleTest)

function(occnl_add_test module)
    cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PROPERTIES" ${ARGN})
    set(target occnl_${module}_tests)
    add_executable(${target} ${ARG_SOURCES})
    target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${target} PRIVATE
        OCCNL_TOOL_PATH="$<TARGET_FILE:occnl>"
        OCCNL_BUILD_DATA_DIR_FOR_TESTS="${PROJECT_SOURCE_DIR}/libocc/data"
        OCCNL_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
        OCCNL_SOURCE_DIR_FOR_TESTS="${PROJECT_SOURCE_DIR}")
    occnl_target_options(${target})
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${module} ${ARG_PROPERTIES})
endfunction()

occnl_add_test(core
    SOURCES core/GridSpecTest.cpp core/BitPackTest.cpp core/ClassTableTest.cpp core/Sha256Test.cpp
            core/ErrorTest.cpp
    DEPS occ::core)
occnl_add_test(io
    SOURCES io/FilesTest.cpp io/TextParseTest.cpp io/PointCloudIoTest.cpp io/PoseIoTest.cpp
            io/VoxelIoTest.cpp io/ClassTableIoTest.cpp io/KittiSequenceTest.cpp io/ToolTest.cpp
            io/OutputDirTest.cpp io/StrictYamlTest.cpp io/JobScriptTest.cpp io/PngTest.cpp io/ImageToolTest.cpp
    DEPS occ::io)
add_dependencies(occnl_io_tests occnl)
occnl_add_test(camera
    SOURCES camera/PinholeTest.cpp camera/AugmentTest.cpp
    DEPS occ::camera occ::synth)
occnl_add_test(synth
    SOURCES synth/GeometryTest.cpp synth/StreetTest.cpp synth/ScenarioTest.cpp synth/SequenceWriterTest.cpp synth/CameraTest.cpp
        synth/ClassSharesTest.cpp
    DEPS occ::synth)
add_dependencies(occnl_synth_tests occnl)
occnl_add_test(fusion
    SOURCES fusion/RayCasterTest.cpp fusion/FuserTest.cpp fusion/VoxelizerTest.cpp
    DEPS occ::fusion occ::synth)
occnl_add_test(labels
    SOURCES labels/RefinerTest.cpp labels/NoiseTest.cpp labels/ScpnetTest.cpp
    DEPS occ::labels occ::synth)
add_dependencies(occnl_labels_tests occnl)
add_dependencies(occnl_fusion_tests occnl)
occnl_add_test(eval
    SOURCES eval/ConfusionTest.cpp eval/ScoresTest.cpp eval/EvaluatorTest.cpp eval/EvalToolTest.cpp
    DEPS occ::eval)
add_dependencies(occnl_eval_tests occnl)
occnl_add_test(pack
    SOURCES pack/PackTest.cpp pack/PackToolTest.cpp pack/SafetyToolTest.cpp pack/ShiftedVoxelsTest.cpp
    DEPS occ::pack occ::synth)
add_dependencies(occnl_pack_tests occnl)

occnl_add_test(viz
    SOURCES viz/VizTest.cpp viz/PluginTest.cpp viz/CameraOverlayTest.cpp
    DEPS occ::viz occ::io)
add_dependencies(occnl_viz_tests occnl)
if(TARGET occnl-bench)
    target_compile_definitions(occnl_viz_tests PRIVATE OCCNL_BENCH_PATH="$<TARGET_FILE:occnl-bench>")
    add_dependencies(occnl_viz_tests occnl-bench)
endif()

if(TARGET occnl_trainer)
    occnl_add_test(trainer
        SOURCES trainer/ModelTest.cpp trainer/LossesTest.cpp trainer/MethodsTest.cpp trainer/TrainerTest.cpp
                trainer/TrainToolTest.cpp trainer/DistributedTest.cpp trainer/CameraDataTest.cpp
                trainer/MatchingTest.cpp trainer/ProtoOccTest.cpp trainer/QueryLossTest.cpp
                trainer/PythonDatasetTest.cpp
        DEPS occnl_trainer occ::synth)
    target_compile_definitions(occnl_trainer_tests PRIVATE OCCNL_TRAIN_PATH="$<TARGET_FILE:occnl-train>")
    add_dependencies(occnl_trainer_tests occnl-train occnl)
    target_link_libraries(occnl_trainer_tests PRIVATE occnl_allocator)
endif()

if(TARGET occnl_bench)
    # The benchmark runner. Its end-to-end tests train with the smoke profile through occnl-train,
    # and the plugin tests use method plugins built against an installed OccNL by the fixture
    # below (benchmark/leaderboard/plugin-example and tests/benchmark/escape-plugin).
    occnl_add_test(benchmark
        SOURCES benchmark/ReferenceTest.cpp benchmark/PlanTest.cpp benchmark/RunnerTest.cpp
                benchmark/StatsTest.cpp
                benchmark/LeaderboardTest.cpp benchmark/RenderTest.cpp
        DEPS occnl_bench occ::synth occ::pack)
    occnl_add_test(benchmark_plugins
        SOURCES benchmark/PluginTest.cpp
        DEPS occnl_bench occ::synth occ::pack
        PROPERTIES FIXTURES_REQUIRED benchmark_plugins)
    # Scale-out on a localhost Slurm cluster that the test program starts (slurm-cluster.sh); one
    # cluster at a time.
    occnl_add_test(scaleout
        SOURCES benchmark/ScaleOutTest.cpp
        DEPS occnl_bench occ::synth occ::pack
        PROPERTIES RESOURCE_LOCK slurm_cluster)
    foreach(t occnl_benchmark_tests occnl_benchmark_plugins_tests occnl_scaleout_tests)
        target_compile_definitions(${t} PRIVATE
            OCCNL_BENCH_PATH="$<TARGET_FILE:occnl-bench>"
            OCCNL_TRAIN_PATH="$<TARGET_FILE:occnl-train>"
            OCCNL_PLUGIN_DIR="${CMAKE_CURRENT_BINARY_DIR}/plugins")
        add_dependencies(${t} occnl-bench occnl-train occnl)
    endforeach()
    add_test(NAME benchmark_plugins_build
        COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/benchmark/build_plugins.sh ${PROJECT_BINARY_DIR}
                ${CMAKE_CURRENT_BINARY_DIR}/plugins ${PROJECT_SOURCE_DIR})
    set_tests_properties(benchmark_plugins_build PROPERTIES FIXTURES_SETUP benchmark_plugins
        LABELS benchmark TIMEOUT 600)
endif()

if(TARGET occnl_bench)
    # The .deb and a user's flow from its unpacked files alone, the source and build trees hidden
    # (tests/install/installed_flow.sh; bubblewrap, dpkg-deb).
    add_test(NAME installed_flow
        COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/installed_flow.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
    set_tests_properties(installed_flow PROPERTIES LABELS install TIMEOUT 900)
endif()
