#version 450
// GPU-driven culling: one invocation per indirect draw slot. A slot is on
// (instanceCount = the stereo copies) when its object's world box is inside
// some view's frustum and the object's LOD distance falls in the slot's band;
// otherwise its instanceCount is 0 and the indirect draw draws nothing.
// Every slot is written every frame, so no compaction, no order to keep and
// the result does not depend on how invocations are scheduled (the counters
// are sums).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = CULL_GROUP_SIZE) in;

struct DrawIndexedIndirectCommand {
  uint indexCount, instanceCount, firstIndex;
  int vertexOffset;
  uint firstInstance;
};

layout(set = 0, binding = 0) uniform CullFrameBlock { CullFrame cull; };
layout(set = 0, binding = 1) readonly buffer SlotBlock { CullSlot slots[]; };
layout(set = 0, binding = 2) buffer CommandBlock { DrawIndexedIndirectCommand commands[]; };
layout(set = 0, binding = 3) buffer StatsBlock { CullStats stats; };

// Whether the box lies wholly on the outer side of one of view v's planes.
bool outside(uint v, vec3 lo, vec3 hi) {
  for (uint k = 0u; k < 6u; ++k) {
    vec4 p = cull.planes[v * 6u + k];
    vec3 c = vec3(p.x >= 0.0 ? hi.x : lo.x, p.y >= 0.0 ? hi.y : lo.y, p.z >= 0.0 ? hi.z : lo.z);
    if (dot(p.xyz, c) + p.w < 0.0) return true;
  }
  return false;
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= cull.counts.x) return;
  CullSlot s = slots[i];
  uint flags = s.draw.y;
  bool visible = (flags & CULL_SLOT_NEVER_CULLED) != 0u;
  for (uint v = 0u; v < cull.counts.y && !visible; ++v) visible = !outside(v, s.boundsMin.xyz, s.boundsMax.xyz);
  float d = length(cull.centreEye.xyz - s.lodCentre.xyz);
  bool on = visible && d >= s.boundsMin.w && d < s.boundsMax.w;
  commands[i].instanceCount = on ? cull.counts.z : 0u;
  if ((flags & CULL_SLOT_FIRST_OF_OBJECT) != 0u) atomicAdd(stats.counts.x, 1u);
  if (!on) return;
  if ((flags & CULL_SLOT_FIRST_OF_BAND) != 0u) atomicAdd(stats.counts.y, 1u);
  atomicAdd(stats.counts.z, 1u);
  if ((flags & CULL_SLOT_HULL) != 0u) atomicAdd(stats.counts.w, 1u);
  atomicAdd(stats.triangles.x, s.draw.x);
}
