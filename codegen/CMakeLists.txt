# Build the generated controller (codegen/generate.py --out DIR) with CMake:
#
#   cmake -S codegen -B build/cmake -DSMEHS_GEN=/abs/path/to/DIR && cmake --build build/cmake
#
# Targets: <prefix> (static firmware library: API + CasADi controller), <prefix>_plant
# (plant model, software-in-the-loop), and on the host <prefix>_replay (CSV replay,
# the generated folder's replay.c). Build type: Release unless -DCMAKE_BUILD_TYPE is given.
# For a cross build pass a toolchain file (e.g. arm-none-eabi-gcc with
# -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16); the library has no heap,
# OS or stdio dependencies.
cmake_minimum_required(VERSION 3.13)
project(smehs_controller C)

# An optimised build unless asked otherwise (-DCMAKE_BUILD_TYPE=Debug): CMake's own
# default (no build type) compiles without optimisation, about twice the code size.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type (default Release)" FORCE)
endif()

set(SMEHS_GEN "${CMAKE_CURRENT_SOURCE_DIR}/out/smehs" CACHE PATH
    "folder written by codegen/generate.py")
if(NOT EXISTS "${SMEHS_GEN}/codegen.cmake")
  message(FATAL_ERROR "SMEHS_GEN=${SMEHS_GEN} has no codegen.cmake: run codegen/generate.py --out first")
endif()
include("${SMEHS_GEN}/codegen.cmake")

list(TRANSFORM SMEHS_CONTROLLER_SOURCES PREPEND "${SMEHS_GEN}/")
list(TRANSFORM SMEHS_PLANT_SOURCES PREPEND "${SMEHS_GEN}/")

add_library(${SMEHS_PREFIX} STATIC ${SMEHS_CONTROLLER_SOURCES})
add_library(${SMEHS_PREFIX}_plant STATIC ${SMEHS_PLANT_SOURCES})
foreach(lib ${SMEHS_PREFIX} ${SMEHS_PREFIX}_plant)
  target_include_directories(${lib} PUBLIC "${SMEHS_GEN}")
  set_target_properties(${lib} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                        C_EXTENSIONS OFF)
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${lib} PRIVATE ${SMEHS_WARNING_FLAGS})
  endif()
endforeach()

find_library(MATH_LIBRARY m)
if(MATH_LIBRARY)
  target_link_libraries(${SMEHS_PREFIX} PUBLIC ${MATH_LIBRARY})
  target_link_libraries(${SMEHS_PREFIX}_plant PUBLIC ${MATH_LIBRARY})
endif()

if(NOT CMAKE_CROSSCOMPILING)
  add_executable(${SMEHS_PREFIX}_replay "${SMEHS_GEN}/replay.c")
  target_link_libraries(${SMEHS_PREFIX}_replay PRIVATE ${SMEHS_PREFIX})
  set_target_properties(${SMEHS_PREFIX}_replay PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
endif()
