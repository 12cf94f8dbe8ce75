# One function sets the compiler options of every first-party target.
function(occnl_target_options target)
    target_compile_features(${target} PUBLIC cxx_std_17)
    if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
        target_compile_options(${target} PRIVATE
            -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
            -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
            # Bit-exact float32 arithmetic (the official voxelizer's rules): never fuse a*b+c.
            -ffp-contract=off)
        if(OCCNL_WERROR)
            target_compile_options(${target} PRIVATE -Werror)
        endif()
    endif()
endfunction()

# Third-party headers (Eigen, PCL, Torch, ...) are included as SYSTEM so their warnings stay theirs.
