include(GoogleTest)

# Third-party test data lives beside the repository (../shared/assets); tests
# that need it skip with the reason when it is absent.
set(TOONBAKE_ASSETS_DIR "${PROJECT_SOURCE_DIR}/../shared/assets" CACHE PATH "shared third-party glTF assets")
set(TOONBAKE_TEST_OUT "${PROJECT_BINARY_DIR}/test-output")

function(toonbake_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE toonbake_bake GTest::gtest_main toonbake_warnings)
  target_compile_definitions(${name} PRIVATE
    TOONBAKE_ASSETS_DIR="${TOONBAKE_ASSETS_DIR}"
    TOONBAKE_TEST_OUT="${TOONBAKE_TEST_OUT}"
    TOONBAKE_CLI="$<TARGET_FILE:toonbake>"
    TOONBAKE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

toonbake_test(loader_test loader_test.cpp test_util.cpp)
toonbake_test(validator_suite_test validator_suite_test.cpp test_util.cpp)

# Writer: JSON/GLB layout, atomic output, Draco round trip (decodes with draco::Decoder).
toonbake_test(writer_test writer_test.cpp)
target_link_libraries(writer_test PRIVATE draco::draco)

# The procedural VR level fixture (fixtures/vr_level.h): pinned counts, validity, determinism.
add_executable(fixture_test fixture_test.cpp)
target_link_libraries(fixture_test PRIVATE toonbake_fixtures GTest::gtest_main toonbake_warnings)
gtest_discover_tests(fixture_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The round trip writes its outputs for the validator step, so it runs as one
# ctest test that the validator test depends on.
add_executable(roundtrip_test roundtrip_test.cpp test_util.cpp)
target_link_libraries(roundtrip_test PRIVATE toonbake_bake GTest::gtest_main toonbake_warnings)
target_compile_definitions(roundtrip_test PRIVATE TOONBAKE_ASSETS_DIR="${TOONBAKE_ASSETS_DIR}" TOONBAKE_TEST_OUT="${TOONBAKE_TEST_OUT}")
add_test(NAME RoundTrip COMMAND roundtrip_test)
set_tests_properties(RoundTrip PROPERTIES FIXTURES_SETUP roundtrip_files TIMEOUT 900)
find_program(NODE node REQUIRED)
add_test(NAME RoundTripValidator
  COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate_pairs.mjs
    ${TOONBAKE_TEST_OUT}/roundtrip/manifest.tsv ${TOONBAKE_TEST_OUT}/roundtrip_draco/manifest.tsv)
set_tests_properties(RoundTripValidator PROPERTIES FIXTURES_REQUIRED roundtrip_files TIMEOUT 600)

toonbake_test(cli_test cli_test.cpp test_util.cpp)
add_dependencies(cli_test toonbake)

# tinygltf as an independent reader of our output, with its Draco decoder
# compiled in (one TU, see DESIGN.md); Debian's libtinygltf is not linked.
add_executable(tinygltf_crosscheck_test tinygltf_crosscheck_test.cpp test_util.cpp)
target_link_libraries(tinygltf_crosscheck_test PRIVATE toonbake_bake draco::draco GTest::gtest_main)
target_compile_definitions(tinygltf_crosscheck_test PRIVATE TOONBAKE_ASSETS_DIR="${TOONBAKE_ASSETS_DIR}" TOONBAKE_TEST_OUT="${TOONBAKE_TEST_OUT}")
add_test(NAME TinygltfCrossCheck COMMAND tinygltf_crosscheck_test)
set_tests_properties(TinygltfCrossCheck PROPERTIES FIXTURES_REQUIRED roundtrip_files TIMEOUT 600)
