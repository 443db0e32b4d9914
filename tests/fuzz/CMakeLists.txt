# libFuzzer targets (built only with -DSPH_FUZZ=ON and clang; `make fuzz` runs them). Seeds:
# corpus/ here and, for the scene target, scenes/; inputs that once crashed live in
# regressions/<target>/ and are replayed first.
foreach(target fuzz_scene fuzz_particle_file fuzz_mesh_file)
  add_executable(${target} ${target}.cpp)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_scene PRIVATE sph_runner sph_build_flags)
target_link_libraries(fuzz_particle_file PRIVATE sph_runner sph_build_flags)
target_link_libraries(fuzz_mesh_file PRIVATE sph_runner sph_build_flags)
