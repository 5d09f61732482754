// loadBakedFile(): the whole runtime loader, in order — container, accessors,
// images/textures/materials, meshes, skins, nodes (instancing, cluster bounds,
// LOD), graph checks, animations, lights, the drawn scene. Refuses anything
// the renderer could misuse: out-of-range indices, mismatched vertex counts,
// index values >= vertex count, non-finite transforms, node cycles or shared
// children, LOD tables that do not match their MSFT_lod ids.
#include <cmath>

#include "baked_accessors.h"
#include "baked_container.h"
#include "baked_materials.h"

namespace toonbake::rt {
namespace {

// glTF attribute names: POSITION, NORMAL, TANGENT, TEXCOORD_n, COLOR_n,
// JOINTS_n, WEIGHTS_n (n decimal, no leading zeros), or application-specific
// names starting with an underscore.
bool validAttributeName(const std::string& name) {
  if (name.empty()) return false;
  if (name[0] == '_') return name.size() > 1;
  if (name == "POSITION" || name == "NORMAL" || name == "TANGENT") return true;
  for (const char* set : {"TEXCOORD_", "COLOR_", "JOINTS_", "WEIGHTS_"}) {
    const std::string prefix(set);
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string n = name.substr(prefix.size());
    return !n.empty() && n.find_first_not_of("0123456789") == std::string::npos && (n == "0" || n[0] != '0');
  }
  return false;
}

void readMeshes(const JsonReader& r, const Json& doc, AccessorReader& acc, BakedScene& scene) {
  const Json& meshes = r.optionalArray(doc, "meshes", "");
  for (size_t mi = 0; mi < meshes.size(); ++mi) {
    const std::string mp = JsonReader::child("/meshes", mi);
    const Json& mj = r.object(meshes[mi], mp);
    Mesh mesh;
    mesh.name = r.string(mj, "name", mp, "");
    const Json* primsValue = r.member(mj, "primitives");
    if (!primsValue) r.fail(mp, "missing required 'primitives'");
    const Json& prims = r.array(*primsValue, mp + "/primitives");
    if (prims.empty()) r.fail(mp + "/primitives", "a mesh needs at least one primitive");
    for (size_t pi = 0; pi < prims.size(); ++pi) {
      const std::string pp = JsonReader::child(mp + "/primitives", pi);
      const Json& pj = r.object(prims[pi], pp);
      Primitive prim;
      const int mode = int(r.integer(pj, "mode", pp, 4, 0, 6));
      if (mode == 5 || mode == 6)
        r.fail(pp + "/mode", "triangle strips and fans are not read by the runtime (bake the file first)");
      prim.triangles = mode == 4;
      prim.material = r.index(pj, "material", pp, scene.materials.size(), "material");
      const std::string ap = pp + "/attributes";
      const Json* attrs = r.member(pj, "attributes");
      if (!attrs) r.fail(pp, "missing required 'attributes'");
      r.object(*attrs, ap);
      auto attr = [&](const char* name) -> int {
        const Json* v = r.member(*attrs, name);
        return v ? r.indexValue(*v, JsonReader::child(ap, name), acc.accessorCount(), "accessor") : -1;
      };
      const int pos = attr("POSITION");
      if (pos < 0) r.fail(ap, "missing POSITION");
      for (auto it = attrs->begin(); it != attrs->end(); ++it) {
        if (!validAttributeName(it.key())) r.fail(ap, "'" + it.key() + "' is not a glTF attribute name");
        const int a = r.indexValue(it.value(), JsonReader::child(ap, it.key()), acc.accessorCount(), "accessor");
        if (acc.elements(a) != acc.elements(pos))
          r.fail(JsonReader::child(ap, it.key()),
                 std::to_string(acc.elements(a)) + " elements, POSITION has " + std::to_string(acc.elements(pos)));
      }
      prim.position = acc.floats(pos, 1u << 3, ap + "/POSITION");
      prim.vertexCount = prim.position.count;
      auto sameCount = [&](const FloatStream& s, const char* name) {
        if (s.present() && s.count != prim.vertexCount)
          r.fail(JsonReader::child(ap, name),
                 std::to_string(s.count) + " elements, POSITION has " + std::to_string(prim.vertexCount));
      };
      if (int a = attr("NORMAL"); a >= 0) prim.normal = acc.floats(a, 1u << 3, ap + "/NORMAL");
      if (int a = attr("TEXCOORD_0"); a >= 0) prim.texcoord0 = acc.floats(a, 1u << 2, ap + "/TEXCOORD_0");
      if (int a = attr("_OUTLINE_NORMAL"); a >= 0) prim.outlineNormal = acc.floats(a, 1u << 3, ap + "/_OUTLINE_NORMAL");
      if (int a = attr("_CEL_NDOTL"); a >= 0) prim.celNdotL = acc.floats(a, 1u << 1, ap + "/_CEL_NDOTL");
      if (int a = attr("JOINTS_0"); a >= 0) prim.joints0 = acc.integersAsFloats(a, 1u << 4, ap + "/JOINTS_0");
      if (int a = attr("WEIGHTS_0"); a >= 0) prim.weights0 = acc.floats(a, 1u << 4, ap + "/WEIGHTS_0");
      if (int a = attr("COLOR_0"); a >= 0) prim.color0 = acc.colors(a, ap + "/COLOR_0");
      if (int a = attr("_TOON_RIM"); a >= 0) prim.toonRim = acc.floats(a, 1u << 4, ap + "/_TOON_RIM");
      sameCount(prim.normal, "NORMAL");
      sameCount(prim.texcoord0, "TEXCOORD_0");
      sameCount(prim.outlineNormal, "_OUTLINE_NORMAL");
      sameCount(prim.celNdotL, "_CEL_NDOTL");
      sameCount(prim.joints0, "JOINTS_0");
      sameCount(prim.weights0, "WEIGHTS_0");
      if (prim.joints0.present() != prim.weights0.present()) r.fail(ap, "JOINTS_0 and WEIGHTS_0 come together");
      const int idx = r.index(pj, "indices", pp, acc.accessorCount(), "accessor");
      if (idx >= 0) {
        prim.indices = acc.indices(idx, pp + "/indices");
        for (size_t i = 0; i < prim.indices.count; ++i)
          if (prim.indices.at(i) >= prim.vertexCount)
            r.fail(JsonReader::child("/accessors", size_t(idx)),
                   "index " + std::to_string(prim.indices.at(i)) + " at element " + std::to_string(i) +
                       " >= vertex count " + std::to_string(prim.vertexCount));
      }
      if (prim.triangles && prim.elementCount() % 3 != 0)
        r.fail(pp, "triangle list with " + std::to_string(prim.elementCount()) + " elements");
      const Json& targets = r.optionalArray(pj, "targets", pp);
      for (size_t ti = 0; ti < targets.size(); ++ti) {
        const std::string tp = JsonReader::child(pp + "/targets", ti);
        const Json& tj = r.object(targets[ti], tp);
        for (auto it = tj.begin(); it != tj.end(); ++it)
          if (!r.member(*attrs, it.key().c_str()))
            r.fail(JsonReader::child(tp, it.key()), "morphs an attribute the primitive does not have");
        MorphTargetStreams t;
        if (const Json* v = r.member(tj, "POSITION"))
          t.position = acc.floats(r.indexValue(*v, tp + "/POSITION", acc.accessorCount(), "accessor"), 1u << 3,
                                  tp + "/POSITION");
        if (const Json* v = r.member(tj, "NORMAL"))
          t.normal =
              acc.floats(r.indexValue(*v, tp + "/NORMAL", acc.accessorCount(), "accessor"), 1u << 3, tp + "/NORMAL");
        if (t.position.present() && t.position.count != prim.vertexCount)
          r.fail(tp + "/POSITION", "count differs from POSITION");
        if (t.normal.present() && t.normal.count != prim.vertexCount)
          r.fail(tp + "/NORMAL", "count differs from POSITION");
        prim.targets.push_back(t);
      }
      Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
      for (uint32_t v = 0; v < prim.vertexCount; ++v)
        for (int c = 0; c < 3; ++c) {
          lo[size_t(c)] = std::fmin(lo[size_t(c)], prim.position.at(v, size_t(c)));
          hi[size_t(c)] = std::fmax(hi[size_t(c)], prim.position.at(v, size_t(c)));
        }
      prim.boundsMin = lo;
      prim.boundsMax = hi;
      mesh.primitives.push_back(std::move(prim));
    }
    for (size_t pi = 1; pi < mesh.primitives.size(); ++pi)
      if (mesh.primitives[pi].targets.size() != mesh.primitives[0].targets.size())
        r.fail(JsonReader::child(mp + "/primitives", pi) + "/targets",
               "primitives of one mesh must have the same number of morph targets");
    if (const Json* w = r.member(mj, "weights")) {
      r.array(*w, mp + "/weights");
      mesh.weights = r.numbers(*w, mp + "/weights", w->size());
      if (mesh.weights.size() != mesh.primitives[0].targets.size())
        r.fail(mp + "/weights", "count does not match the morph targets");
    }
    scene.meshes.push_back(std::move(mesh));
  }
}

void readSkins(const JsonReader& r, const Json& doc, AccessorReader& acc, BakedScene& scene, size_t nodeCount) {
  const Json& skins = r.optionalArray(doc, "skins", "");
  for (size_t si = 0; si < skins.size(); ++si) {
    const std::string p = JsonReader::child("/skins", si);
    const Json& j = r.object(skins[si], p);
    Skin skin;
    const Json* joints = r.member(j, "joints");
    if (!joints) r.fail(p, "missing required 'joints'");
    r.array(*joints, p + "/joints");
    if (joints->empty() || joints->size() > 256) r.fail(p + "/joints", "a skin needs 1..256 joints");
    for (size_t k = 0; k < joints->size(); ++k)
      skin.joints.push_back(r.indexValue((*joints)[k], JsonReader::child(p + "/joints", k), nodeCount, "node"));
    const int ibm = r.index(j, "inverseBindMatrices", p, acc.accessorCount(), "accessor");
    skin.inverseBindMatrices.assign(skin.joints.size(), Mat4f{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1});
    if (ibm >= 0) {
      const FloatStream s = acc.floats(ibm, 1u << 16, p + "/inverseBindMatrices");
      if (s.count < skin.joints.size()) r.fail(p + "/inverseBindMatrices", "fewer matrices than joints");
      for (size_t k = 0; k < skin.joints.size(); ++k)
        for (size_t e = 0; e < 16; ++e) skin.inverseBindMatrices[k][e] = s.at(k, e);
    }
    scene.skins.push_back(std::move(skin));
  }
}

void readNode(const JsonReader& r, const Json& j, const std::string& p, AccessorReader& acc, BakedScene& scene,
              size_t nodeCount, size_t lightCount, Node& n) {
  n.name = r.string(j, "name", p, "");
  n.mesh = r.index(j, "mesh", p, scene.meshes.size(), "mesh");
  n.skin = r.index(j, "skin", p, scene.skins.size(), "skin");
  const Json& children = r.optionalArray(j, "children", p);
  for (size_t k = 0; k < children.size(); ++k)
    n.children.push_back(r.indexValue(children[k], JsonReader::child(p + "/children", k), nodeCount, "node"));
  if (const Json* m = r.member(j, "matrix")) {
    if (r.member(j, "translation") || r.member(j, "rotation") || r.member(j, "scale"))
      r.fail(p, "a node has either 'matrix' or translation/rotation/scale, not both");
    const auto v = r.numbers<double>(*m, p + "/matrix", 16);
    n.hasMatrix = true;
    std::copy(v.begin(), v.end(), n.matrix.begin());
  }
  r.fixed(j, "translation", p, n.translation);
  r.fixed(j, "rotation", p, n.rotation);
  r.fixed(j, "scale", p, n.scale);
  if (const Json* w = r.member(j, "weights")) {
    r.array(*w, p + "/weights");
    n.weights = r.numbers(*w, p + "/weights", w->size());
    const size_t targets = n.mesh >= 0 ? scene.meshes[size_t(n.mesh)].primitives[0].targets.size() : 0;
    if (n.weights.size() != targets) r.fail(p + "/weights", "count does not match the mesh's morph targets");
  }
  if (n.skin >= 0 && n.mesh < 0) r.fail(p + "/skin", "a skin needs a mesh on the same node");
  const Json* ext = r.member(j, "extensions");
  if (!ext) return;
  const std::string ep = p + "/extensions";
  r.object(*ext, ep);
  if (const Json* inst = r.member(*ext, "EXT_mesh_gpu_instancing")) {
    const std::string ip = ep + "/EXT_mesh_gpu_instancing";
    const Json* attrs = r.member(r.object(*inst, ip), "attributes");
    if (!attrs) r.fail(ip, "missing required 'attributes'");
    r.object(*attrs, ip + "/attributes");
    FloatStream t, q, s;
    auto get = [&](const char* name, unsigned mask, FloatStream& out) {
      if (const Json* v = r.member(*attrs, name))
        out = acc.floats(r.indexValue(*v, ip + "/attributes/" + name, acc.accessorCount(), "accessor"), mask,
                         ip + "/attributes/" + name);
    };
    get("TRANSLATION", 1u << 3, t);
    get("ROTATION", 1u << 4, q);
    get("SCALE", 1u << 3, s);
    uint32_t count = 0;
    for (const FloatStream* f : {&t, &q, &s})
      if (f->present()) {
        if (count && f->count != count) r.fail(ip + "/attributes", "TRANSLATION, ROTATION and SCALE counts differ");
        count = f->count;
      }
    if (count == 0) r.fail(ip + "/attributes", "needs TRANSLATION, ROTATION or SCALE");
    for (uint32_t i = 0; i < count; ++i) {
      std::array<double, 3> tt{0, 0, 0};
      std::array<float, 3> ss{1, 1, 1};
      std::array<float, 4> qq{0, 0, 0, 1};
      for (size_t c = 0; c < 3; ++c) {
        if (t.present()) tt[c] = t.at(i, c);
        if (s.present()) ss[c] = s.at(i, c);
      }
      if (q.present())
        for (size_t c = 0; c < 4; ++c) qq[c] = q.at(i, c);
      n.instances.push_back(toFloat(trsMatrix(tt, qq, ss)));
    }
  }
  if (const Json* cl = r.member(*ext, "TOONBAKE_cluster")) {
    const std::string cp = ep + "/TOONBAKE_cluster";
    const Json* b = r.member(r.object(*cl, cp), "bounds");
    if (!b) r.fail(cp, "missing required 'bounds'");
    r.object(*b, cp + "/bounds");
    if (!r.member(*b, "min") || !r.member(*b, "max")) r.fail(cp + "/bounds", "needs min and max");
    const auto lo = r.numbers((*b)["min"], cp + "/bounds/min", 3);
    const auto hi = r.numbers((*b)["max"], cp + "/bounds/max", 3);
    for (size_t c = 0; c < 3; ++c)
      if (lo[c] > hi[c]) r.fail(cp + "/bounds", "min exceeds max");
    n.clusterBounds = std::array<Vec3, 2>{Vec3{lo[0], lo[1], lo[2]}, Vec3{hi[0], hi[1], hi[2]}};
  }
  if (const Json* lp = r.member(*ext, "KHR_lights_punctual")) {
    n.light =
        r.index(r.object(*lp, ep + "/KHR_lights_punctual"), "light", ep + "/KHR_lights_punctual", lightCount, "light");
  }
  const Json* msft = r.member(*ext, "MSFT_lod");
  const Json* tlod = r.member(*ext, "TOONBAKE_lod");
  if (msft) {
    const std::string mp = ep + "/MSFT_lod";
    const Json& ids = r.optionalArray(r.object(*msft, mp), "ids", mp);
    Lod lod;
    lod.levels.push_back(LodLevel{});
    for (size_t k = 0; k < ids.size(); ++k) {
      LodLevel level;
      level.node = r.indexValue(ids[k], JsonReader::child(mp + "/ids", k), nodeCount, "node");
      lod.levels.push_back(level);
    }
    if (tlod) {
      const std::string tp = ep + "/TOONBAKE_lod";
      r.object(*tlod, tp);
      if (const Json* c = r.member(*tlod, "center")) {
        const auto v = r.numbers(*c, tp + "/center", 3);
        lod.center = {v[0], v[1], v[2]};
      }
      lod.radius = r.number(*tlod, "radius", tp, 0);
      const Json& levels = r.optionalArray(*tlod, "levels", tp);
      if (levels.size() != lod.levels.size())
        r.fail(tp + "/levels", std::to_string(levels.size()) + " levels, MSFT_lod lists " +
                                   std::to_string(lod.levels.size()) + " (itself + ids)");
      float previous = -1;
      for (size_t k = 0; k < levels.size(); ++k) {
        const std::string lp2 = JsonReader::child(tp + "/levels", k);
        const Json& lj = r.object(levels[k], lp2);
        LodLevel& level = lod.levels[k];
        level.switchDistance = r.number(lj, "switchDistance", lp2, 0);
        if (k == 0 && level.switchDistance != 0) r.fail(lp2 + "/switchDistance", "levels[0] must switch at 0");
        if (level.switchDistance < previous) r.fail(lp2 + "/switchDistance", "switch distances must not decrease");
        previous = level.switchDistance;
        if (const Json* vc = r.member(lj, "vertexCelDistance"); vc && !vc->is_null())
          level.vertexCelDistance = r.numberValue(*vc, lp2 + "/vertexCelDistance");
        level.shading = r.string(lj, "shading", lp2, "fragment");
        if (level.shading != "fragment" && level.shading != "vertex")
          r.fail(lp2 + "/shading", "expected \"fragment\" or \"vertex\", got \"" + level.shading + "\"");
      }
    } else {
      // MSFT_lod alone: screen coverage is not distance; switch by distance ×
      // the level number in radii is not defined, so only LOD0 is drawn.
      lod.levels.resize(1);
    }
    n.lod = std::move(lod);
  }
}

// Every node has at most one parent, no cycles.
void linkGraph(const JsonReader& r, BakedScene& scene) {
  for (size_t i = 0; i < scene.nodes.size(); ++i)
    for (int c : scene.nodes[i].children) {
      if (scene.nodes[size_t(c)].parent >= 0 || size_t(c) == i)
        r.fail(JsonReader::child("/nodes", i) + "/children",
               "node " + std::to_string(c) + " has more than one parent or is its own child");
      scene.nodes[size_t(c)].parent = int(i);
    }
  for (size_t i = 0; i < scene.nodes.size(); ++i) {
    size_t steps = 0;
    for (int p = scene.nodes[i].parent; p >= 0; p = scene.nodes[size_t(p)].parent)
      if (++steps > scene.nodes.size())
        r.fail(JsonReader::child("/nodes", i), "node is part of a cycle in the node graph");
  }
  for (size_t i = 0; i < scene.nodes.size(); ++i) {
    if (!scene.nodes[i].lod) continue;
    for (size_t k = 1; k < scene.nodes[i].lod->levels.size(); ++k) {
      Node& level = scene.nodes[size_t(scene.nodes[i].lod->levels[k].node)];
      if (level.parent >= 0 || !level.children.empty())
        r.fail(JsonReader::child("/nodes", i) + "/extensions/MSFT_lod/ids",
               "a level node must have no parent and no children");
      if (level.mesh < 0)
        r.fail(JsonReader::child("/nodes", i) + "/extensions/MSFT_lod/ids", "a level node must have a mesh");
      level.lodLevelOnly = true;
    }
  }
}

void readAnimations(const JsonReader& r, const Json& doc, AccessorReader& acc, BakedScene& scene) {
  const Json& animations = r.optionalArray(doc, "animations", "");
  for (size_t ai = 0; ai < animations.size(); ++ai) {
    const std::string p = JsonReader::child("/animations", ai);
    const Json& j = r.object(animations[ai], p);
    Animation a;
    a.name = r.string(j, "name", p, "");
    const Json& samplers = r.optionalArray(j, "samplers", p);
    const Json& channels = r.optionalArray(j, "channels", p);
    for (size_t ci = 0; ci < channels.size(); ++ci) {
      const std::string cp = JsonReader::child(p + "/channels", ci);
      const Json& cj = r.object(channels[ci], cp);
      const Json* target = r.member(cj, "target");
      if (!target) r.fail(cp, "missing required 'target'");
      r.object(*target, cp + "/target");
      AnimationChannel ch;
      ch.node = r.index(*target, "node", cp + "/target", scene.nodes.size(), "node");
      const std::string path = r.string(*target, "path", cp + "/target", "");
      unsigned mask = 0;
      if (path == "translation") {
        ch.path = AnimationChannel::Path::Translation;
        mask = 1u << 3;
      } else if (path == "rotation") {
        ch.path = AnimationChannel::Path::Rotation;
        mask = 1u << 4;
      } else if (path == "scale") {
        ch.path = AnimationChannel::Path::Scale;
        mask = 1u << 3;
      } else if (path == "weights") {
        ch.path = AnimationChannel::Path::Weights;
        mask = 1u << 1;
      } else if (path == "pointer") continue;  // KHR_animation_pointer: not animated by the runtime
      else r.fail(cp + "/target/path", "unknown animation path \"" + path + "\"");
      if (ch.node < 0) continue;
      if (scene.nodes[size_t(ch.node)].hasMatrix && ch.path != AnimationChannel::Path::Weights)
        r.fail(cp + "/target/node", "animates the TRS of a node given as a matrix");
      const int si = r.index(cj, "sampler", cp, samplers.size(), "sampler");
      if (si < 0) r.fail(cp, "missing required 'sampler'");
      const std::string sp = JsonReader::child(p + "/samplers", size_t(si));
      const Json& sj = r.object(samplers[size_t(si)], sp);
      const std::string interp = r.string(sj, "interpolation", sp, "LINEAR");
      if (interp == "LINEAR") ch.interpolation = AnimationChannel::Interpolation::Linear;
      else if (interp == "STEP") ch.interpolation = AnimationChannel::Interpolation::Step;
      else if (interp == "CUBICSPLINE") ch.interpolation = AnimationChannel::Interpolation::CubicSpline;
      else r.fail(sp + "/interpolation", "unknown interpolation \"" + interp + "\"");
      const int in = r.index(sj, "input", sp, acc.accessorCount(), "accessor");
      const int out = r.index(sj, "output", sp, acc.accessorCount(), "accessor");
      if (in < 0 || out < 0) r.fail(sp, "needs input and output");
      const FloatStream times = acc.floats(in, 1u << 1, sp + "/input");
      const FloatStream values = acc.floats(out, mask, sp + "/output");
      for (uint32_t k = 0; k < times.count; ++k) {
        ch.times.push_back(times.at(k, 0));
        if (k && ch.times[k] < ch.times[k - 1]) r.fail(sp + "/input", "key times must not decrease");
      }
      ch.components = values.components;
      ch.values.resize(size_t(values.count) * values.components);
      for (size_t k = 0; k < ch.values.size(); ++k)
        ch.values[k] = values.at(k / values.components, k % values.components);
      const size_t perKey = ch.interpolation == AnimationChannel::Interpolation::CubicSpline ? 3 : 1;
      if (ch.path == AnimationChannel::Path::Weights) {
        const int mesh = scene.nodes[size_t(ch.node)].mesh;
        const size_t targets = mesh >= 0 ? scene.meshes[size_t(mesh)].primitives[0].targets.size() : 0;
        if (targets == 0) r.fail(cp, "animates weights of a node without morph targets");
        ch.components = uint32_t(targets);
        if (values.count != times.count * perKey * targets)
          r.fail(sp + "/output", "count does not match input × targets");
      } else if (values.count != times.count * perKey) {
        r.fail(sp + "/output", "count does not match input");
      }
      a.channels.push_back(std::move(ch));
    }
    scene.animations.push_back(std::move(a));
  }
}

void readLights(const JsonReader& r, const Json& doc, BakedScene& scene) {
  const Json* ext = r.member(doc, "extensions");
  const Json* lp = ext ? r.member(*ext, "KHR_lights_punctual") : nullptr;
  if (!lp) return;
  const std::string p = "/extensions/KHR_lights_punctual";
  const Json& lights = r.optionalArray(r.object(*lp, p), "lights", p);
  for (size_t i = 0; i < lights.size(); ++i) {
    const std::string lp2 = JsonReader::child(p + "/lights", i);
    const Json& j = r.object(lights[i], lp2);
    if (r.string(j, "type", lp2, "") != "directional") {
      scene.lights.emplace_back();
      continue;
    }
    DirectionalLight l;
    r.fixed(j, "color", lp2, l.color);
    l.intensity = r.number(j, "intensity", lp2, 1);
    scene.lights.emplace_back(l);
  }
}

void readGpuDrawTable(const JsonReader& r, const Json& doc, BakedScene& scene) {
  const Json* ext = r.member(doc, "extensions");
  const Json* t = ext ? r.member(*ext, "TOONBAKE_gpu_driven") : nullptr;
  if (!t) return;
  const std::string p = "/extensions/TOONBAKE_gpu_driven";
  const Json& table = r.object(*t, p);
  GpuDrawTable g;
  g.objects = uint32_t(r.integer(table, "objects", p, 0, 0, 1ll << 31));
  g.textures = uint32_t(r.integer(table, "textures", p, 0, 0, 1ll << 31));
  g.materialGroups = uint32_t(r.optionalArray(table, "materialGroups", p).size());
  scene.gpuDrawTable = g;
}

// The extensions the runtime implements (or may ignore without drawing
// something wrong); a file that requires any other one is refused.
bool runtimeHandles(const std::string& name) {
  static const char* const known[] = {"KHR_lights_punctual",     "EXT_mesh_gpu_instancing",
                                      "KHR_mesh_quantization",   "KHR_materials_emissive_strength",
                                      "EXT_meshopt_compression", "KHR_texture_transform",
                                      "KHR_materials_unlit",     "MSFT_lod",
                                      "TOONBAKE_materials_toon", "TOONBAKE_lod",
                                      "TOONBAKE_cluster",        "VRMC_materials_mtoon",
                                      "TOONBAKE_gpu_driven"};
  for (const char* k : known)
    if (name == k) return true;
  return false;
}

void checkAsset(const JsonReader& r, const Json& doc) {
  const Json* asset = r.member(doc, "asset");
  if (!asset) r.fail("", "missing required property 'asset'");
  r.object(*asset, "/asset");
  const std::string version = r.string(*asset, "version", "/asset", "");
  if (version.empty()) r.fail("/asset", "missing required property 'version'");
  if (version.rfind("2.", 0) != 0 || version.size() < 3 ||
      version.find_first_not_of("0123456789", 2) != std::string::npos)
    r.fail("/asset/version", "'" + version + "' is not a glTF 2.x version");
  if (const Json* mv = r.member(*asset, "minVersion")) {
    if (!mv->is_string() || mv->get<std::string>() != "2.0")
      r.fail("/asset/minVersion", "the runtime reads glTF 2.0 only");
  }
  const Json& required = r.optionalArray(doc, "extensionsRequired", "");
  for (size_t i = 0; i < required.size(); ++i) {
    const std::string p = JsonReader::child("/extensionsRequired", i);
    if (!required[i].is_string()) r.fail(p, "expected a string");
    if (!runtimeHandles(required[i].get<std::string>()))
      r.fail(p, "required extension " + required[i].get<std::string>() + " is not supported by the runtime");
  }
}

}  // namespace

BakedScene loadBakedFile(const std::filesystem::path& file, const LoadOptions& options) {
  JsonReader r{file.filename().string()};
  Container c = readContainer(file, r);
  BakedScene scene;
  scene.file = file;
  scene.buffers = std::move(c.buffers);
  const Json& doc = c.document;
  checkAsset(r, doc);
  AccessorReader acc(r, doc, scene);
  readSamplersTexturesImages(r, doc, scene, options);
  readMaterials(r, doc, scene);
  readMeshes(r, doc, acc, scene);
  readLights(r, doc, scene);
  readGpuDrawTable(r, doc, scene);
  const Json& nodes = r.optionalArray(doc, "nodes", "");
  readSkins(r, doc, acc, scene, nodes.size());
  scene.nodes.resize(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    const std::string p = JsonReader::child("/nodes", i);
    readNode(r, r.object(nodes[i], p), p, acc, scene, nodes.size(), scene.lights.size(), scene.nodes[i]);
  }
  linkGraph(r, scene);
  readAnimations(r, doc, acc, scene);
  const Json& scenes = r.optionalArray(doc, "scenes", "");
  int drawn = r.index(doc, "scene", "", scenes.size(), "scene");
  if (drawn < 0 && !scenes.empty()) drawn = 0;
  if (drawn >= 0) {
    const std::string sp = JsonReader::child("/scenes", size_t(drawn));
    const Json& roots = r.optionalArray(r.object(scenes[size_t(drawn)], sp), "nodes", sp);
    for (size_t k = 0; k < roots.size(); ++k) {
      const int n = r.indexValue(roots[k], JsonReader::child(sp + "/nodes", k), scene.nodes.size(), "node");
      if (scene.nodes[size_t(n)].parent >= 0)
        r.fail(JsonReader::child(sp + "/nodes", k), "a scene root must not have a parent");
      scene.roots.push_back(n);
    }
  }
  return scene;
}

}  // namespace toonbake::rt
