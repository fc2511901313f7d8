cmake_minimum_required(VERSION 3.25)
project(vrc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(VRC_BUILD_TESTS "Build the test suite" ON)
option(VRC_BUILD_EXAMPLES "Build vrc-render and the examples" ON)
option(VRC_BUILD_BENCH "Build the benchmarks" ON)
# Sanitizers for every target, e.g. -DVRC_SANITIZE=address,undefined (scripts/sanitize.sh). Undefined
# behaviour is fatal, so a test that hits it fails.
set(VRC_SANITIZE "" CACHE STRING "comma-separated -fsanitize= list for every target (empty: none)")
if(VRC_SANITIZE)
  add_compile_options(-fsanitize=${VRC_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${VRC_SANITIZE})
  if(VRC_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
    if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      # Third-party header code only (the file says which, and why).
      add_compile_options(-fsanitize-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/tests/sanitizers/ubsan_ignore.txt)
    endif()
  endif()
endif()

include(GNUInstallDirs)
find_package(OpenCL REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PNG REQUIRED)
# Mitsuba 3 XML scenes (lib/scene/mitsuba_loader.cpp): Debian's libtinyxml2-dev, which keeps line numbers.
find_package(tinyxml2 REQUIRED)
# OpenVDB reads .vdb files; NanoVDB (headers only) turns a grid into the flat buffer the kernels
# read (kernels/device/nanovdb.h, over the layout in kernels/shared/nanovdb_layout.h).
list(APPEND CMAKE_MODULE_PATH ${CMAKE_INSTALL_FULL_LIBDIR}/cmake/OpenVDB /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_path(VRC_NANOVDB_INCLUDE_DIR nanovdb/NanoVDB.h REQUIRED)

# Kernels are embedded into the library: an installed libvrc needs no source tree.
file(GLOB_RECURSE VRC_KERNEL_FILES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.cl ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.h)
set(VRC_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_kernels.cpp)
add_custom_command(
  OUTPUT ${VRC_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DKERNEL_DIR=${CMAKE_CURRENT_SOURCE_DIR}/kernels -DOUTPUT=${VRC_EMBEDDED}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedKernels.cmake
  DEPENDS ${VRC_KERNEL_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedKernels.cmake
  COMMENT "Embedding OpenCL kernels")

file(GLOB_RECURSE VRC_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/*.cpp)
# lib/reference is not part of libvrc: the FP64 oracle, the radius study and the image metrics that
# tests and benchmarks hold the library to (vrc_reference below).
list(FILTER VRC_LIB_SOURCES EXCLUDE REGEX "/lib/reference/")
# One set of objects, two libraries: the shared libvrc that users link (only the C API exported)
# and a static copy the tests link so they can reach internal classes.
add_library(vrc_objects OBJECT ${VRC_LIB_SOURCES} ${VRC_EMBEDDED})
target_include_directories(vrc_objects
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  ${CMAKE_CURRENT_SOURCE_DIR}/lib ${CMAKE_CURRENT_SOURCE_DIR}/kernels)
target_compile_definitions(vrc_objects PUBLIC CL_TARGET_OPENCL_VERSION=120
  PRIVATE VRC_BUILDING_LIBRARY VRC_VERSION_STRING="${PROJECT_VERSION}")
target_compile_options(vrc_objects PRIVATE -Wall -Wextra -Wno-unused-parameter)
set(VRC_DEPS OpenCL::OpenCL embree OpenEXR::OpenEXR TBB::tbb nlohmann_json::nlohmann_json PNG::PNG OpenVDB::openvdb tinyxml2::tinyxml2)
target_link_libraries(vrc_objects PUBLIC ${VRC_DEPS})
set_target_properties(vrc_objects PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

add_library(vrc SHARED $<TARGET_OBJECTS:vrc_objects>)
target_include_directories(vrc PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vrc PRIVATE ${VRC_DEPS})
set_target_properties(vrc PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

add_library(vrc_static STATIC $<TARGET_OBJECTS:vrc_objects>)
target_include_directories(vrc_static PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           ${CMAKE_CURRENT_SOURCE_DIR}/lib ${CMAKE_CURRENT_SOURCE_DIR}/kernels)
target_compile_definitions(vrc_static PUBLIC CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(vrc_static PUBLIC ${VRC_DEPS})

file(GLOB VRC_REFERENCE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/reference/*.cpp)
add_library(vrc_reference STATIC ${VRC_REFERENCE_SOURCES})
target_link_libraries(vrc_reference PUBLIC vrc_static)
target_compile_options(vrc_reference PRIVATE -Wall -Wextra -Wno-unused-parameter)

if(VRC_BUILD_EXAMPLES)
  find_package(CLI11 REQUIRED)
  add_executable(vrc-render examples/cli/vrc_render.cpp)
  target_link_libraries(vrc-render PRIVATE vrc CLI11::CLI11 nlohmann_json::nlohmann_json)
  # Procedural smoke (.vdb frames) for tests, benches and the reference script; links the static
  # library for its grid writer.
  add_executable(vrc-smoke examples/smoke/vrc_smoke.cpp)
  target_link_libraries(vrc-smoke PRIVATE vrc_static CLI11::CLI11)
  add_executable(vrc-minimal-c examples/c/minimal.c)
  target_link_libraries(vrc-minimal-c PRIVATE vrc)
  set_target_properties(vrc-minimal-c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  add_executable(vrc-host-renderer examples/c/host_renderer.c)
  target_link_libraries(vrc-host-renderer PRIVATE vrc m)
  add_executable(vrc-query-cl examples/c/query_cl.c)
  target_link_libraries(vrc-query-cl PRIVATE vrc OpenCL::OpenCL)
  set_target_properties(vrc-host-renderer vrc-query-cl PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  if(VRC_SANITIZE)
    # libvrc's UBSan checks (vptr) need the C++ part of the sanitizer runtime, which only a C++ link adds.
    set_target_properties(vrc-minimal-c vrc-host-renderer vrc-query-cl PROPERTIES LINKER_LANGUAGE CXX)
  endif()
  # The installed vrc-render finds the installed libvrc beside it, wherever the prefix is.
  set_target_properties(vrc-render PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  install(TARGETS vrc-render RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

if(VRC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(VRC_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# libFuzzer harnesses of the scene loader and the OBJ reader (needs clang; scripts/fuzz.sh).
option(VRC_FUZZ "Build the libFuzzer harnesses in tests/fuzz" OFF)
if(VRC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Install: library, header, CMake package so that outside projects can find_package(vrc).
include(CMakePackageConfigHelpers)
install(TARGETS vrc EXPORT vrcTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/vrc.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT vrcTargets NAMESPACE vrc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vrc)
configure_package_config_file(cmake/vrcConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/vrcConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vrc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vrcConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vrcConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/vrcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vrc)
