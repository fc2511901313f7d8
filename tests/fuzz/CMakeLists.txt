# libFuzzer harnesses (-DVRC_FUZZ=ON with clang; scripts/fuzz.sh). Each links only the sources it
# exercises, built with the fuzzer's coverage and ASan + UBSan.
set(VRC_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
set(VRC_SCENE_SOURCES
    ${PROJECT_SOURCE_DIR}/lib/scene/json_loader.cpp ${PROJECT_SOURCE_DIR}/lib/scene/scene.cpp
    ${PROJECT_SOURCE_DIR}/lib/scene/shapes.cpp ${PROJECT_SOURCE_DIR}/lib/scene/input_file.cpp
    ${PROJECT_SOURCE_DIR}/lib/scene/media_nesting.cpp ${PROJECT_SOURCE_DIR}/lib/geometry/point_in_mesh.cpp
    ${PROJECT_SOURCE_DIR}/lib/scene/density_grid.cpp ${PROJECT_SOURCE_DIR}/lib/scene/vdb_check.cpp
    ${PROJECT_SOURCE_DIR}/lib/scene/majorant_levels.cpp ${PROJECT_SOURCE_DIR}/lib/scene/mitsuba_loader.cpp
    ${PROJECT_SOURCE_DIR}/lib/scene/mitsuba_vol.cpp ${PROJECT_SOURCE_DIR}/lib/scene/ply.cpp)
# The scene sources once, for the scene, OBJ and .vdb harnesses.
add_library(vrc_fuzz_scene OBJECT ${VRC_SCENE_SOURCES})
target_include_directories(vrc_fuzz_scene PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/lib)
target_compile_options(vrc_fuzz_scene PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                                              -fno-omit-frame-pointer -g -O1)
target_include_directories(vrc_fuzz_scene PUBLIC ${VRC_NANOVDB_INCLUDE_DIR})
target_link_libraries(vrc_fuzz_scene PUBLIC nlohmann_json::nlohmann_json OpenVDB::openvdb tinyxml2::tinyxml2)
foreach(harness scene_json obj vdb)
  add_executable(vrc_fuzz_${harness} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${harness}.cpp)
  target_compile_options(vrc_fuzz_${harness} PRIVATE ${VRC_FUZZ_FLAGS} -g -O1)
  target_link_options(vrc_fuzz_${harness} PRIVATE ${VRC_FUZZ_FLAGS})
  target_link_libraries(vrc_fuzz_${harness} PRIVATE vrc_fuzz_scene)
endforeach()

# C API call sequences: the whole library, built (with -DVRC_SANITIZE=fuzzer-no-link,address,undefined)
# for coverage.
add_executable(vrc_fuzz_c_api ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_c_api.cpp)
target_compile_options(vrc_fuzz_c_api PRIVATE ${VRC_FUZZ_FLAGS} -g -O1)
target_link_options(vrc_fuzz_c_api PRIVATE ${VRC_FUZZ_FLAGS})
target_link_libraries(vrc_fuzz_c_api PRIVATE vrc_static)
