cmake_minimum_required(VERSION 3.25)
project(toonbake VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(TOONBAKE_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(TOONBAKE_TESTS "Build the tests" ON)
option(TOONBAKE_BENCH "Build the benchmarks" ON)

# Warnings for our own code only (set per target through this interface).
add_library(toonbake_warnings INTERFACE)
target_compile_options(toonbake_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wconversion -Wno-sign-conversion)

if(TOONBAKE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(nlohmann_json CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
find_package(meshoptimizer CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

configure_file(bake/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/toonbake_version.h @ONLY)

add_subdirectory(bake)
add_subdirectory(fixtures)
add_subdirectory(mesh)
add_subdirectory(material)
add_subdirectory(runtime)
add_subdirectory(cli)

if(TOONBAKE_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  add_subdirectory(tests)
endif()
