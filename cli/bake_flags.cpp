#include "cli/bake_flags.h"

#include "material/toon_materials.h"

namespace toonbake {

void addBakeFlags(CLI::App* cmd, BakeFlags& f) {
  BakeOptions& o = f.options;
  cmd->add_option("--threads", o.threads, "threads for every pass (0: all cores; the output is the same for any count)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_flag("--draco", o.write.draco, "compress triangle geometry with KHR_draco_mesh_compression");
  cmd->add_flag("--compress", o.write.meshoptCompression,
                "compress vertex and index data with EXT_meshopt_compression (lossless over the quantized streams)");
  cmd->add_option("--config", f.toonConfig,
                  "toon material config (JSON): defaults and per-material overrides by name glob");
  cmd->add_option("--max-texture-size", o.toon.maxTextureSize,
                  "downscale textures to fit inside N x N (sRGB-correct for colour textures; 0 = keep)")
      ->check(CLI::Range(1, 65536));
  cmd->add_flag("--allow-missing-textures", o.toon.allowMissingTextures,
                "a missing or corrupt image becomes a 1x1 placeholder and a warning instead of an error");
  cmd->add_flag("--no-toon-materials", f.noToonMaterials,
                "skip the toon material pass (materials and textures stay as they are)");
  cmd->add_option_function<std::string>(
         "--outline-normals",
         [&o](const std::string& v) {
           if (!parseOutlineNormalMode(v, o.outlineNormals))
             throw CLI::ValidationError("--outline-normals", "expected auto, object, tangent or none, got '" + v + "'");
         },
         "smoothed normals for hull outlines: auto (meshes whose material has a hull outline; default), object "
         "(_OUTLINE_NORMAL on every triangle mesh), tangent (octahedral TEXCOORD in tangent space; needs TANGENT), "
         "none")
      ->check(CLI::IsMember({"auto", "object", "tangent", "none"}));
  cmd->add_option("--weld-tolerance", o.outlineNormals.weldTolerance,
                  "outline normals: weld vertices closer than this fraction of the mesh's largest extent")
      ->check(CLI::Range(0.0, 0.01))
      ->capture_default_str();
  cmd->add_flag("--no-batching", f.noBatching, "skip the batching pass (material families, instancing, cluster merge)");
  cmd->add_option_function<std::string>(
         "--target",
         [&o](const std::string& v) {
           o.batching.target =
               v == "gpu-driven" ? BatchingOptions::Target::GpuDriven : BatchingOptions::Target::Merged;
         },
         "who draws the file: merged (static batching in the file: families, atlases, instancing, cluster merge; "
         "default) or gpu-driven (meshes and materials kept, TOONBAKE_gpu_driven recorded, for the runtime's "
         "--path gpu-driven)")
      ->check(CLI::IsMember({"merged", "gpu-driven"}));
  cmd->add_flag("--no-material-families", f.noMaterialFamilies,
                "batching: keep materials that differ only in colour factors apart (no COLOR_0 tint)");
  cmd->add_flag("--no-atlases", f.noAtlases,
                "batching: do not pack base-colour textures of otherwise equal materials into atlases");
  cmd->add_flag("--no-instancing", f.noInstancing, "batching: do not create EXT_mesh_gpu_instancing nodes");
  cmd->add_flag("--no-merge", f.noMerge, "batching: do not merge static primitives per spatial cluster");
  cmd->add_option("--merge-copy-budget", o.batching.mergeCopyBudgetBytes,
                  "batching: bytes the cluster merge may add by copying meshes several nodes draw (default: no limit)")
      ->check(CLI::Range(0.0, 1e15));
  cmd->add_option("--frame-cost-budget", o.batching.frameCostBudget,
                  "batching: merge (cheapest first) until the expected triangles drawn per frame grew by this fraction")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  cmd->add_flag("--no-lod", f.noLod, "skip the cel-lod pass (no LOD chains)");
  cmd->add_flag("--no-quantize", f.noQuantize,
                "keep every vertex stream FLOAT (no KHR_mesh_quantization integer streams)");
  cmd->add_option_function<std::string>(
      "--view-range",
      [&o](const std::string& v) {
        if (!parseViewRange(v, o.celLod.viewNear, o.celLod.viewFar))
          throw CLI::ValidationError("--view-range",
                                     "expected NEAR,FAR in metres with 0 <= NEAR < FAR, got '" + v + "'");
      },
      "cel LOD: the distances the player sees the scene from, metres (default: near 0.3, far from the scene bounds "
      "and a standing eye at 1.6 m)");
  cmd->add_option("--lod-px", o.celLod.pxThreshold, "cel LOD: screen-space error allowed at a switch distance, pixels")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  cmd->add_flag("--cel-ndotl", o.celLod.celNdotl,
                "cel LOD: bake the static key light's N·L as _CEL_NDOTL on vertex-cel levels (single rigid user only)");
  cmd->add_option("--lod-levels", o.celLod.maxLevels, "cel LOD: at most this many coarser levels per mesh")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
}

BakeOptions resolveBakeFlags(const BakeFlags& f) {
  BakeOptions o = f.options;
  if (!f.toonConfig.empty()) {
    const ToonOptions parsed = parseToonConfig(f.toonConfig);
    o.toon.defaults = parsed.defaults;
    o.toon.rules = parsed.rules;
  }
  o.toon.enabled = !f.noToonMaterials;
  o.batching.enabled = !f.noBatching;
  o.batching.materialFamilies = !f.noMaterialFamilies;
  o.batching.instancing = !f.noInstancing;
  o.batching.atlases = !f.noAtlases;
  o.batching.merge = !f.noMerge;
  o.celLod.enabled = !f.noLod;
  o.quantize.enabled = !f.noQuantize;
  return o;
}

}  // namespace toonbake
