# The Scene model: header plus the small helpers every pass may use.
add_library(toonbake_scene STATIC scene_ops.cpp)
target_include_directories(toonbake_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(toonbake_scene PUBLIC nlohmann_json::nlohmann_json PRIVATE toonbake_warnings)

# I/O and orchestration: loader, writer, inspect.
add_library(toonbake_bake STATIC
  accessors.cpp
  atomic_file.cpp
  bake_cache.cpp
  bake_options_json.cpp
  bake_pipeline.cpp
  baked_transform.cpp
  cel_lod_pass.cpp
  batch.cpp
  batch_inputs.cpp
  cluster_merge.cpp
  draw_batching.cpp
  binary_data.cpp
  draco_decode.cpp
  draco_encode.cpp
  error.cpp
  file_access.cpp
  frame_cost.cpp
  glb_container.cpp
  inspect.cpp
  json_fields.cpp
  loader.cpp
  mesh_instancing.cpp
  primitive_topology.cpp
  sha256.cpp
  static_objects.cpp
  visibility_clustering.cpp
  writer.cpp
)
target_include_directories(toonbake_bake PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(toonbake_bake PUBLIC toonbake_scene toonbake_mesh toonbake_material fmt::fmt
  PRIVATE toonbake_warnings draco::draco meshoptimizer::meshoptimizer)
