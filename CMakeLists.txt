# The compiled core (jumpbot_pin.compiled._core): the simulator's hot loop and the jump law in C++ on
# Pinocchio, bound with nanobind. Built by `pip install .` through scikit-build-core. Where there is no C++17
# compiler, or the pin wheel's C++ package cannot be found, nothing is compiled and the package runs on its
# Python path (it says so once at run time).
cmake_minimum_required(VERSION 3.18)
project(jumpbot_pin LANGUAGES NONE)

# the shipped robot description, inside the package of a wheel (description/urdf.py finds it there)
install(FILES robot/jumpbot.urdf DESTINATION jumpbot_pin/description)

include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  message(WARNING "jumpbot_pin: no C++ compiler found; the compiled core is not built (Python path only)")
  return()
endif()
enable_language(CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
# the pin wheel's C++ package lives under its cmeel prefix; the same pin must be used at run time
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
list(APPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
find_package(pinocchio 4.1.0 EXACT CONFIG QUIET)
if(NOT pinocchio_FOUND)
  message(WARNING "jumpbot_pin: Pinocchio 4.1.0's C++ package not found under '${CMEEL_PREFIX}' "
                  "(pin, cmeel-eigen, cmeel-urdfdom-headers); the compiled core is not built")
  return()
endif()

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE)
find_package(nanobind CONFIG REQUIRED)

# NOMINSIZE: nanobind's default -Os makes the inlined Pinocchio code ~5x slower. No -march=native: Eigen's
# alignment would change and no longer match the pin wheel's libpinocchio_default.so.
nanobind_add_module(_core NOMINSIZE
  cpp/module.cpp
  cpp/plant.cpp
  cpp/segment.cpp
  cpp/jump_law.cpp
  cpp/location.cpp
  cpp/planar_aba.cpp
  cpp/generated/aba_air.c
  cpp/generated/aba_ground.c
  cpp/generated/aba_flat.c)
# the generated ABA is C; compiled here as C++ (the project enables no C compiler)
set_source_files_properties(cpp/generated/aba_air.c cpp/generated/aba_ground.c cpp/generated/aba_flat.c
  PROPERTIES LANGUAGE CXX)
target_include_directories(_core PRIVATE cpp)
target_link_libraries(_core PRIVATE pinocchio::pinocchio_default)
target_compile_definitions(_core PRIVATE JUMPBOT_PINOCCHIO_VERSION="${pinocchio_VERSION}")
# find libpinocchio_default.so in the installed pin wheel: site-packages/jumpbot_pin/compiled/_core.so
set_target_properties(_core PROPERTIES
  INSTALL_RPATH "$ORIGIN/../../cmeel.prefix/lib;${CMEEL_PREFIX}/lib"
  BUILD_WITH_INSTALL_RPATH OFF)
install(TARGETS _core LIBRARY DESTINATION jumpbot_pin/compiled)
