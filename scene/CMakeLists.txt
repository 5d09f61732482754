# The bottom layer: the Scene model and everything that reads or writes it
# (loader, writer, accessors, GLB, Draco and meshopt codecs, file access,
# atomic files, inspect), plus what every pass shares: the one error type,
# the one thread pool (parallel_for.h), the scene helpers.
configure_file(version.h.in ${PROJECT_BINARY_DIR}/generated/scene/version.h @ONLY)

add_library(toonbake_scene STATIC
  accessors.cpp
  atomic_file.cpp
  binary_data.cpp
  byte_arena.cpp
  draco_decode.cpp
  draco_encode.cpp
  encoded_accessor.cpp
  equal_streams.cpp
  error.cpp
  file_access.cpp
  glb_container.cpp
  image_type.cpp
  inspect.cpp
  json_fields.cpp
  loader.cpp
  parse_json_document.cpp
  primitive_topology.cpp
  referenced_files.cpp
  scene_ops.cpp
  sha256.cpp
  writer.cpp
)
toonbake_layer(toonbake_scene scene)
target_include_directories(toonbake_scene PUBLIC ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(toonbake_scene PUBLIC nlohmann_json::nlohmann_json fmt::fmt glm::glm
  PRIVATE toonbake_warnings draco::draco meshoptimizer::meshoptimizer)
