# sph_runner: builds a system from a scene (the one place that knows every module), runs it
# and writes its outputs. The `sph` command is a thin front end over it.
file(GLOB SPH_RUNNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/runner/*.cpp)
file(GLOB SPH_RUNNER_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/runner/*.h)
add_library(sph_runner ${SPH_RUNNER_SOURCES})
add_library(sph::runner ALIAS sph_runner)
target_include_directories(sph_runner PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/apps>
  $<INSTALL_INTERFACE:include/sph>)
target_link_libraries(sph_runner PUBLIC sph_fluids sph_elastic sph_fracture PRIVATE $<BUILD_INTERFACE:sph_build_flags>)
set_target_properties(sph_runner PROPERTIES PUBLIC_HEADER "${SPH_RUNNER_HEADERS}")

# Version information recorded by `sph --version` and summary.json. The commit is stamped
# at build time, not configure time: a build after `git commit` must not report the old one.
set(SPH_GIT_COMMIT_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/runner/git_commit.h)
add_custom_target(sph_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${SPH_GIT_COMMIT_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/git_commit_stamp.cmake
  BYPRODUCTS ${SPH_GIT_COMMIT_HEADER}
  COMMENT "Stamping the git commit")
add_dependencies(sph_runner sph_git_commit)
target_include_directories(sph_runner PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(sph_runner PRIVATE
  SPH_VERSION="${PROJECT_VERSION}"
  SPH_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  SPH_FLAGS="${SPH_FLAGS_STRING} ${CMAKE_CXX_FLAGS_RELEASE}" SPH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
# `sph bench` builds its fixed cases from the scenes of this source tree unless --root names another.
set_property(SOURCE runner/bench.cpp APPEND PROPERTY COMPILE_DEFINITIONS SPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The fuzzing build needs the runner alone (its material registry and build_system).
if(SPH_FUZZ)
  return()
endif()

add_executable(sph sph/main.cpp)
target_link_libraries(sph PRIVATE sph_runner sph_study sph_charts sph_render_offscreen CLI11::CLI11 sph_build_flags)

# sph_mesh: triangle surfaces (volume, components, closedness, OBJ and PLY); no OpenVDB.
add_library(sph_mesh surface/mesh.cpp)
target_include_directories(sph_mesh PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/apps>)
target_link_libraries(sph_mesh PUBLIC sph_common PRIVATE $<BUILD_INTERFACE:sph_build_flags>)

# sph_surface: particles to level sets to meshes with OpenVDB (Debian's libopenvdb-dev), and
# `sph surface` / `sph run --surface`. Found directly: Debian's FindOpenVDB module also asks
# for Boost.Iostreams, which only OpenVDB's file I/O needs and this project does not use.
find_path(SPH_OPENVDB_INCLUDE_DIR openvdb/openvdb.h)
find_library(SPH_OPENVDB_LIBRARY openvdb)
find_package(TBB CONFIG QUIET)
if(NOT SPH_OPENVDB_INCLUDE_DIR OR NOT SPH_OPENVDB_LIBRARY OR NOT TBB_FOUND)
  message(FATAL_ERROR "OpenVDB or TBB not found: run scripts/install-deps.sh (it installs libopenvdb-dev)")
endif()
add_library(sph_openvdb INTERFACE)
target_include_directories(sph_openvdb SYSTEM INTERFACE ${SPH_OPENVDB_INCLUDE_DIR})
target_link_libraries(sph_openvdb INTERFACE ${SPH_OPENVDB_LIBRARY} TBB::tbb)
# OpenVDB's headers convert Imath's half floats inline with F16C (x86-64-v3); built for an
# instruction set without it (SPH_ARCH=x86-64), they read a table in libImath instead.
# (Found directly: Debian's Imath CMake package names a Python module it does not ship.)
find_library(SPH_IMATH_LIBRARY NAMES Imath-3_1 Imath)
if(SPH_IMATH_LIBRARY)
  target_link_libraries(sph_openvdb INTERFACE ${SPH_IMATH_LIBRARY})
endif()
add_library(sph_surface surface/particle_surface.cpp surface/run_info.cpp surface/surface_run.cpp)
target_link_libraries(sph_surface PUBLIC sph_mesh PRIVATE sph_openvdb nlohmann_json::nlohmann_json
  $<BUILD_INTERFACE:sph_build_flags>)

# sph_render: the particle renderer (OpenGL 2.1), its camera and colour modes, and PNG files.
# It links no OpenGL library: each front end brings its own (the offscreen one Mesa's OSMesa,
# the viewer libGL), and the two must not meet in one executable.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)
add_library(sph_render render/camera.cpp render/colour_map.cpp render/line_shapes.cpp render/particle_renderer.cpp
  render/mesh_renderer.cpp render/png_io.cpp)
target_include_directories(sph_render PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/apps>)
target_link_libraries(sph_render PUBLIC sph_common sph_mesh PRIVATE PNG::PNG $<BUILD_INTERFACE:sph_build_flags>)

# sph_render_offscreen: OSMesa contexts and `sph render` / `sph run --render`.
add_library(sph_render_offscreen render/offscreen.cpp render/render_run.cpp)
target_link_libraries(sph_render_offscreen PUBLIC sph_render sph_surface PkgConfig::OSMESA PRIVATE $<BUILD_INTERFACE:sph_build_flags>)

# sph-view: the interactive viewer (freeglut window, libGL).
find_package(OpenGL REQUIRED)
find_package(GLUT REQUIRED)
add_executable(sph-view view/main.cpp view/viewer.cpp view/script.cpp)
target_link_libraries(sph-view PRIVATE sph_runner sph_render OpenGL::GL GLUT::GLUT CLI11::CLI11 sph_build_flags)

# sph_plot: scatter plots (log or linear axes, markers, joined series, a legend) and stacked
# bar charts, rasterized in software with a built-in bitmap font and written as PNG; no
# OpenGL, no font files.
add_library(sph_plot plot/bitmap_font.cpp plot/canvas.cpp plot/pareto_front.cpp plot/axis.cpp plot/layout.cpp
  plot/scatter_plot.cpp plot/bar_chart.cpp)
target_include_directories(sph_plot PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/apps>)
target_link_libraries(sph_plot PUBLIC sph_render PRIVATE $<BUILD_INTERFACE:sph_build_flags>)

# sph_charts: pictures of `sph bench`'s results (`sph bench --plot`), drawn from its JSON.
add_library(sph_charts charts/bench_charts.cpp)
target_link_libraries(sph_charts PUBLIC sph_plot nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:sph_build_flags>)

# sph_study: the speed/accuracy trade study (`sph study`: tables, JSON, a Pareto plot) and
# the beam theory it shares with the cantilever tests.
add_library(sph_study study/beam_theory.cpp study/study_cases.cpp study/trade_study.cpp)
target_link_libraries(sph_study PUBLIC sph_runner PRIVATE sph_plot $<BUILD_INTERFACE:sph_build_flags>)
target_compile_definitions(sph_study PRIVATE SPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
