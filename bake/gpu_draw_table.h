// The `draw-table` pass: what a GPU-driven renderer needs to know about a
// bake for it (BatchingOptions::Target::GpuDriven), as the root extension
// TOONBAKE_gpu_driven (docs/extensions/README.md, schema beside it).
//
// A bake for the GPU-driven runtime keeps the scene as the artist built it:
// no material families, atlases, instancing or cluster merge, so no mesh is
// copied and every other reader loads the file exactly as the unbatched
// original. The draw-call drop happens at draw time instead (runtime
// `--path gpu-driven`: one indirect draw per pipeline). The table says what
// that renderer will bind: the objects it culls, the material groups that
// share a pipeline (alpha mode, double-sidedness, textured or not) with the
// primitives and triangles each group draws, and how many distinct textures
// one texture array must hold.
//
// Runs after `quantize`: a root extension must not count as one of the
// source's verbatim root extensions (VRM), which keep positions float.
#pragma once

#include "scene/scene.h"

namespace toonbake {

inline constexpr const char* kGpuDrivenExtension = "TOONBAKE_gpu_driven";

// Writes scene.extensions[TOONBAKE_gpu_driven] (replacing an earlier one) and
// lists it in extensionsUsed; returns the pass report (the same table).
Json recordGpuDrawTable(Scene& scene);

}  // namespace toonbake
