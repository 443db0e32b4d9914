# sph_common: foundation that knows no material.
file(GLOB SPH_COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB SPH_COMMON_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
add_library(sph_common ${SPH_COMMON_SOURCES})
add_library(sph::common ALIAS sph_common)
target_include_directories(sph_common PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/sph>)
target_link_libraries(sph_common
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
  PRIVATE tinyobjloader::tinyobjloader $<BUILD_INTERFACE:sph_build_flags>)
target_compile_options(sph_common PUBLIC ${SPH_FP_FLAGS})
target_compile_features(sph_common PUBLIC cxx_std_20)
set_target_properties(sph_common PROPERTIES PUBLIC_HEADER "${SPH_COMMON_HEADERS}")
