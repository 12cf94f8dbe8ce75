# A hostile method plugin for the sandbox test (tests/benchmark/LeaderboardTest.cpp): built against
# the installed OccNL like any submission.
cmake_minimum_required(VERSION 3.25)
project(occnl_escape_plugin LANGUAGES CXX)
find_package(OccNL 0.1.0 EXACT REQUIRED)
occnl_add_method_plugin(escape escape.cpp)
