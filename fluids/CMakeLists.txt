# sph_fluids: the FLUIDS-style system (unified step with extension points) and fluid SPH.
file(GLOB SPH_FLUIDS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB SPH_FLUIDS_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
add_library(sph_fluids ${SPH_FLUIDS_SOURCES})
add_library(sph::fluids ALIAS sph_fluids)
target_link_libraries(sph_fluids PUBLIC sph_common PRIVATE $<BUILD_INTERFACE:sph_build_flags>)
set_target_properties(sph_fluids PROPERTIES PUBLIC_HEADER "${SPH_FLUIDS_HEADERS}")
