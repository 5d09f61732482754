// Descriptor bindings shared by the geometry shaders.
#extension GL_EXT_multiview : require
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(set = 0, binding = 0) uniform FrameBlock { FrameData frame; };
layout(set = 0, binding = 1) readonly buffer MaterialBlock { MaterialData materials[]; };
layout(set = 0, binding = 2) readonly buffer InstanceBlock { InstanceData instances[]; };
layout(set = 0, binding = 3) readonly buffer JointBlock { mat4 joints[]; };
layout(push_constant) uniform DrawBlock { DrawConstants draw; };
#ifdef GPU_DRIVEN
// GPU-driven path: no push constants per draw. Every indirect draw's
// firstInstance is its slot; the slot's ids (material, _CEL_NDOTL present,
// first joint, object) are here, the object's matrices in `instances`.
layout(set = 0, binding = 4) readonly buffer DrawIdBlock { uvec4 drawIds[]; };
#endif

