# Benchmarks: small programs linked against the internal static library, driven by the scripts here.

# The seed's Figure 1f: valid radius of each metric vs the optimal one on a line (bench/radius-1d).
add_executable(vrc-bench-radius-1d radius_1d.cpp)
target_link_libraries(vrc-bench-radius-1d PRIVATE vrc_reference)
target_compile_options(vrc-bench-radius-1d PRIVATE -Wall -Wextra -Wno-unused-parameter)

# Single-scattering kernel throughput (1 vs 16 lights) against Embree shadow rays on the host.
add_executable(vrc-bench-ss ss_throughput.cpp)
target_link_libraries(vrc-bench-ss PRIVATE vrc_reference TBB::tbb)
target_compile_options(vrc-bench-ss PRIVATE -Wall -Wextra -Wno-unused-parameter)

# rc against the path tracer restricted to the same paths: time to the same relMSE.
add_executable(vrc-bench-rc-vs-pt rc_vs_pt.cpp)
target_link_libraries(vrc-bench-rc-vs-pt PRIVATE vrc_reference)
target_compile_definitions(vrc-bench-rc-vs-pt PRIVATE VRC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(vrc-bench-rc-vs-pt PRIVATE -Wall -Wextra -Wno-unused-parameter)

# Temporal stability of an animation: rc's and pt's frame-to-frame flicker at equal time per frame.
add_executable(vrc-bench-temporal temporal_stability.cpp)
target_link_libraries(vrc-bench-temporal PRIVATE vrc_static)
target_compile_options(vrc-bench-temporal PRIVATE -Wall -Wextra -Wno-unused-parameter)

# The seed's street as a generated scene (bench/scenes/make_street.cpp): `cmake --build build --target
# street-scene` writes its meshes, grid and JSON into build/bench/street (kept out of git).
add_executable(vrc-make-street scenes/make_street.cpp)
target_link_libraries(vrc-make-street PRIVATE vrc_static)
target_compile_options(vrc-make-street PRIVATE -Wall -Wextra -Wno-unused-parameter)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/street/street.json
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/street
                   COMMAND vrc-make-street ${CMAKE_CURRENT_BINARY_DIR}/street
                   DEPENDS vrc-make-street)
add_custom_target(street-scene DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/street/street.json)
