# A project outside the vrc tree that uses an installed vrc, the way a user would:
#   cmake -S examples/c/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/path/to/vrc/prefix
#   cmake --build build-consumer && build-consumer/minimal minimal.exr
# host_renderer is the "another renderer links vrc" case: its own ray marching, vrc's in-scatter query.
# tests/install_test.sh does exactly this against a fresh `cmake --install`.
cmake_minimum_required(VERSION 3.16)
project(vrc_consumer LANGUAGES C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

find_package(vrc REQUIRED)

add_executable(minimal ${CMAKE_CURRENT_SOURCE_DIR}/../minimal.c)
target_link_libraries(minimal PRIVATE vrc::vrc)

add_executable(host_renderer ${CMAKE_CURRENT_SOURCE_DIR}/../host_renderer.c)
target_link_libraries(host_renderer PRIVATE vrc::vrc m)

# query_cl: vrc on the program's own OpenCL context, queue and buffers.
find_package(OpenCL REQUIRED)
add_executable(query_cl ${CMAKE_CURRENT_SOURCE_DIR}/../query_cl.c)
target_link_libraries(query_cl PRIVATE vrc::vrc OpenCL::OpenCL)
