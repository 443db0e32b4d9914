# sph_elastic: the elastic material (Becker, Ihmsen, Teschner 2009, corotated SPH), plugged
# into the fluid system's step as an extension. Depends on fluids/ and common/ only.
file(GLOB SPH_ELASTIC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB SPH_ELASTIC_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
add_library(sph_elastic ${SPH_ELASTIC_SOURCES})
add_library(sph::elastic ALIAS sph_elastic)
target_link_libraries(sph_elastic PUBLIC sph_fluids PRIVATE $<BUILD_INTERFACE:sph_build_flags>)
set_target_properties(sph_elastic PROPERTIES PUBLIC_HEADER "${SPH_ELASTIC_HEADERS}")
