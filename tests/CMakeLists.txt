# Tests sit above every layer and may include any of them (root-relative).
include_directories(${PROJECT_SOURCE_DIR})

include(GoogleTest)

# Third-party test data lives beside the repository (../shared/assets); tests
# that need it skip with the reason when it is absent.
set(TOONBAKE_ASSETS_DIR "${PROJECT_SOURCE_DIR}/../shared/assets" CACHE PATH "shared third-party glTF assets")
set(TOONBAKE_TEST_OUT "${PROJECT_BINARY_DIR}/test-output")

# The helpers every suite shares (tests/test_util.h), compiled once.
add_library(toonbake_test_util STATIC test_util.cpp)
target_link_libraries(toonbake_test_util PUBLIC toonbake_bake PRIVATE toonbake_warnings)
target_compile_definitions(toonbake_test_util PRIVATE
  TOONBAKE_ASSETS_DIR="${TOONBAKE_ASSETS_DIR}" TOONBAKE_TEST_OUT="${TOONBAKE_TEST_OUT}")

# Test code is compiled at -O1: it spends its time in the libraries (built as
# the build type says), and -O2's inlining of GoogleTest's and nlohmann's
# templates made these the slowest files of the build (runtime_test.cpp:
# 31 s at -O2 -g, 17 s at -O1 -g1, measured). The last -O on the line wins.
function(toonbake_test_target name)
  target_link_libraries(${name} PRIVATE toonbake_test_util toonbake_bake GTest::gtest_main toonbake_warnings)
  target_compile_options(${name} PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O1>)
endfunction()

function(toonbake_test name)
  add_executable(${name} ${ARGN})
  toonbake_test_target(${name})
  target_compile_definitions(${name} PRIVATE
    TOONBAKE_ASSETS_DIR="${TOONBAKE_ASSETS_DIR}"
    TOONBAKE_TEST_OUT="${TOONBAKE_TEST_OUT}"
    TOONBAKE_CLI="$<TARGET_FILE:toonbake>"
    TOONBAKE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Any bake may decode textures: the codec plugin is loaded at run time.
  add_dependencies(${name} toonbake_imagecodec)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# A suite that writes baked files for a later validator step: one ctest test
# (named `test`) that sets up the ctest fixture `files` the validator requires.
function(toonbake_writing_test name test files timeout)
  add_executable(${name} ${ARGN})
  toonbake_test_target(${name})
  target_compile_definitions(${name} PRIVATE
    TOONBAKE_ASSETS_DIR="${TOONBAKE_ASSETS_DIR}"
    TOONBAKE_TEST_OUT="${TOONBAKE_TEST_OUT}"
    TOONBAKE_CLI="$<TARGET_FILE:toonbake>")
  add_dependencies(${name} toonbake_imagecodec)
  add_test(NAME ${test} COMMAND ${name})
  set_tests_properties(${test} PROPERTIES FIXTURES_SETUP ${files} TIMEOUT ${timeout})
endfunction()

toonbake_test(loader_test loader_test.cpp)
toonbake_test(validator_suite_test validator_suite_test.cpp)

# Writer: JSON/GLB layout, atomic output, Draco round trip (decodes with draco::Decoder).
toonbake_test(writer_test writer_test.cpp)
target_link_libraries(writer_test PRIVATE draco::draco)
# The loader's parallel JSON parse: the same Json, or the same error, as Json::parse.
toonbake_test(parse_json_document_test parse_json_document_test.cpp)
target_link_libraries(parse_json_document_test PRIVATE toonbake_fixtures)
# Batching's clustering: the exact nearest-neighbour sweep, thread-count invariance.
toonbake_test(visibility_clustering_test visibility_clustering_test.cpp)
# The writer's stream encodings, its arena and its parallel encoding (any thread count, same file).
toonbake_test(encoded_accessor_test encoded_accessor_test.cpp)

# The procedural VR level fixture (fixtures/vr_level.h): pinned counts, validity, determinism.
# The asset-yard fixture (fixtures/asset_yard.h) on three assets of ../shared/assets.
toonbake_test(asset_yard_test asset_yard_test.cpp)
target_link_libraries(asset_yard_test PRIVATE toonbake_fixtures)
add_executable(fixture_test fixture_test.cpp)
target_link_libraries(fixture_test PRIVATE toonbake_fixtures GTest::gtest_main toonbake_warnings)
gtest_discover_tests(fixture_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The round trip writes its outputs for the validator step, so it runs as one
# ctest test that the validator test depends on.
toonbake_writing_test(roundtrip_test RoundTrip roundtrip_files 900 roundtrip_test.cpp)
find_program(NODE node REQUIRED)
add_test(NAME RoundTripValidator
  COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate_pairs.mjs
    ${TOONBAKE_TEST_OUT}/roundtrip/manifest.tsv ${TOONBAKE_TEST_OUT}/roundtrip_draco/manifest.tsv)
set_tests_properties(RoundTripValidator PROPERTIES FIXTURES_REQUIRED roundtrip_files TIMEOUT 600)

toonbake_test(cli_test cli_test.cpp ../cli/one_bake_heap.cpp)
add_dependencies(cli_test toonbake)

# tinygltf as an independent reader of our output, with its Draco decoder
# compiled in (one TU, see docs/design-notes.md); Debian's libtinygltf is not linked.
add_executable(tinygltf_crosscheck_test tinygltf_crosscheck_test.cpp)
target_link_libraries(tinygltf_crosscheck_test PRIVATE toonbake_test_util toonbake_bake draco::draco GTest::gtest_main)
target_compile_options(tinygltf_crosscheck_test PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O1>)
target_compile_definitions(tinygltf_crosscheck_test PRIVATE TOONBAKE_ASSETS_DIR="${TOONBAKE_ASSETS_DIR}" TOONBAKE_TEST_OUT="${TOONBAKE_TEST_OUT}")
add_dependencies(tinygltf_crosscheck_test toonbake_imagecodec)
add_test(NAME TinygltfCrossCheck COMMAND tinygltf_crosscheck_test)
set_tests_properties(TinygltfCrossCheck PROPERTIES FIXTURES_REQUIRED roundtrip_files TIMEOUT 600)

toonbake_test(batch_test batch_test.cpp)
add_dependencies(batch_test toonbake)

# Outline-normal benchmark driver (tests/bench/outline_bench.sh runs it; not a test).
if(TOONBAKE_BENCH)
  add_executable(outline_bench bench/outline_bench.cpp)
  target_link_libraries(outline_bench PRIVATE toonbake_bake toonbake_mesh toonbake_warnings)
  add_dependencies(outline_bench toonbake_imagecodec)
  # Cel-LOD benchmark driver (tests/bench/lod_bench.sh): our metric on any output, meshopt vs OpenMesh.
  add_executable(lod_bench bench/lod_bench.cpp)
  target_link_libraries(lod_bench PRIVATE toonbake_bake toonbake_mesh toonbake_mesh_openmesh toonbake_warnings)
  add_dependencies(lod_bench toonbake_imagecodec)
endif()

# Toon materials (material/): conversion rules, MToon/VRM inputs, config errors,
# image dedup/resize, CLI exit code for a bad config.
toonbake_test(toon_material_test toon_material_test.cpp)
target_link_libraries(toon_material_test PRIVATE toonbake_material)
target_compile_definitions(toon_material_test PRIVATE TOONBAKE_IMAGECODEC_TEST_FILE="$<TARGET_FILE_NAME:toonbake_imagecodec>")
add_dependencies(toon_material_test toonbake)
# The textured models baked with toon materials, then checked by gltf-validator.
toonbake_writing_test(toon_bake_test ToonBake toon_files 900 toon_bake_test.cpp)
add_test(NAME ToonValidator
  COMMAND sh -c "${NODE} '${CMAKE_CURRENT_SOURCE_DIR}/validate.mjs' '${TOONBAKE_TEST_OUT}'/toon/*.glb")
set_tests_properties(ToonValidator PROPERTIES FIXTURES_REQUIRED toon_files TIMEOUT 600)

# Outline normals: hard cases with exact answers, skinned assets, and every
# asset against an in-test reference; the bakes go to test-output for the
# validator step (OutlineNormalsValidator).
toonbake_test(outline_normals_test outline_normals_test.cpp)
target_link_libraries(outline_normals_test PRIVATE toonbake_mesh)
toonbake_writing_test(outline_normals_assets_test OutlineNormalsAssets outline_normal_files 900
  outline_normals_assets_test.cpp)
add_test(NAME OutlineNormalsValidator
  COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate_pairs.mjs ${TOONBAKE_TEST_OUT}/outline_normals/manifest.tsv)
set_tests_properties(OutlineNormalsValidator PROPERTIES FIXTURES_REQUIRED outline_normal_files TIMEOUT 600)

# The quantize pass (mesh/quantize_streams.h) and the writer's integer streams.
toonbake_test(quantize_streams_test quantize_streams_test.cpp)
target_link_libraries(quantize_streams_test PRIVATE toonbake_mesh)
toonbake_test(drop_unread_streams_test drop_unread_streams_test.cpp)
# Every loadable third-party asset through the default bake (quantized), and with --compress:
# validator-clean inputs must give validator-clean outputs.
foreach(variant default compress)
  set(extra)
  if(variant STREQUAL compress)
    set(extra --compress)
  endif()
  add_test(NAME BakeAllValidator.${variant}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bake_all_validate.sh $<TARGET_FILE:toonbake> ${TOONBAKE_ASSETS_DIR}
      ${TOONBAKE_TEST_OUT}/bake_all_${variant} ${extra})
  set_tests_properties(BakeAllValidator.${variant} PROPERTIES TIMEOUT 900)
endforeach()

toonbake_test(image_resample_test image_resample_test.cpp)
target_link_libraries(image_resample_test PRIVATE toonbake_material)

# The batching pass (bake/batching/draw_batching.h): families, instancing, cluster merge
# on the VR level fixture and hand-built scenes; world-space triangles compared.
toonbake_test(draw_batching_test draw_batching_test.cpp)
target_link_libraries(draw_batching_test PRIVATE toonbake_fixtures toonbake_material)
add_dependencies(draw_batching_test toonbake)
toonbake_test(texture_atlas_test texture_atlas_test.cpp)
target_link_libraries(texture_atlas_test PRIVATE toonbake_material)
# The Vulkan runtime (runtime/) on lavapipe with the validation layer on:
# loader refusals, draw counts vs inspect, stereo, culling, LOD, outlines,
# golden images (tests/golden/README.md), render/compare through the CLI.
toonbake_test(runtime_test runtime_test.cpp)
target_link_libraries(runtime_test PRIVATE toonbake_runtime toonbake_fixtures)
add_dependencies(runtime_test toonbake)
# The renderer's Vulkan 1.1 + extensions path (runtime/src/vk_context.h), on lavapipe.
gtest_discover_tests(runtime_test TEST_PREFIX "Vk11." TEST_FILTER "RuntimeRender.*" DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 600 ENVIRONMENT "TOONBAKE_VULKAN_API=1.1")
# GPU-driven frames (runtime/src/gpu_driven.cpp) against the CPU path, and the
# bake for them (bake --target gpu-driven, bake/gpu_draw_table.h).
toonbake_test(gpu_driven_test gpu_driven_test.cpp)
target_link_libraries(gpu_driven_test PRIVATE toonbake_runtime toonbake_fixtures)
# The runtime as a game would take it: installed, found with find_package(toonbake).
add_test(NAME RuntimeInstall COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh
  ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${TOONBAKE_TEST_OUT}/runtime_install $<TARGET_FILE:toonbake>)
set_tests_properties(RuntimeInstall PROPERTIES TIMEOUT 300)
# Cel LOD (mesh/cel_lod_pass.h, mesh/lod_*.h): hard cases, claims re-measured;
# its bakes go to test-output/lod for the validator step.
toonbake_writing_test(lod_test CelLod lod_files 600 lod_test.cpp)
add_dependencies(lod_test toonbake)
add_test(NAME LodValidator
  COMMAND sh -c "${NODE} '${CMAKE_CURRENT_SOURCE_DIR}/validate.mjs' '${TOONBAKE_TEST_OUT}'/lod/*.glb && ${NODE} '${CMAKE_CURRENT_SOURCE_DIR}/validate_pairs.mjs' '${TOONBAKE_TEST_OUT}/lod_assets/manifest.tsv'")
set_tests_properties(LodValidator PROPERTIES FIXTURES_REQUIRED lod_files TIMEOUT 600)

# Batching seen through the runtime: compare along a path and during every
# animation, and the level 1e5 m from the origin (lavapipe).
toonbake_test(batching_render_test batching_render_test.cpp)
target_link_libraries(batching_render_test PRIVATE toonbake_material)
add_dependencies(batching_render_test toonbake)

# Every TOONBAKE_* extension in baked outputs (the fixture as GLB and .gltf, a VRM 0.x and an
# MToon 1.0 asset) against its JSON Schema in docs/extensions/ (validate_extensions.mjs, ajv).
add_test(NAME ExtensionSchemas COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/extension_schemas.sh
  $<TARGET_FILE:toonbake> ${NODE} ${TOONBAKE_TEST_OUT}/extension_schemas ${TOONBAKE_ASSETS_DIR})
set_tests_properties(ExtensionSchemas PROPERTIES TIMEOUT 300)

# The real-client test (tests/browser/, docs/testing.md#real-client-test): three.js r187's
# GLTFLoader, with and without @pixiv/three-vrm 3.5.5, in Debian's headless Chromium loads the
# fixture and the assets of tests/browser/real_client_cases.json, original and default bake.
# RealClient.Run bakes and renders (screenshots stay in test-output/real-client/screenshots);
# the checks judge its report. RealClient.FixtureColours is the fixture's colour check on its
# own, so that issue 14's family-colour defect (member colours only in COLOR_0, which MToon
# ignores: barrels white under three-vrm) shows as one entry of its own.
set(TOONBAKE_RC_OUT ${TOONBAKE_TEST_OUT}/real-client)
add_test(NAME RealClient.Run COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/real_client_test.sh run
  $<TARGET_FILE:toonbake> ${NODE} ${TOONBAKE_ASSETS_DIR} ${TOONBAKE_RC_OUT})
set_tests_properties(RealClient.Run PROPERTIES FIXTURES_SETUP RealClientReport TIMEOUT 300 LABELS real-client)
foreach(check IN ITEMS Errors:errors DrawCalls:draws Colours:colours FixtureColours:fixture-colours)
  string(REPLACE ":" ";" parts ${check})
  list(GET parts 0 name)
  list(GET parts 1 kind)
  add_test(NAME RealClient.${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/real_client_test.sh check
    ${kind} ${NODE} ${TOONBAKE_RC_OUT})
  set_tests_properties(RealClient.${name} PROPERTIES FIXTURES_REQUIRED RealClientReport TIMEOUT 60 LABELS real-client)
endforeach()

# The certified Hausdorff bound the cel-LOD levels are judged by.
toonbake_test(hausdorff_bound_test hausdorff_bound_test.cpp)
# Its shortcut for levels that only re-triangulated flat regions.
toonbake_test(flat_change_bound_test flat_change_bound_test.cpp)
toonbake_test(vertical_bound_test vertical_bound_test.cpp)
# Meshes that are one mesh turned, moved and scaled: they carry one LOD chain.
toonbake_test(similar_copy_test similar_copy_test.cpp)
toonbake_test(similar_part_test similar_part_test.cpp)
toonbake_test(triangle_grid_test triangle_grid_test.cpp)
toonbake_test(cel_band_error_test cel_band_error_test.cpp)
