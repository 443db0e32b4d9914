# A host program that embeds the solver through the installed package, as a user would:
#   cmake -S examples/host -B build-host -DCMAKE_PREFIX_PATH=<sph install prefix>
cmake_minimum_required(VERSION 3.22)
project(sph_host LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(sph 0.1 REQUIRED)

add_executable(sph_host main.cpp)
target_link_libraries(sph_host PRIVATE sph::runner)
