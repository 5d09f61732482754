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

option(TOONBAKE_TSAN "Build with ThreadSanitizer (the suites that run threads, in CI: .ci/test)" OFF)
if(TOONBAKE_SANITIZE AND TOONBAKE_TSAN)
  message(FATAL_ERROR "TOONBAKE_SANITIZE (ASan) and TOONBAKE_TSAN cannot be combined")
endif()
if(TOONBAKE_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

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

find_package(glm CONFIG REQUIRED)

# Folders are layers, each one library: scene <- mesh, material <- bake <- cli;
# fixtures sit on scene; runtime/ depends on none of them (only the baked file
# format). Includes are written from the repository root ("scene/scene.h").
# Each layer exports an include root that holds only its own folder (a link
# under build/layers/<folder>/), so a library can include the folders of the
# libraries it links and no others: an include that points up does not compile.
# .ci/check-layers says the same for every file, tests included.
function(toonbake_layer target folder)
  set(root ${PROJECT_BINARY_DIR}/layers/${folder})
  get_filename_component(parent ${root}/${folder} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  if(NOT EXISTS ${root}/${folder})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder} ${root}/${folder} SYMBOLIC)
  endif()
  target_include_directories(${target} PUBLIC ${root})
endfunction()

add_subdirectory(scene)
add_subdirectory(mesh)
add_subdirectory(material)
add_subdirectory(bake)
add_subdirectory(fixtures)
add_subdirectory(runtime)
add_subdirectory(cli)

if(TOONBAKE_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  add_subdirectory(tests)
endif()

if(TOONBAKE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
