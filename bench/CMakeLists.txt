file(GLOB SPH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(SPH_BENCH_SOURCES)
  add_executable(sph_bench ${SPH_BENCH_SOURCES})
  target_link_libraries(sph_bench PRIVATE sph_runner benchmark::benchmark sph_build_flags)
  target_compile_definitions(sph_bench PRIVATE SPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# A fluid-only dam break timed by a program without the elastic and fracture libraries and
# by one with them, as `sph run` builds it (bench/fluid_only/fluid_step.cpp, issue 3).
add_executable(sph_fluid_step_fluids_only fluid_only/fluid_step.cpp)
target_link_libraries(sph_fluid_step_fluids_only PRIVATE sph_fluids sph_build_flags)
target_compile_definitions(sph_fluid_step_fluids_only PRIVATE SPH_FLUIDS_ONLY SPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(sph_fluid_step_full fluid_only/fluid_step.cpp)
target_link_libraries(sph_fluid_step_full PRIVATE sph_runner sph_build_flags)
target_compile_definitions(sph_fluid_step_full PRIVATE SPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(SPH_BUILD_TESTS)
  # Not a timing: the two programs must end the same steps in the same state, bit for bit.
  add_test(NAME FluidOnlyBuild.SameBitsAsTheFullBuild
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fluid_only/interleave.sh ${CMAKE_BINARY_DIR} 1 --warmup 5 --steps 20)
  set_tests_properties(FluidOnlyBuild.SameBitsAsTheFullBuild PROPERTIES LABELS apps)
endif()
