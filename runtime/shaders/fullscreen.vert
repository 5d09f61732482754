#version 450
// One triangle covering the screen: the screen-space outline pass, one draw.
// Stereo draws it with two instances, instance i writing layer i (layered
// rendering, not multiview): the triangle is larger than the screen, and
// lavapipe (Mesa 22.3) puts the clipped pieces of a multiview triangle's
// second view into layer 0.
#extension GL_ARB_shader_viewport_layer_array : require
layout(location = 0) flat out int outView;
void main() {
  vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
  gl_Position = vec4(uv * 2.0 - 1.0, 0.0, 1.0);
  gl_Layer = gl_InstanceIndex;
  outView = gl_InstanceIndex;
}
