# sph_fracture: the tearing subsystem (Hesham, Joslin, Ansara 2018): visibility, fracture
# disks, the crack criterion, scheduled cuts. Depends on elastic/, fluids/ and common/.
file(GLOB SPH_FRACTURE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB SPH_FRACTURE_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
add_library(sph_fracture ${SPH_FRACTURE_SOURCES})
add_library(sph::fracture ALIAS sph_fracture)
target_link_libraries(sph_fracture PUBLIC sph_elastic PRIVATE $<BUILD_INTERFACE:sph_build_flags>)
set_target_properties(sph_fracture PROPERTIES PUBLIC_HEADER "${SPH_FRACTURE_HEADERS}")
