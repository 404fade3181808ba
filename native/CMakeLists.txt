cmake_minimum_required(VERSION 3.18)
project(tempera_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(nanobind CONFIG REQUIRED)

file(GLOB TEMPERA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/procedural/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/bdpt/*.cpp)
nanobind_add_module(_core NOMINSIZE ${TEMPERA_SOURCES})
# -ffp-contract=off keeps results bit-identical between builds; no -ffast-math,
# because the NaN/Inf guards must survive optimisation.
target_compile_options(_core PRIVATE -O3 -ffp-contract=off -Wall -Wextra)

# Sanitizer builds (make test-asan, make test-tsan): TEMPERA_SANITIZE=address,undefined or
# thread. The module then needs the sanitizer's runtime preloaded into Python.
set(TEMPERA_SANITIZE "" CACHE STRING "sanitizers to build the core with, e.g. address,undefined")
if(TEMPERA_SANITIZE)
  target_compile_options(_core PRIVATE -fsanitize=${TEMPERA_SANITIZE} -fno-omit-frame-pointer -g
                         -fno-sanitize-recover=undefined)
  target_link_options(_core PRIVATE -fsanitize=${TEMPERA_SANITIZE})
endif()
install(TARGETS _core LIBRARY DESTINATION tempera)
