# Material passes over the Scene model only: PBR / MToon → toon materials,
# material dedup, textures through OpenImageIO (decode, resize, dedup).
find_package(OpenImageIO CONFIG REQUIRED)
# Debian 12's OpenImageIO target lists /usr/include/opencv4, which does not
# exist and makes CMake refuse the target (DESIGN.md): drop it.
foreach(target OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
  if(TARGET ${target})
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(dirs)
      list(FILTER dirs EXCLUDE REGEX "opencv4")
      set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${dirs}")
    endif()
  endif()
endforeach()

add_library(toonbake_material STATIC
  toon_model.cpp
  pbr_to_toon.cpp
  mtoon_interop.cpp
  toon_config.cpp
  material_dedup.cpp
  texture_resize.cpp
  toon_materials.cpp
)
target_include_directories(toonbake_material PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(toonbake_material PUBLIC toonbake_scene PRIVATE OpenImageIO::OpenImageIO toonbake_warnings)
