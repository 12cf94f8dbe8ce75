# The `occnl` command-line tool: one small file per subcommand, each parses, calls libocc, reports.
add_executable(occnl
    main.cpp
    Progress.cpp
    CmdInfo.cpp
    CmdSynth.cpp
    CmdVoxelize.cpp
    CmdRefine.cpp
    CmdEval.cpp
    CmdNoise.cpp
    CmdPack.cpp
    CmdRender.cpp)
target_link_libraries(occnl PRIVATE occ::io occ::camera occ::synth occ::fusion occ::labels occ::eval occ::pack occ::viz CLI11::CLI11)
occnl_target_options(occnl)
install(TARGETS occnl)
target_compile_definitions(occnl PRIVATE
    OCCNL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    OCCNL_INSTALL_SHARE_DIR="${CMAKE_INSTALL_FULL_DATADIR}/occnl")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/benchmark/packs DESTINATION ${CMAKE_INSTALL_DATADIR}/occnl)
