# Geometry passes over the Scene model only (bake/scene.h, bake/scene_ops.h).
add_library(toonbake_mesh STATIC
  angle_weighted_normals.cpp
  outline_normal_storage.cpp
  outline_normals.cpp
  outline_selection.cpp
  position_weld.cpp
)
target_include_directories(toonbake_mesh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(toonbake_mesh PUBLIC toonbake_scene PRIVATE toonbake_warnings)
# Same bits on every machine and for every thread count: no FMA contraction.
target_compile_options(toonbake_mesh PRIVATE -ffp-contract=off)
