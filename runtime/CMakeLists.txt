# toonbake::runtime — loader for baked files + headless Vulkan toon renderer.
# Depends on the baked file format only (never on bake/). Installable:
# `cmake --install` puts the static library, headers and a toonbake config
# package in the prefix; consumers do find_package(toonbake) and link
# toonbake::runtime.
find_package(Vulkan REQUIRED COMPONENTS glslc)
find_package(glm CONFIG REQUIRED)
find_package(meshoptimizer CONFIG REQUIRED)

# Shaders: compiled at build time with glslc into SPIR-V words (-mfmt=num),
# included into pipelines.cpp. shared.h is the one struct header for C++ and GLSL.
set(TOONBAKE_SHADER_DIR ${CMAKE_CURRENT_SOURCE_DIR}/shaders)
set(TOONBAKE_SHADER_OUT ${CMAKE_CURRENT_BINARY_DIR}/shaders)
file(MAKE_DIRECTORY ${TOONBAKE_SHADER_OUT})
set(shader_outputs)
function(toonbake_shader source output)
  add_custom_command(OUTPUT ${TOONBAKE_SHADER_OUT}/${output}
    COMMAND Vulkan::glslc --target-env=vulkan1.1 -O -mfmt=num ${ARGN} -I ${TOONBAKE_SHADER_DIR}
            -o ${TOONBAKE_SHADER_OUT}/${output} ${TOONBAKE_SHADER_DIR}/${source}
    DEPENDS ${TOONBAKE_SHADER_DIR}/${source} ${TOONBAKE_SHADER_DIR}/shared.h ${TOONBAKE_SHADER_DIR}/common.glsl ${TOONBAKE_SHADER_DIR}/stereo.glsl
            ${TOONBAKE_SHADER_DIR}/gpu_textures.glsl
    COMMENT "glslc ${source} -> ${output}" VERBATIM)
  set(shader_outputs ${shader_outputs} ${TOONBAKE_SHADER_OUT}/${output} PARENT_SCOPE)
endfunction()
toonbake_shader(toon.vert toon.vert.inc)
toonbake_shader(toon.frag toon.frag.inc -DTEXTURED=0)
toonbake_shader(toon.frag toon_textured.frag.inc -DTEXTURED=1)
toonbake_shader(toon.frag toon_blend.frag.inc -DTEXTURED=0 -DBLEND_PASS)
toonbake_shader(toon.frag toon_blend_textured.frag.inc -DTEXTURED=1 -DBLEND_PASS)
toonbake_shader(hull.vert hull.vert.inc)
toonbake_shader(toon.vert toon_instanced.vert.inc -DINSTANCED_STEREO)
toonbake_shader(hull.vert hull_instanced.vert.inc -DINSTANCED_STEREO)
toonbake_shader(hull.frag hull.frag.inc)
# The GPU-driven path (src/gpu_driven.cpp): the same sources with GPU_DRIVEN.
toonbake_shader(toon.vert toon_gpu.vert.inc -DGPU_DRIVEN)
toonbake_shader(toon.vert toon_gpu_instanced.vert.inc -DGPU_DRIVEN -DINSTANCED_STEREO)
toonbake_shader(toon.frag toon_gpu.frag.inc -DTEXTURED=0 -DGPU_DRIVEN)
toonbake_shader(toon.frag toon_gpu_textured.frag.inc -DTEXTURED=1 -DGPU_DRIVEN)
toonbake_shader(toon.frag toon_gpu_blend.frag.inc -DTEXTURED=0 -DBLEND_PASS -DGPU_DRIVEN)
toonbake_shader(toon.frag toon_gpu_blend_textured.frag.inc -DTEXTURED=1 -DBLEND_PASS -DGPU_DRIVEN)
toonbake_shader(hull.vert hull_gpu.vert.inc -DGPU_DRIVEN)
toonbake_shader(hull.vert hull_gpu_instanced.vert.inc -DGPU_DRIVEN -DINSTANCED_STEREO)
toonbake_shader(hull.frag hull_gpu.frag.inc -DGPU_DRIVEN)
toonbake_shader(cull.comp cull.comp.inc)
toonbake_shader(fullscreen.vert fullscreen.vert.inc)
toonbake_shader(screen_outline.frag screen_outline.frag.inc)
add_custom_target(toonbake_shaders DEPENDS ${shader_outputs})

add_library(toonbake_runtime STATIC
  src/baked_container.cpp
  src/baked_accessors.cpp
  src/baked_materials.cpp
  src/baked_loader.cpp
  src/scene_math.cpp
  src/camera.cpp
  src/image_ops.cpp
  src/vk_context.cpp
  src/gpu_scene.cpp
  src/pipelines.cpp
  src/frame.cpp
  src/gpu_driven.cpp
)
add_library(toonbake::runtime ALIAS toonbake_runtime)
add_dependencies(toonbake_runtime toonbake_shaders)
set_target_properties(toonbake_runtime PROPERTIES EXPORT_NAME runtime)
target_include_directories(toonbake_runtime
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${TOONBAKE_SHADER_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/src)
# GLM (header-only) is used inside src/ only, the public headers keep std::array
# types: build-interface only, so the installed package neither exports nor
# needs it (toonbakeConfig.cmake has no find_dependency(glm)).
target_link_libraries(toonbake_runtime PRIVATE Vulkan::Vulkan nlohmann_json::nlohmann_json PkgConfig::STB
  meshoptimizer::meshoptimizer
  $<BUILD_INTERFACE:glm::glm> $<BUILD_INTERFACE:toonbake_warnings>)
# Vulkan structs are initialised as {VK_STRUCTURE_TYPE_...} with the rest
# zeroed on purpose; -Wextra would flag every one of them.
target_compile_options(toonbake_runtime PRIVATE -Wno-missing-field-initializers)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS toonbake_runtime EXPORT toonbakeTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/toonbake DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT toonbakeTargets NAMESPACE toonbake:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/toonbake)
configure_package_config_file(toonbakeConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/toonbakeConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/toonbake)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/toonbakeConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/toonbakeConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/toonbakeConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/toonbake)
