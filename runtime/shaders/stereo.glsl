// Vertex stage only.
// Which eye and which InstanceData entry this vertex belongs to. Multiview:
// gl_ViewIndex and gl_InstanceIndex. INSTANCED_STEREO (compiled as a separate
// shader): the draw has twice the instances, even ones the left eye, odd ones
// the right, each written to its layer; lavapipe clips multiview triangles
// wrongly (README "Runtime"), layered instancing it clips right.
#ifdef INSTANCED_STEREO
#extension GL_ARB_shader_draw_parameters : require
#extension GL_ARB_shader_viewport_layer_array : require
int stereoLocal() { return gl_InstanceIndex - gl_BaseInstanceARB; }
int viewIndex() { return stereoLocal() & 1; }
int instanceIndex() { return gl_BaseInstanceARB + (stereoLocal() >> 1); }
void routeToLayer() { gl_Layer = viewIndex(); }
#else
int viewIndex() { return int(gl_ViewIndex); }
int instanceIndex() { return gl_InstanceIndex; }
void routeToLayer() {}
#endif
