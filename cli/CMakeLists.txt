add_executable(toonbake main.cpp bake_flags.cpp batch_command.cpp one_bake_heap.cpp render_command.cpp)
toonbake_layer(toonbake cli)
target_link_libraries(toonbake PRIVATE toonbake_bake toonbake_fixtures toonbake_runtime CLI11::CLI11 fmt::fmt toonbake_warnings)
# Textures are decoded by a plugin loaded at run time (material/image_codec.h).
add_dependencies(toonbake toonbake_imagecodec)
install(TARGETS toonbake RUNTIME DESTINATION bin)
