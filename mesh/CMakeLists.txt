# Geometry passes over the Scene model only (scene/): outline normals, the
# cel-LOD pass (cel_lod_pass.h) and the algorithms under it.
find_package(OpenMesh REQUIRED)
add_library(toonbake_mesh STATIC
  angle_weighted_normals.cpp
  cel_lod_pass.cpp
  cel_band_error.cpp
  cel_ndotl.cpp
  similar_copy.cpp
  similar_part.cpp
  hausdorff.cpp
  flat_change_bound.cpp
  hausdorff_bound.cpp
  triangle_grid.cpp
  vertical_bound.cpp
  lod_chain.cpp
  lod_simplify.cpp
  outline_normal_storage.cpp
  outline_normals.cpp
  outline_selection.cpp
  position_weld.cpp
  quantize_streams.cpp
)
toonbake_layer(toonbake_mesh mesh)
target_link_libraries(toonbake_mesh PUBLIC toonbake_scene PRIVATE toonbake_warnings meshoptimizer::meshoptimizer)
# Same bits on every machine and for every thread count: no FMA contraction.
target_compile_options(toonbake_mesh PRIVATE -ffp-contract=off)

# OpenMesh's Decimater, for the simplifier comparison in tests/bench (not in the bake).
add_library(toonbake_mesh_openmesh STATIC lod_simplify_openmesh.cpp)

target_link_libraries(toonbake_mesh_openmesh PUBLIC toonbake_mesh PRIVATE OpenMeshCore OpenMeshTools)
