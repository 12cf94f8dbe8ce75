# An example leaderboard method built against an installed OccNL (docs/benchmark.md "Plugins"):
#   cmake -S benchmark/leaderboard/plugin-example -B build-gce -DCMAKE_PREFIX_PATH=<OccNL prefix>
#   cmake --build build-gce            # -> build-gce/gce.so
#   occnl-bench submit --name gce --plugin build-gce/gce.so --method-name gce ...
cmake_minimum_required(VERSION 3.25)
project(occnl_gce_plugin LANGUAGES CXX)
find_package(OccNL 0.1.0 EXACT REQUIRED)
occnl_add_method_plugin(gce gce.cpp)
