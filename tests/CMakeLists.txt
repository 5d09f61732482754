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
