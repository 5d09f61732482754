# Material passes over the Scene model only: PBR / MToon → toon materials,
# material dedup, textures (decode, resize, dedup) through the image codec
# plugin. OpenImageIO is linked by the plugin only (image_codec.h says why).
find_package(OpenImageIO CONFIG REQUIRED)
# Debian 12's OpenImageIO target lists /usr/include/opencv4, which does not
# exist and makes CMake refuse the target (docs/design-notes.md): drop it.
foreach(target OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
  if(TARGET ${target})
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(dirs)
      list(FILTER dirs EXCLUDE REGEX "opencv4")
      set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${dirs}")
    endif()
  endif()
endforeach()

# The image codec plugin: dlopen()ed by image_codec.cpp when a texture must be
# decoded, encoded or resized. The only target that links OpenImageIO.
add_library(toonbake_imagecodec MODULE image_codec_oiio.cpp)
target_link_libraries(toonbake_imagecodec PRIVATE OpenImageIO::OpenImageIO toonbake_warnings)
toonbake_layer(toonbake_imagecodec material)
set_target_properties(toonbake_imagecodec PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/toonbake)
install(TARGETS toonbake_imagecodec LIBRARY DESTINATION lib/toonbake)

add_library(toonbake_material STATIC
  toon_model.cpp
  pbr_to_toon.cpp
  mtoon_interop.cpp
  toon_config.cpp
  material_dedup.cpp
  material_families.cpp
  texture_atlas.cpp
  image_resample.cpp
  texture_resize.cpp
  jpeg_decodes.cpp
  image_codec.cpp
  toon_materials.cpp
)
toonbake_layer(toonbake_material material)
# libjpeg-turbo: validating JPEG textures (jpeg_decodes.h).
find_package(JPEG REQUIRED)
target_link_libraries(toonbake_material PUBLIC toonbake_scene PRIVATE ${CMAKE_DL_LIBS} toonbake_warnings PkgConfig::STB JPEG::JPEG)
# Where image_codec.cpp looks for the plugin (after $TOONBAKE_PLUGIN_DIR, before
# <exe>/../lib/toonbake). Executables that can reach texture code also
# add_dependencies() on toonbake_imagecodec (cli/, tests/); this one makes any
# other consumer of the static library wait for the module as well.
target_compile_definitions(toonbake_material PRIVATE
  TOONBAKE_IMAGECODEC_FILE="$<TARGET_FILE_NAME:toonbake_imagecodec>"
  TOONBAKE_BUILD_PLUGIN_DIR="$<TARGET_FILE_DIR:toonbake_imagecodec>")
add_dependencies(toonbake_material toonbake_imagecodec)
