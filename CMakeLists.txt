cmake_minimum_required(VERSION 3.22)
project(sph VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Reproducible floating point: a fixed instruction set (not -march=native) and no
# contraction of a*b+c into FMA, so golden records hold on every machine of this kind.
# On another processor family (ARM, say) the default is the compiler's own target: every
# vectorised pass has a scalar twin, and the golden records are then checked to a tolerance.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(SPH_ARCH_DEFAULT "x86-64-v3")
else()
  set(SPH_ARCH_DEFAULT "")
endif()
set(SPH_ARCH "${SPH_ARCH_DEFAULT}" CACHE STRING "Target instruction set passed to -march (empty: compiler default)")
set(SPH_FP_FLAGS -ffp-contract=off)
if(SPH_ARCH)
  list(APPEND SPH_FP_FLAGS -march=${SPH_ARCH})
endif()
option(SPH_BUILD_TESTS "Build the tests" ON)
option(SPH_BUILD_BENCH "Build the benchmarks" ON)
option(SPH_BUILD_APPS "Build the command-line apps" ON)

# Sanitizer and fuzzing builds (`make sanitize`, `make fuzz`; docs/stability.md). Both add
# AddressSanitizer and UndefinedBehaviorSanitizer to every target; the fuzzing build (clang
# only) also instruments for libFuzzer and builds the libraries and tests/fuzz/ alone.
option(SPH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPH_FUZZ "Build the libFuzzer targets of tests/fuzz (clang) instead of the apps and tests" OFF)
if(SPH_SANITIZE OR SPH_FUZZ)
  set(SPH_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_compile_options(${SPH_SANITIZER_FLAGS})
  add_link_options(-fsanitize=address,undefined)
endif()
if(SPH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SPH_FUZZ needs clang (cmake -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
  set(SPH_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(SPH_BUILD_BENCH OFF CACHE BOOL "" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(tinyobjloader REQUIRED)

# Flags every target of this project compiles with (also recorded by `sph --version`).
add_library(sph_build_flags INTERFACE)
target_compile_options(sph_build_flags INTERFACE ${SPH_FP_FLAGS} -Wall -Wextra
  -Wno-missing-field-initializers)  # C++20 designated initializers leave the rest defaulted
string(REPLACE ";" " " SPH_FLAGS_STRING "${SPH_FP_FLAGS}")

add_subdirectory(common)
add_subdirectory(fluids)
add_subdirectory(elastic)
add_subdirectory(fracture)

if(SPH_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  add_subdirectory(apps)
endif()
if(SPH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(SPH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SPH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

include(cmake/install.cmake)
