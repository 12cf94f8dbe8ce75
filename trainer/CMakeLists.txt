# occnl-train: the only target that links LibTorch (Debian's libtorch-dev for CPU, or the CUDA
# LibTorch inside PyTorch through CMAKE_PREFIX_PATH=$(python3 -c 'import torch;print(torch.utils.cmake_prefix_path)')).
occnl_require(Torch libtorch-dev)
add_executable(occnl-train main.cpp)
target_link_libraries(occnl-train PRIVATE occ::core CLI11::CLI11 ${TORCH_LIBRARIES})
occnl_target_options(occnl-train)
install(TARGETS occnl-train)
