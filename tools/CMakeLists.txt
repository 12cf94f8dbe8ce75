# The `occnl` command-line tool: one small file per subcommand, each parses, calls libocc, reports.
add_executable(occnl
    main.cpp
    Progress.cpp
    CmdInfo.cpp
    CmdSynth.cpp
    CmdVoxelize.cpp
    CmdRefine.cpp
    CmdEval.cpp)
target_link_libraries(occnl PRIVATE occ::io occ::synth occ::fusion occ::labels occ::eval occ::viz_pcd CLI11::CLI11)
occnl_target_options(occnl)
install(TARGETS occnl)
