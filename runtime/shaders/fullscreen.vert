#version 450
// One triangle covering the screen: the screen-space outline pass, one draw.
// Stereo draws it with two instances, instance i writing layer i (layered
// rendering, not multiview): lavapipe (Mesa 22.3) runs only view 0 of a
// multiview pass that follows another multiview pass, so this pass avoids it.
#extension GL_ARB_shader_viewport_layer_array : require
layout(location = 0) flat out int outView;
void main() {
  vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
  gl_Position = vec4(uv * 2.0 - 1.0, 0.0, 1.0);
  gl_Layer = gl_InstanceIndex;
  outView = gl_InstanceIndex;
}
