# ctest driver for `example_host_builds`: installs the project's build tree into a scratch
# prefix, then configures, builds and runs examples/host against that prefix only.
# Inputs (-D): SPH_BUILD_DIR, SPH_SOURCE_DIR, WORK_DIR, GENERATOR, CXX_COMPILER, SCENE, STEPS.
foreach(var SPH_BUILD_DIR SPH_SOURCE_DIR WORK_DIR GENERATOR CXX_COMPILER SCENE STEPS)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_against_install.cmake: -D${var}=... is required")
  endif()
endforeach()

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}): ${ARGN}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
run_step("install" ${CMAKE_COMMAND} --install ${SPH_BUILD_DIR} --prefix ${prefix})
# The source tree is not on any search path of the host build: only the installed package.
run_step("configure host" ${CMAKE_COMMAND} -S ${SPH_SOURCE_DIR}/examples/host
  -B ${WORK_DIR}/build -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release
  -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_PREFIX_PATH=${prefix})
run_step("build host" ${CMAKE_COMMAND} --build ${WORK_DIR}/build -j2)
execute_process(COMMAND ${WORK_DIR}/build/sph_host ${SCENE} ${STEPS}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "sph_host exited with ${rc}")
endif()
if(NOT out MATCHES "step ${STEPS} ")
  message(FATAL_ERROR "sph_host did not report step ${STEPS}")
endif()
