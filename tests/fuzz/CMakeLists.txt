# libFuzzer targets (docs/fuzzing.md). Included from the top-level
# CMakeLists.txt when TOONBAKE_FUZZ is ON, after every other folder, so that it
# can instrument the whole tree. Configure a build directory of its own:
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DTOONBAKE_FUZZ=ON \
#     -DTOONBAKE_TESTS=OFF -DTOONBAKE_BENCH=OFF
#   cmake --build build-fuzz --target toonbake_fuzz
option(TOONBAKE_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; instruments the whole tree)" OFF)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "TOONBAKE_FUZZ needs clang for C and C++ (libFuzzer): configure a fresh build directory "
                      "with CC=clang CXX=clang++ (Debian: apt-get install clang libclang-rt-14-dev)")
endif()
if(TOONBAKE_SANITIZE OR TOONBAKE_TSAN)
  message(FATAL_ERROR "TOONBAKE_FUZZ brings its own sanitizers: leave TOONBAKE_SANITIZE and TOONBAKE_TSAN OFF")
endif()

# Libraries get the coverage instrumentation without libFuzzer's main; the
# fuzz executables link libFuzzer. UBSan findings abort (no recovery), so
# libFuzzer records them as crashes.
set(TOONBAKE_FUZZ_COMMON_FLAGS -fno-sanitize-recover=all -fno-omit-frame-pointer)
set(TOONBAKE_FUZZ_LIB_FLAGS -fsanitize=fuzzer-no-link,address,undefined ${TOONBAKE_FUZZ_COMMON_FLAGS})
set(TOONBAKE_FUZZ_EXE_FLAGS -fsanitize=fuzzer,address,undefined ${TOONBAKE_FUZZ_COMMON_FLAGS})

# Every target the project defined so far (all folders are added before this
# one), so that the whole tree is built with the sanitizers.
function(toonbake_fuzz_collect dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    if(NOT sub STREQUAL CMAKE_CURRENT_SOURCE_DIR)
      toonbake_fuzz_collect(${sub} more)
      list(APPEND targets ${more})
    endif()
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

toonbake_fuzz_collect(${PROJECT_SOURCE_DIR} project_targets)
foreach(target IN LISTS project_targets)
  get_target_property(type ${target} TYPE)
  if(type MATCHES "^(STATIC_LIBRARY|OBJECT_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|EXECUTABLE)$")
    target_compile_options(${target} PRIVATE ${TOONBAKE_FUZZ_LIB_FLAGS})
  endif()
  # Executables and shared objects of the tree (the toonbake CLI, the image
  # codec plugin) link the sanitizer runtimes, not libFuzzer.
  if(type MATCHES "^(SHARED_LIBRARY|MODULE_LIBRARY|EXECUTABLE)$")
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endforeach()

# One fuzz target: tests/fuzz/<name>.cpp linked with `libs`.
add_custom_target(toonbake_fuzz)
function(toonbake_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN} toonbake_warnings)
  target_compile_options(${name} PRIVATE ${TOONBAKE_FUZZ_EXE_FLAGS})
  target_link_options(${name} PRIVATE ${TOONBAKE_FUZZ_EXE_FLAGS})
  add_dependencies(toonbake_fuzz ${name})
endfunction()

toonbake_fuzzer(fuzz_glb toonbake_scene)
toonbake_fuzzer(fuzz_gltf toonbake_scene)
toonbake_fuzzer(fuzz_baked toonbake::runtime)
toonbake_fuzzer(fuzz_toon_config toonbake_material)
toonbake_fuzzer(fuzz_batch_manifest toonbake_bake)
