# The test suite: one gtest binary from every tests/*.cpp, plus the command-line and install tests.
find_package(GTest REQUIRED)
include(GoogleTest)

# Compiled kernels are cached here, so each kernel is built once for the whole suite.
set(VRC_TEST_ENV "VRC_CACHE_DIR=${CMAKE_BINARY_DIR}/kernel-cache")

file(GLOB VRC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(VRC_TEST_SOURCES)
  add_executable(vrc_tests ${VRC_TEST_SOURCES})
  target_link_libraries(vrc_tests PRIVATE vrc_reference GTest::gtest_main)
  target_compile_definitions(vrc_tests PRIVATE VRC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               VRC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_compile_options(vrc_tests PRIVATE -Wall -Wextra -Wno-unused-parameter)
  gtest_discover_tests(vrc_tests DISCOVERY_TIMEOUT 120
                       PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}")
endif()

# The hard-case suite (ctest -L hard): its own binary, so that its cases carry the label.
file(GLOB VRC_HARD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hard/*.cpp)
if(VRC_HARD_SOURCES)
  add_executable(vrc_hard_tests ${VRC_HARD_SOURCES})
  target_include_directories(vrc_hard_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(vrc_hard_tests PRIVATE vrc_reference GTest::gtest_main)
  target_compile_options(vrc_hard_tests PRIVATE -Wall -Wextra -Wno-unused-parameter)
  gtest_discover_tests(vrc_hard_tests DISCOVERY_TIMEOUT 120
                       PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}" LABELS hard)
endif()

if(TARGET vrc-render)
  # Each bad input exits 1 with one line on stderr; a good run writes EXR + PNG + stats.
  add_test(NAME cli.bad_inputs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.sh $<TARGET_FILE:vrc-render> ${PROJECT_SOURCE_DIR} bad)
  add_test(NAME cli.good_run
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.sh $<TARGET_FILE:vrc-render> ${PROJECT_SOURCE_DIR} good)
  set_tests_properties(cli.bad_inputs cli.good_run PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}" TIMEOUT 600)
  # --plan, --plan-json, --force (docs/plan.md).
  add_test(NAME cli.plan COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_plan_tests.sh $<TARGET_FILE:vrc-render> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.plan PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}" TIMEOUT 600)
endif()

if(TARGET vrc-render AND TARGET vrc-smoke)
  # Mitsuba 3 XML written by scripts/mitsuba_scene.py and read back renders as its JSON (issue 28).
  add_test(NAME mitsuba.round_trip
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mitsuba_round_trip.sh $<TARGET_FILE:vrc-render> ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE:vrc-smoke> $<TARGET_FILE:vrc>)
  set_tests_properties(mitsuba.round_trip PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}" TIMEOUT 900)
endif()

if(TARGET vrc-smoke)
  # vrc-smoke's command line: bad outputs and ranges refused in one line, --help's defaults.
  add_test(NAME cli.smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/smoke_cli_tests.sh $<TARGET_FILE:vrc-smoke>)
endif()

if(TARGET vrc-render)
  # The Python bindings (bindings/python) against this build's libvrc: pytest and the example.
  add_test(NAME python.bindings
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python_tests.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:vrc>
                   $<TARGET_FILE:vrc-render>)
  set_tests_properties(python.bindings PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}" TIMEOUT 600)
endif()

if(TARGET vrc-minimal-c)
  add_test(NAME example.minimal_c COMMAND vrc-minimal-c ${CMAKE_CURRENT_BINARY_DIR}/minimal.exr)
  set_tests_properties(example.minimal_c PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}" TIMEOUT 600)
endif()

if(TARGET vrc-query-cl)
  add_test(NAME example.query_cl COMMAND vrc-query-cl)
  set_tests_properties(example.query_cl PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}" TIMEOUT 600)
endif()

if(TARGET vrc-host-renderer AND TARGET vrc-render)
  add_test(NAME example.host_renderer
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/host_renderer_test.sh $<TARGET_FILE:vrc-render>
                   $<TARGET_FILE:vrc-host-renderer> ${PROJECT_SOURCE_DIR})
  set_tests_properties(example.host_renderer PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}" TIMEOUT 600)
endif()

# cmake --install into a temporary prefix, then build examples/c/consumer against it and run it.
add_test(NAME install.consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${CMAKE_C_COMPILER})
set_tests_properties(install.consumer PROPERTIES ENVIRONMENT "${VRC_TEST_ENV}" TIMEOUT 900)

# The label opencl-impls (docs/opencl-implementations.md): the kernel tests on Intel's OpenCL CPU
# runtime, and pt, rc and pm images on PoCL against Intel's. tests/opencl_impls.sh makes the runtime
# visible from the venv scripts/install-deps.sh fills; without it the tests skip, with the reason.
if(DEFINED ENV{VRC_INTEL_VENV})
  set(VRC_INTEL_VENV_DEFAULT "$ENV{VRC_INTEL_VENV}")
else()
  set(VRC_INTEL_VENV_DEFAULT "$ENV{HOME}/.local/share/vrc/intel-opencl")
endif()
set(VRC_INTEL_OPENCL_VENV "${VRC_INTEL_VENV_DEFAULT}" CACHE PATH
    "the venv with Intel's OpenCL CPU runtime (pip intel-opencl-rt), for ctest -L opencl-impls")
if(TARGET vrc_tests)
  set(VRC_IMPLS_SKIP "no OpenCL platform named|needs PoCL and Intel")
  # ss, gradients and Hessians, the BVH against Embree, grids and NanoVDB, SH, ms, surfaces, builds.
  set(VRC_IMPLS_KERNEL_TESTS
      "Device.*:NanoVdbLayout.*:SingleScatter*:DeviceBVH.*:GridMedium.*:SphericalHarmonics.*:ShRecords.*:MultipleScatter.*:SurfaceScatter.*:PathTracerAnalytic.*:TinyKernelRuns.*")
  add_test(NAME opencl_impls.intel_kernels
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/opencl_impls.sh ${VRC_INTEL_OPENCL_VENV} $<TARGET_FILE:vrc_tests>
                   --gtest_filter=${VRC_IMPLS_KERNEL_TESTS})
  add_test(NAME opencl_impls.pocl_vs_intel
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/opencl_impls.sh ${VRC_INTEL_OPENCL_VENV} $<TARGET_FILE:vrc_tests>
                   --gtest_filter=Scenes/OpenclImpls.*)
  set_tests_properties(opencl_impls.intel_kernels opencl_impls.pocl_vs_intel PROPERTIES
                       ENVIRONMENT "${VRC_TEST_ENV}" LABELS opencl-impls TIMEOUT 900
                       SKIP_REGULAR_EXPRESSION "${VRC_IMPLS_SKIP}")
endif()
