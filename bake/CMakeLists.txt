# The top of the pipeline: bakeScene()/bakeFile() run the passes in order
# (pipeline.h), the batching pass (batching/: its seven steps share one
# options struct and run only from here), and `batch` with its cache.
add_library(toonbake_bake STATIC
  bake_cache.cpp
  bake_options_json.cpp
  pipeline.cpp
  batch.cpp
  batch_inputs.cpp
  drop_unread_streams.cpp
  gpu_draw_table.cpp
  memory_estimate.cpp
  batching/baked_transform.cpp
  batching/cluster_merge.cpp
  batching/draw_batching.cpp
  batching/frame_cost.cpp
  batching/mesh_instancing.cpp
  batching/static_objects.cpp
  batching/visibility_clustering.cpp
)
toonbake_layer(toonbake_bake bake)
target_link_libraries(toonbake_bake PUBLIC toonbake_scene toonbake_mesh toonbake_material
  PRIVATE toonbake_warnings)
