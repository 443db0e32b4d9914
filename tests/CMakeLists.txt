include(GoogleTest)
# One test executable per layer: every *.cpp in tests/<folder>/ belongs to it. Tests that take
# long live in tests/<folder>/long/, a second executable labelled `long` that `make test`
# leaves out (`make test-all` runs it).
# One label per executable (gtest_discover_tests cannot pass a list): the folder, or `long`.
# An optional `TIMEOUT seconds` after the libraries sets each test's ctest TIMEOUT (the hang
# guard of suites that drive `sph run`).
function(sph_add_test_executable target label glob)
  cmake_parse_arguments(PARSE_ARGV 3 arg "" "TIMEOUT" "")
  set(libraries ${arg_UNPARSED_ARGUMENTS})
  set(timeout)
  if(arg_TIMEOUT)
    set(timeout TIMEOUT ${arg_TIMEOUT})
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${glob})
  if(NOT sources)
    return()
  endif()
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${libraries} GTest::gtest_main sph_build_flags)
  target_compile_definitions(${target} PRIVATE SPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SPH_ARCH_NAME="${SPH_ARCH}")
  if(TARGET sph)
    target_compile_definitions(${target} PRIVATE SPH_BINARY="$<TARGET_FILE:sph>")
    add_dependencies(${target} sph)
  endif()
  # Passive OpenMP waiting: ctest runs two tests at once on two cores, and spinning threads
  # of one test would starve the other (up to 100x slower steps).
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS ${label} ENVIRONMENT OMP_WAIT_POLICY=passive ${timeout})
endfunction()

function(sph_add_test_folder folder)
  sph_add_test_executable(sph_tests_${folder} ${folder} ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp ${ARGN})
  sph_add_test_executable(sph_tests_${folder}_long long ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/long/*.cpp ${ARGN})
endfunction()

sph_add_test_folder(common sph_common)
sph_add_test_folder(fluids sph_fluids)
sph_add_test_folder(elastic sph_elastic sph_runner sph_study)
sph_add_test_folder(fracture sph_fracture sph_runner)
if(TARGET sph_runner)
  sph_add_test_folder(apps sph_runner)
  # The numerical extremes suite (docs/stability.md): each case runs `sph run` and must end
  # bounded (exit 0) or stopped by the guard (exit 3); a case past its TIMEOUT has hung.
  sph_add_test_folder(extremes sph_runner TIMEOUT 300)
  # The speed/accuracy study's small configuration (sph study --small).
  sph_add_test_folder(study sph_study)
endif()
if(TARGET sph_render_offscreen)
  sph_add_test_folder(render sph_render_offscreen)
endif()
if(TARGET sph_surface)
  sph_add_test_folder(surface sph_surface)
endif()
if(TARGET sph_plot)
  sph_add_test_folder(plot sph_plot)
endif()
if(TARGET sph_charts)
  sph_add_test_folder(charts sph_charts)
endif()
# The viewer in a real window under Xvfb (xvfb-run, from scripts/debian-packages.txt).
if(TARGET sph-view)
  sph_add_test_executable(sph_tests_view view ${CMAKE_CURRENT_SOURCE_DIR}/view/*.cpp sph_render Eigen3::Eigen
                          nlohmann_json::nlohmann_json)
  target_compile_definitions(sph_tests_view PRIVATE SPH_VIEW="$<TARGET_FILE:sph-view>")
  add_dependencies(sph_tests_view sph-view)
endif()

# --- install + example test (setup) ---
# Installs this build tree to a scratch prefix and builds examples/host against it.
add_test(NAME example_host_builds
  COMMAND ${CMAKE_COMMAND}
    -DSPH_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DSPH_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/example_host
    "-DGENERATOR=${CMAKE_GENERATOR}"
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DSCENE=${PROJECT_SOURCE_DIR}/scenes/default.json
    -DSTEPS=5
    -P ${PROJECT_SOURCE_DIR}/examples/host/run_against_install.cmake)
set_tests_properties(example_host_builds PROPERTIES LABELS slow TIMEOUT 300)
# --- end install + example test (setup) ---
