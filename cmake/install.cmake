# Installation and the CMake package config: `find_package(sph)` gives sph::common,
# sph::fluids, sph::elastic, sph::fracture, sph::runner (and the sph::sph executable). Public headers go under
# <prefix>/include/sph/<folder>, so `#include "common/kernels.h"` works with the include
# directory <prefix>/include/sph that the exported targets carry.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SPH_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/sph CACHE STRING
  "Where sphConfig.cmake is installed, relative to the prefix")

# target -> (exported name, header folder). Targets that a build option left out are skipped.
set(_sph_installed_libs)
foreach(_entry IN ITEMS "sph_common:common" "sph_fluids:fluids" "sph_elastic:elastic" "sph_fracture:fracture" "sph_runner:runner")
  string(REPLACE ":" ";" _entry "${_entry}")
  list(GET _entry 0 _target)
  list(GET _entry 1 _folder)
  if(NOT TARGET ${_target})
    continue()
  endif()
  set_target_properties(${_target} PROPERTIES EXPORT_NAME ${_folder})
  install(TARGETS ${_target} EXPORT sphTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
    PUBLIC_HEADER DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sph/${_folder})
  list(APPEND _sph_installed_libs ${_target})
endforeach()

if(TARGET sph)
  set_target_properties(sph PROPERTIES EXPORT_NAME sph)
  install(TARGETS sph EXPORT sphTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

install(EXPORT sphTargets NAMESPACE sph:: FILE sphTargets.cmake
  DESTINATION ${SPH_INSTALL_CMAKEDIR})

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/sphConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sphConfig.cmake
  INSTALL_DESTINATION ${SPH_INSTALL_CMAKEDIR})
# 0.x: minor versions may break the API, so only the same minor version is compatible.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sphConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sphConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/sphConfigVersion.cmake
  DESTINATION ${SPH_INSTALL_CMAKEDIR})
