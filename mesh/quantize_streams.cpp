// See quantize_streams.h.
#include "mesh/quantize_streams.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

#include <fmt/format.h>

#include "scene/equal_streams.h"
#include "scene/image_type.h"
#include "scene/math.h"
#include "scene/parallel_for.h"
#include "scene/scene_ops.h"

namespace toonbake {

namespace {

using glm::dvec3;

// What the pass measured for one kind of stream.
struct KindFigures {
  std::string encoding;
  size_t streams = 0, keptFloat = 0;
  double maxError = 0;
  size_t bytesBefore = 0, bytesAfter = 0;
  std::map<std::string, size_t> floatReasons;

  void keptAsFloat(const std::string& reason, size_t bytes) {
    ++keptFloat;
    ++floatReasons[reason];
    bytesBefore += bytes;
    bytesAfter += bytes;
  }
  void encoded(size_t before, size_t after, double error) {
    ++streams;
    bytesBefore += before;
    bytesAfter += after;
    maxError = std::max(maxError, error);
  }
};

size_t encodedBytes(size_t count, int components, size_t componentBytes) {
  const size_t element = size_t(components) * componentBytes;
  return count * ((element + 3) & ~size_t(3));
}

// Snaps every value to q / max (q = round(v * max)); returns the largest change.
double snapNormalized(std::vector<float>& data, double max, double lo) {
  double err = 0;
  for (float& v : data) {
    const double q = std::clamp(std::round(double(v) * max), lo, max);
    const float snapped = float(q / max);
    err = std::max(err, std::abs(double(snapped) - double(v)));
    v = snapped;
  }
  return err;
}

// Largest angle (degrees) between the xyz of each element and its snapped
// value at `max` steps per unit; zero vectors count as exact. (acos is
// decreasing: the largest angle is that of the smallest cosine, one acos.)
double directionErrorDegrees(const Attribute& a, double max) {
  double smallestCosine = 1;
  const size_t c = size_t(a.components);
  for (size_t i = 0; i < a.count(); ++i) {
    const float* p = &a.data[i * c];
    const dvec3 v(p[0], p[1], p[2]);
    auto stored = [max](float x) { return std::clamp(std::round(double(x) * max), -max, max) / max; };
    const dvec3 q(stored(p[0]), stored(p[1]), stored(p[2]));
    const double lv = glm::length(v), lq = glm::length(q);
    if (!(lv > 0)) continue;
    if (!(lq > 0)) return 180;
    smallestCosine = std::min(smallestCosine, std::clamp(glm::dot(v, q) / (lv * lq), -1.0, 1.0));
  }
  return std::acos(smallestCosine) * 180 / M_PI;
}

// glTF's zeros: the writer stores an all-zero FLOAT stream as no bytes at all.
bool allZero(const std::vector<float>& data) {
  return std::all_of(data.begin(), data.end(), [](float v) { return v == 0.0f; });
}

bool allFinite(const std::vector<float>& data) {
  return std::all_of(data.begin(), data.end(), [](float v) { return std::isfinite(v); });
}

bool allWithin(const std::vector<float>& data, float lo, float hi) {
  return std::all_of(data.begin(), data.end(), [&](float v) { return v >= lo && v <= hi; });
}

double linearToSrgb(double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055; }

// Whether bytes keep every colour channel within one sRGB step (1/255) of
// its value once displayed (alpha, the fourth component, is linear anyway).
bool bytesKeepSrgb(const Attribute& a) {
  const size_t c = size_t(a.components);
  for (size_t i = 0; i < a.data.size(); ++i) {
    if (i % c == 3) continue;
    const double v = a.data[i], q = std::round(v * 255) / 255;
    if (std::abs(linearToSrgb(q) - linearToSrgb(v)) > 1.0 / 255) return false;
  }
  return true;
}

// Weights as bytes that still sum to the rounded total (largest remainders
// get the spare steps), so skinning keeps its partition of unity; no weight
// above zero becomes zero.
double snapWeights(Attribute& a) {
  const size_t c = size_t(a.components);
  double err = 0;
  for (size_t i = 0; i < a.count(); ++i) {
    float* w = &a.data[i * c];
    double sum = 0;
    for (size_t k = 0; k < c; ++k) sum += double(w[k]);
    const int total = int(std::round(sum * 255));
    int q[4] = {0, 0, 0, 0}, used = 0;
    double remainder[4] = {0, 0, 0, 0};
    for (size_t k = 0; k < c; ++k) {
      const double scaled = double(w[k]) * 255;
      q[k] = int(std::floor(scaled));
      remainder[k] = scaled - q[k];
      used += q[k];
    }
    std::array<size_t, 4> order = {0, 1, 2, 3};
    std::stable_sort(order.begin(), order.begin() + ptrdiff_t(c),
                     [&](size_t x, size_t y) { return remainder[x] > remainder[y]; });
    for (size_t k = 0; k < c && used < total; ++k, ++used) ++q[order[k]];
    // A joint that had weight keeps at least one step (a zero weight on a
    // named joint is what validators warn about); the largest pays for it.
    for (size_t k = 0; k < c; ++k)
      if (w[k] > 0 && q[k] == 0) {
        size_t largest = 0;
        for (size_t j = 1; j < c; ++j)
          if (q[j] > q[largest]) largest = j;
        if (q[largest] > 1) --q[largest], q[k] = 1;
      }
    for (size_t k = 0; k < c; ++k) {
      const float snapped = float(std::clamp(q[k], 0, 255) / 255.0);
      err = std::max(err, std::abs(double(snapped) - double(w[k])));
      w[k] = snapped;
    }
  }
  return err;
}

// Rotation of v by the unit quaternion (x, y, z, w).
dvec3 rotate(const std::array<double, 4>& q, const dvec3& v) {
  const dvec3 u(q[0], q[1], q[2]);
  const dvec3 t = 2.0 * glm::cross(u, v);
  return v + q[3] * t + glm::cross(u, t);
}

// One mesh grid's dequantization: p = offset + scale * v.
struct Dequantization {
  dvec3 offset{0};
  double scale = 1;
};

Mat4 dequantizationMatrix(const Dequantization& d, bool inverse) {
  Mat4 m = kIdentity;
  const double s = inverse ? 1 / d.scale : d.scale;
  m[0] = m[5] = m[10] = s;
  for (int k = 0; k < 3; ++k) m[12 + k] = inverse ? -d.offset[k] / d.scale : d.offset[k];
  return m;
}

// local := local * D (the node now maps grid values to what it drew before).
void foldIntoNode(Node& n, const Dequantization& d) {
  if (n.hasMatrix) {
    n.matrix = multiply(n.matrix, dequantizationMatrix(d, false));
    return;
  }
  const dvec3 so(n.scale[0] * d.offset.x, n.scale[1] * d.offset.y, n.scale[2] * d.offset.z);
  const dvec3 moved = rotate(n.rotation, so);
  for (int k = 0; k < 3; ++k) n.translation[size_t(k)] += moved[k], n.scale[size_t(k)] *= d.scale;
}

// local := D^-1 * local (a child keeps its world transform under a folded parent).
void compensateChild(Node& n, const Dequantization& d) {
  if (n.hasMatrix) {
    n.matrix = multiply(dequantizationMatrix(d, true), n.matrix);
    return;
  }
  for (int k = 0; k < 3; ++k) {
    n.translation[size_t(k)] = (n.translation[size_t(k)] - d.offset[k]) / d.scale;
    n.scale[size_t(k)] /= d.scale;
  }
}

// instance := instance * D for every instance (applied before the node's own transform).
void foldIntoInstances(Node& n, const Dequantization& d) {
  Attribute* t = nullptr;
  Attribute* r = nullptr;
  Attribute* s = nullptr;
  size_t count = 0;
  for (Attribute& a : n.instanceAttributes) {
    if (a.semantic == "TRANSLATION") t = &a;
    if (a.semantic == "ROTATION") r = &a;
    if (a.semantic == "SCALE") s = &a;
  }
  if (!n.instanceAttributes.empty()) count = n.instanceAttributes.front().count();  // the loader checks they agree
  if (!t) {
    n.instanceAttributes.push_back({"TRANSLATION", 3, std::vector<float>(count * 3, 0.0f)});
    t = &n.instanceAttributes.back();
  }
  if (!s) {
    n.instanceAttributes.push_back({"SCALE", 3, std::vector<float>(count * 3, 1.0f)});
    s = &n.instanceAttributes.back();
  }
  for (Attribute& a : n.instanceAttributes)  // pointers may have moved with push_back
    if (a.semantic == "TRANSLATION") t = &a;
    else if (a.semantic == "ROTATION") r = &a;
    else if (a.semantic == "SCALE") s = &a;
  for (size_t i = 0; i < count; ++i) {
    std::array<double, 4> q = {0, 0, 0, 1};
    if (r)
      for (size_t k = 0; k < 4; ++k) q[k] = r->data[4 * i + k];
    const dvec3 so(s->data[3 * i] * d.offset.x, s->data[3 * i + 1] * d.offset.y, s->data[3 * i + 2] * d.offset.z);
    const dvec3 moved = rotate(q, so);
    for (size_t k = 0; k < 3; ++k) {
      t->data[3 * i + k] = float(double(t->data[3 * i + k]) + moved[int(k)]);
      s->data[3 * i + k] = float(double(s->data[3 * i + k]) * d.scale);
    }
  }
}

// Node-local extension data the fold moves: TOONBAKE_cluster bounds, TOONBAKE_lod sphere.
void moveNodeLocalExtensions(Node& n, const Dequantization& d) {
  if (!n.extensions.is_object()) return;
  auto inGrid = [&](Json& point) {
    for (size_t k = 0; k < 3 && k < point.size(); ++k) point[k] = (point[k].get<double>() - d.offset[int(k)]) / d.scale;
  };
  if (n.extensions.contains("TOONBAKE_cluster")) {
    Json& bounds = n.extensions["TOONBAKE_cluster"]["bounds"];
    inGrid(bounds["min"]);
    inGrid(bounds["max"]);
  }
  if (n.extensions.contains("TOONBAKE_lod")) {
    Json& lod = n.extensions["TOONBAKE_lod"];
    inGrid(lod["center"]);
    lod["radius"] = lod["radius"].get<double>() / d.scale;
  }
}

int findRoot(std::vector<int>& parent, int x) {
  while (parent[size_t(x)] != x) x = parent[size_t(x)] = parent[size_t(parent[size_t(x)])];
  return x;
}

// Why positions of this node's mesh cannot be quantized; empty when they can.
std::string nodeRefusal(const Node& n, const std::set<int>& animated, const std::set<int>& joints, int index) {
  if (n.skin >= 0) return "skinned (the node transform does not apply to skinned vertices)";
  if (!n.instanceAttributes.empty()) return "";
  if (n.camera >= 0 || n.light >= 0) return "a camera or light shares the node";
  if (animated.count(index)) return "the node is animated";
  if (joints.count(index)) return "the node is a skin joint";
  for (int c : n.children)
    if (animated.count(c)) return "a child of the node is animated";
  return "";
}

// Every texture info (an object with an integer "index") under `j`, as
// pointers into the JSON.
void collectTextureInfos(Json& j, std::vector<Json*>& out) {
  if (j.is_object()) {
    if (j.contains("index") && j["index"].is_number_integer()) out.push_back(&j);
    for (auto& [key, value] : j.items()) collectTextureInfos(value, out);
  } else if (j.is_array()) {
    for (Json& v : j) collectTextureInfos(v, out);
  }
}

bool hasTextureTransform(const Json& info) {
  return info.contains("extensions") && info["extensions"].is_object() &&
         info["extensions"].contains("KHR_texture_transform");
}

// TEXCOORD_n as normalized UNSIGNED_SHORT. In [0, 1] as they are; outside
// (tiling UVs) on the range of every primitive drawn with the material,
// uv = offset + scale * q, the offset and scale added as KHR_texture_transform
// to every texture info of the material reading that set (then listed as
// required: a reader without it would sample the wrong place). Kept FLOAT:
// sets no texture reads (tangent-space outline normals live there), materials
// whose texture infos already carry a transform, files where something else
// may pick the material (KHR_materials_variants, KHR_animation_pointer).
// The largest side (texels) of the textures under `infos` and `refs`; 0 when unknown.
uint32_t largestTextureSide(const Scene& scene, const std::vector<int>& textures) {
  uint32_t side = 0;
  for (int t : textures) {
    if (t < 0 || size_t(t) >= scene.textures.size()) continue;
    const int source = scene.textures[size_t(t)].source;
    if (source < 0 || size_t(source) >= scene.images.size()) continue;
    if (const auto size = sniffImageSize(scene.images[size_t(source)].data))
      side = std::max({side, size->width, size->height});
  }
  return side;
}

void quantizeTexcoords(Scene& scene, KindFigures& f, double maxTexelError, int threads) {
  f.encoding = "UNSIGNED_SHORT normalized (KHR_texture_transform where outside [0, 1])";
  struct Range {
    std::array<double, 2> lo{HUGE_VAL, HUGE_VAL}, hi{-HUGE_VAL, -HUGE_VAL};
    std::string refused;
  };
  std::map<std::pair<int, int>, Range> ranges;  // (material, set)
  const bool pointers = animatesThroughPointers(scene);
  // Every stream, and each one's own range and finiteness in parallel (the
  // values are most of the time here), merged in stream order below: min
  // and max keep the first of equal values, so merging per-stream results
  // in order gives the bits the one loop over all values gave.
  std::vector<std::pair<Primitive*, Attribute*>> streams;
  for (Mesh& mesh : scene.meshes)
    for (Primitive& p : mesh.primitives)
      for (Attribute& a : p.attributes)
        if (a.semantic.starts_with("TEXCOORD_")) streams.push_back({&p, &a});
  std::vector<Range> own(streams.size());
  std::vector<char> finite(streams.size(), 1);
  parallelFor(streams.size(), threads, [&](size_t k) {
    const Attribute& a = *streams[k].second;
    if (a.components != 2) return;
    finite[k] = allFinite(a.data);
    for (size_t i = 0; i < a.data.size(); ++i) {
      own[k].lo[i % 2] = std::min(own[k].lo[i % 2], double(a.data[i]));
      own[k].hi[i % 2] = std::max(own[k].hi[i % 2], double(a.data[i]));
    }
  });
  for (size_t k = 0; k < streams.size(); ++k) {
    const Primitive& p = *streams[k].first;
    const Attribute& a = *streams[k].second;
    // (All-zero sets count too: the transform a material gets applies to them as well.)
    if (a.components != 2) continue;
    Range& r = ranges[{p.material, std::atoi(a.semantic.c_str() + 9)}];
    if (!finite[k]) r.refused = "non-finite values";
    if (p.extensions.is_object() && p.extensions.contains("KHR_materials_variants")) {
      r.refused = "KHR_materials_variants may pick another material";
      // The materials a variant picks would apply their grid to these UVs too.
      const Json& mappings = p.extensions["KHR_materials_variants"].value("mappings", Json::array());
      for (const Json& mapping : mappings)
        if (mapping.is_object() && mapping.contains("material") && mapping["material"].is_number_integer())
          ranges[{mapping["material"].get<int>(), std::atoi(a.semantic.c_str() + 9)}].refused =
              "KHR_materials_variants may pick another material";
    }
    for (size_t c = 0; c < 2; ++c) {
      r.lo[c] = std::min(r.lo[c], own[k].lo[c]);
      r.hi[c] = std::max(r.hi[c], own[k].hi[c]);
    }
  }
  std::map<std::pair<int, int>, std::array<double, 4>> grid;  // offset.xy, scale.xy; absent: as is
  for (auto& [key, r] : ranges) {
    const auto [material, set] = key;
    const bool unit = r.lo[0] >= 0 && r.lo[1] >= 0 && r.hi[0] <= 1 && r.hi[1] <= 1;
    if (!r.refused.empty() || unit) continue;
    std::vector<Json*> infos;
    Material* m =
        material >= 0 && size_t(material) < scene.materials.size() ? &scene.materials[size_t(material)] : nullptr;
    if (!m) {
      r.refused = "values outside [0, 1] and no material to carry a transform";
      continue;
    }
    if (pointers) {
      r.refused = "values outside [0, 1] and KHR_animation_pointer";
      continue;
    }
    // The textures reading the set (core refs and extension texture infos), and
    // whether a transform already reads it or names it through its own texCoord.
    std::vector<TextureRef*> refs;
    bool transformed = false;
    for (TextureRef* t : m->textureRefs()) {
      if (t->texture < 0) continue;
      if (t->texCoord == set) refs.push_back(t);
      if (t->extensions.is_object() && t->extensions.contains("KHR_texture_transform") &&
          (t->texCoord == set || t->extensions["KHR_texture_transform"].value("texCoord", -1) == set))
        transformed = true;
    }
    std::vector<Json*> allInfos;
    collectTextureInfos(m->extensions, allInfos);
    collectTextureInfos(m->pbrExtensions, allInfos);
    for (Json* info : allInfos) {
      const bool reads = info->value("texCoord", 0) == set;
      if (reads) infos.push_back(info);
      if (hasTextureTransform(*info) &&
          (reads || (*info)["extensions"]["KHR_texture_transform"].value("texCoord", -1) == set))
        transformed = true;
    }
    if (transformed) r.refused = "values outside [0, 1] and a texture transform already there";
    else if (refs.empty() && infos.empty()) r.refused = "values outside [0, 1] and no texture to carry a transform";
    if (!r.refused.empty()) continue;
    // 16 bits over the whole range: half a step, in texels of the largest
    // texture read through it, must stay invisible (a sub-texel shift of a
    // nearest-filtered or high-frequency texture shows at close range).
    std::vector<int> textures;
    for (const TextureRef* t : refs) textures.push_back(t->texture);
    for (const Json* info : infos) textures.push_back((*info)["index"].get<int>());
    const uint32_t side = largestTextureSide(scene, textures);
    const double halfStep = std::max(r.hi[0] - r.lo[0], r.hi[1] - r.lo[1]) / 65535 / 2;
    if (side == 0 || halfStep * side > maxTexelError) {
      r.refused = fmt::format("values outside [0, 1] over a range 16 bits hold to more than {} texel", maxTexelError);
      continue;
    }
    std::array<double, 4> g;
    for (int k = 0; k < 2; ++k) {
      g[size_t(k)] = double(float(r.lo[size_t(k)]));
      const double extent = r.hi[size_t(k)] - g[size_t(k)];
      // Float-exact, and a hair wide so the largest value maps to at most 1.
      g[size_t(2 + k)] = extent > 0 ? double(std::nextafter(float(extent), HUGE_VALF)) : 1.0;
    }
    grid[key] = g;
    const Json transform = {{"offset", {float(g[0]), float(g[1])}}, {"scale", {float(g[2]), float(g[3])}}};
    for (TextureRef* t : refs) {
      if (!t->extensions.is_object()) t->extensions = Json::object();
      t->extensions["KHR_texture_transform"] = transform;
    }
    for (Json* info : infos) (*info)["extensions"]["KHR_texture_transform"] = transform;
  }
  if (!grid.empty())
    for (auto* list : {&scene.extensionsUsed, &scene.extensionsRequired})
      if (std::find(list->begin(), list->end(), "KHR_texture_transform") == list->end())
        list->push_back("KHR_texture_transform");

  // Each stream on its own, in parallel; the figures added up in stream order.
  struct Outcome {
    const std::string* floatReason = nullptr;  // kept as float, why
    size_t before = 0;
    double error = 0;
  };
  static const std::string kNotVec2 = "not VEC2";
  std::vector<Outcome> outcomes(streams.size());
  parallelFor(streams.size(), threads, [&](size_t stream) {
    const Primitive& p = *streams[stream].first;
    Attribute& a = *streams[stream].second;
    Outcome& outcome = outcomes[stream];
    const size_t before = a.data.size() * 4;
    outcome.before = before;
    const auto key = std::pair{p.material, std::atoi(a.semantic.c_str() + 9)};
    const auto found = ranges.find(key);
    const std::string* refused =
        found != ranges.end() && !found->second.refused.empty() ? &found->second.refused : nullptr;
    if (a.components != 2 || refused) {
      outcome.floatReason = refused ? refused : &kNotVec2;
      return;
    }
    double error = 0;
    if (const auto it = grid.find(key); it != grid.end()) {
      const std::array<double, 4>& g = it->second;
      for (size_t i = 0; i < a.data.size(); ++i) {
        const size_t k = i % 2;
        const double o = g[k], s = g[2 + k];
        const double original = a.data[i];
        const float q = float(std::round(std::clamp((original - o) / s, 0.0, 1.0) * 65535) / 65535);
        error = std::max(error, std::abs(o + s * double(q) - original));  // in UV units, as sampled
        a.data[i] = q;
      }
    } else {
      error = snapNormalized(a.data, 65535, 0);
    }
    a.encoding = ComponentType::UnsignedShort;
    a.encodingNormalized = true;
    outcome.error = error;
  });
  for (size_t k = 0; k < streams.size(); ++k) {
    const Outcome& o = outcomes[k];
    if (o.floatReason) f.keptAsFloat(*o.floatReason, o.before);
    else f.encoded(o.before, encodedBytes(streams[k].second->count(), 2, 2), o.error);
  }
}

// _TOON_RIM as normalized bytes of value / scale, the scale per material
// (every primitive drawn with it shares it) in rim.vertexAttributeScale:
// one for the colour (xyz) and one for the power (w).
void quantizeToonRim(Scene& scene, KindFigures& f) {
  f.encoding = "UNSIGNED_BYTE normalized, scaled per material";
  const char* kSemantic = "_TOON_RIM";
  std::map<int, std::array<double, 2>> scaleOf;  // material -> colour, power maxima
  std::set<int> refused;
  for (const Mesh& mesh : scene.meshes)
    for (const Primitive& p : mesh.primitives)
      if (const Attribute* a = p.find(kSemantic)) {
        const Json* rim = nullptr;
        if (p.material >= 0 && size_t(p.material) < scene.materials.size()) {
          const Json& ext = scene.materials[size_t(p.material)].extensions;
          if (ext.is_object() && ext.contains("TOONBAKE_materials_toon") &&
              ext["TOONBAKE_materials_toon"].contains("rim") &&
              ext["TOONBAKE_materials_toon"]["rim"].value("vertexAttribute", "") == kSemantic)
            rim = &ext["TOONBAKE_materials_toon"]["rim"];
        }
        scaleOf[p.material] = {0, 0};
        if (!rim || a->components != 4 || !allWithin(a->data, 0.0f, 1e30f)) refused.insert(p.material);
        if (rim && rim->contains("vertexAttributeScale")) {
          const Json& old = (*rim)["vertexAttributeScale"];
          if (!old.is_array() || old.size() != 4 ||
              !std::all_of(old.begin(), old.end(), [](const Json& v) { return v.is_number() && v.get<double>() >= 0; }))
            refused.insert(p.material);
        }
      }
  // A scale already there (a baked file baked again) is applied first: the
  // values then are what the rim really is.
  for (Mesh& mesh : scene.meshes)
    for (Primitive& p : mesh.primitives)
      if (Attribute* a = p.find(kSemantic); a && !refused.count(p.material)) {
        const Json& rim = scene.materials[size_t(p.material)].extensions["TOONBAKE_materials_toon"]["rim"];
        if (!rim.contains("vertexAttributeScale")) continue;
        for (size_t i = 0; i < a->data.size(); ++i)
          a->data[i] = float(double(a->data[i]) * rim["vertexAttributeScale"][i % 4].get<double>());
      }
  for (const Mesh& mesh : scene.meshes)
    for (const Primitive& p : mesh.primitives)
      if (const Attribute* a = p.find(kSemantic); a && !refused.count(p.material))
        for (size_t i = 0; i < a->data.size(); ++i) {
          auto& s = scaleOf[p.material];
          s[i % 4 == 3] = std::max(s[i % 4 == 3], double(a->data[i]));
        }
  for (auto& [material, s] : scaleOf) {
    if (refused.count(material)) continue;
    for (double& v : s)
      if (!(v > 0)) v = 1;  // all zero: any scale holds it exactly
    Json& rim = scene.materials[size_t(material)].extensions["TOONBAKE_materials_toon"]["rim"];
    rim["vertexAttributeScale"] = {float(s[0]), float(s[0]), float(s[0]), float(s[1])};
  }
  for (Mesh& mesh : scene.meshes)
    for (Primitive& p : mesh.primitives)
      if (Attribute* a = p.find(kSemantic)) {
        const size_t before = a->data.size() * 4;
        if (refused.count(p.material)) {
          f.keptAsFloat("no rim.vertexAttribute on the material, or negative values", before);
          continue;
        }
        const auto& s = scaleOf[p.material];
        const double scale[2] = {double(float(s[0])), double(float(s[1]))};
        for (size_t i = 0; i < a->data.size(); ++i) {
          const double k = scale[i % 4 == 3];
          const double original = a->data[i];
          const float q = float(std::round(std::clamp(original / k, 0.0, 1.0) * 255) / 255);
          f.maxError = std::max(f.maxError, std::abs(double(q) * k - original));
          a->data[i] = q;
        }
        a->encoding = ComponentType::UnsignedByte;
        a->encodingNormalized = true;
        f.encoded(before, encodedBytes(a->count(), 4, 1), 0);  // its error is counted above
      }
}

}  // namespace

Json quantizeStreams(Scene& scene, const QuantizeOptions& options) {
  computeWorldTransforms(scene);
  std::map<std::string, KindFigures> kinds;
  Json skipped = Json::array();

  // --- Positions, per quantization group.
  std::set<int> animated, joints;
  for (const Animation& a : scene.animations)
    for (const AnimationChannel& c : a.channels)
      if (c.node >= 0 && (c.path == "translation" || c.path == "rotation" || c.path == "scale"))
        animated.insert(c.node);
  for (const Skin& s : scene.skins) joints.insert(s.joints.begin(), s.joints.end());
  const bool pointers = animatesThroughPointers(scene);
  const bool rootExtensions = hasRootExtensions(scene);

  const int meshCount = int(scene.meshes.size());
  std::vector<int> group(static_cast<size_t>(meshCount));
  std::iota(group.begin(), group.end(), 0);
  for (const Node& n : scene.nodes) {
    if (n.mesh < 0 || !n.extensions.is_object() || !n.extensions.contains("MSFT_lod")) continue;
    for (const Json& id : n.extensions["MSFT_lod"].value("ids", Json::array())) {
      const int level = id.get<int>();
      if (level >= 0 && size_t(level) < scene.nodes.size() && scene.nodes[size_t(level)].mesh >= 0)
        group[size_t(findRoot(group, scene.nodes[size_t(level)].mesh))] = findRoot(group, n.mesh);
    }
  }
  std::map<int, std::vector<int>> members;  // root -> meshes
  for (int m = 0; m < meshCount; ++m) members[findRoot(group, m)].push_back(m);
  std::vector<std::vector<int>> users(static_cast<size_t>(meshCount));
  for (size_t i = 0; i < scene.nodes.size(); ++i)
    if (scene.nodes[i].mesh >= 0 && scene.nodes[i].mesh < meshCount)
      users[size_t(scene.nodes[i].mesh)].push_back(int(i));

  KindFigures& positions = kinds["POSITION"];
  positions.encoding = "SHORT normalized";
  double positionErrorMetres = 0;
  // Each group on its own, in parallel (its meshes are no other group's);
  // figures, refusals and folds gathered afterwards in group order.
  struct GroupOutcome {
    std::string reason;
    size_t streams = 0, values = 0;
    size_t bytesAfter = 0;
    double error = 0, metresPerUnit = 0;
    Dequantization grid;
  };
  std::vector<const std::vector<int>*> groups;
  for (const auto& [root, meshes] : members) groups.push_back(&meshes);
  std::vector<GroupOutcome> groupOutcomes(groups.size());
  parallelFor(groups.size(), options.threads, [&](size_t g) {
    const std::vector<int>& meshes = *groups[g];
    GroupOutcome& o = groupOutcomes[g];
    std::string& reason = o.reason;
    if (pointers) reason = "KHR_animation_pointer may move any node";
    if (rootExtensions && reason.empty()) reason = "root extensions (VRM, ...) may address node frames";
    Aabb box;
    size_t nodes = 0;
    for (int m : meshes) {
      const Mesh& mesh = scene.meshes[size_t(m)];
      for (const Primitive& p : mesh.primitives) {
        if (!p.targets.empty() && reason.empty()) reason = "morph targets";
        const Attribute* pos = p.find("POSITION");
        if (!pos || pos->components != 3) {
          if (reason.empty()) reason = "a primitive without VEC3 POSITION";
          continue;
        }
        ++o.streams;
        o.values += pos->data.size();
        for (size_t v = 0; v < pos->count(); ++v) {
          const dvec3 q(pos->data[3 * v], pos->data[3 * v + 1], pos->data[3 * v + 2]);
          if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) {
            if (reason.empty()) reason = "non-finite positions";
            continue;
          }
          box.add(q);
        }
      }
      for (int n : users[size_t(m)]) {
        ++nodes;
        if (reason.empty()) reason = nodeRefusal(scene.nodes[size_t(n)], animated, joints, n);
        o.metresPerUnit = std::max(o.metresPerUnit, maxAxisScale(scene.nodes[size_t(n)].world));
      }
    }
    if (o.streams == 0) return;
    if (reason.empty() && box.min == dvec3(0) && box.max == dvec3(0)) reason = "all zero (stored as no bytes)";
    if (nodes == 0 && reason.empty()) reason = "no node draws the mesh";
    if (!reason.empty()) return;
    Dequantization& d = o.grid;
    d.offset = (box.min + box.max) * 0.5;
    const dvec3 half = (box.max - box.min) * 0.5;
    d.scale = std::max({half.x, half.y, half.z});
    if (!(d.scale > 0)) d.scale = 1;  // one point (or none): every value is the centre
    double err = 0;                   // largest distance a point moved, mesh units
    for (int m : meshes)
      for (Primitive& p : scene.meshes[size_t(m)].primitives) {
        Attribute& pos = *p.find("POSITION");
        for (size_t v = 0; v < pos.count(); ++v) {
          double moved2 = 0;
          for (int k = 0; k < 3; ++k) {
            float& x = pos.data[3 * v + size_t(k)];
            const double q = std::clamp(std::round((double(x) - d.offset[k]) / d.scale * 32767), -32767.0, 32767.0);
            const double original = x;
            x = float(q / 32767);
            const double back = d.offset[k] + d.scale * double(x);
            moved2 += (back - original) * (back - original);
          }
          err = std::max(err, std::sqrt(moved2));
        }
        pos.encoding = ComponentType::Short;
        pos.encodingNormalized = true;
        o.bytesAfter += encodedBytes(pos.count(), 3, 2);
      }
    o.error = err;
  });
  std::vector<std::pair<int, Dequantization>> folds;  // node, its mesh group's grid
  for (size_t g = 0; g < groups.size(); ++g) {
    const GroupOutcome& o = groupOutcomes[g];
    if (o.streams == 0) continue;
    if (!o.reason.empty()) {
      positions.keptFloat += o.streams;
      positions.floatReasons[o.reason] += o.streams;
      positions.bytesBefore += o.values * 4;  // one row for the group: a stream per primitive
      positions.bytesAfter += o.values * 4;
      skipped.push_back({{"meshes", *groups[g]}, {"stream", "POSITION"}, {"reason", o.reason}});
      continue;
    }
    positions.bytesBefore += o.values * 4;
    positions.bytesAfter += o.bytesAfter;
    positions.streams += o.streams;
    positions.maxError = std::max(positions.maxError, o.error);
    positionErrorMetres = std::max(positionErrorMetres, o.error * o.metresPerUnit);
    for (int m : *groups[g])
      for (int n : users[size_t(m)]) folds.push_back({n, o.grid});
  }
  for (const auto& [n, d] : folds) {
    Node& node = scene.nodes[size_t(n)];
    if (!node.instanceAttributes.empty()) {
      foldIntoInstances(node, d);
      continue;
    }
    foldIntoNode(node, d);
    moveNodeLocalExtensions(node, d);
    for (int c : node.children) compensateChild(scene.nodes[size_t(c)], d);
  }
  computeWorldTransforms(scene);

  // --- Direction, colour and weight streams: each stream on its own, in
  // parallel; the figures added up afterwards in stream order (the same
  // report for any thread count).
  struct StreamOutcome {
    std::string kind, floatReason, encoding;
    size_t before = 0, after = 0;
    double error = 0;
    bool encoded = false;
  };
  std::vector<std::pair<Attribute*, const Primitive*>> streamsToQuantize;
  for (Mesh& mesh : scene.meshes)
    for (Primitive& p : mesh.primitives)
      for (Attribute& a : p.attributes) streamsToQuantize.push_back({&a, &p});
  std::vector<StreamOutcome> outcomes(streamsToQuantize.size());
  // LOD level meshes carry copies of their LOD0's streams (lod_chain.h,
  // indexLod0Streams): a stream equal to an earlier one (weights: with the
  // same second set beside it) is quantized once and its result copied
  // (fixture x10: 35 -> 13 ms for this step).
  std::vector<const Attribute*> inputs;
  std::vector<uint64_t> hasSecondWeights;
  for (const auto& [a, p] : streamsToQuantize) {
    inputs.push_back(a);
    hasSecondWeights.push_back(p->find("WEIGHTS_1") != nullptr);
  }
  const std::vector<size_t> sameAs = earlierEqualStreams(inputs, hasSecondWeights, options.threads);
  parallelFor(streamsToQuantize.size(), options.threads, [&](size_t i) {
    if (sameAs[i] != kNoEarlierStream) return;
    Attribute& a = *streamsToQuantize[i].first;
    const Primitive& p = *streamsToQuantize[i].second;
    StreamOutcome& o = outcomes[i];
    const std::string& s = a.semantic;
    o.before = a.data.size() * 4;
    auto keptFloat = [&](std::string why) { o.floatReason = std::move(why); };
    auto encodedAs = [&](std::string encoding, size_t after, double error) {
      o.encoding = std::move(encoding), o.after = after, o.error = error, o.encoded = true;
    };
    if (allZero(a.data)) return;  // stored as no bytes at all (glTF's zeros); smaller than any integer
    if ((s == "NORMAL" || s == "_OUTLINE_NORMAL" || s == "TANGENT") && a.components >= 3) {
      o.kind = s;
      if (!allFinite(a.data)) return keptFloat("non-finite values");
      const double byteDegrees = directionErrorDegrees(a, 127);
      const bool bytesSuffice = byteDegrees <= options.maxNormalDegrees;
      const double max = bytesSuffice ? 127 : 32767;
      const double degrees = bytesSuffice ? byteDegrees : directionErrorDegrees(a, max);
      if (degrees > options.maxNormalDegrees)  // e.g. vectors longer than 1 or too short for 16 bits
        return keptFloat(fmt::format("more than {} degrees off in 16 bits", options.maxNormalDegrees));
      snapNormalized(a.data, max, -max);
      a.encoding = bytesSuffice ? ComponentType::Byte : ComponentType::Short;
      a.encodingNormalized = true;
      encodedAs(bytesSuffice ? "BYTE normalized" : "SHORT normalized",
                encodedBytes(a.count(), a.components, bytesSuffice ? 1 : 2), degrees);
    } else if (s.starts_with("COLOR_")) {
      o.kind = "COLOR";
      if (!allWithin(a.data, 0.0f, 1.0f)) return keptFloat("values outside [0, 1]");
      // Colours are linear: a byte step near black is several sRGB steps,
      // so a stream whose dark values would show it takes shorts.
      const bool shorts = !bytesKeepSrgb(a);
      const double error = snapNormalized(a.data, shorts ? 65535 : 255, 0);
      a.encoding = shorts ? ComponentType::UnsignedShort : ComponentType::UnsignedByte;
      a.encodingNormalized = true;
      encodedAs(shorts ? "UNSIGNED_BYTE or UNSIGNED_SHORT normalized" : "UNSIGNED_BYTE normalized",
                encodedBytes(a.count(), a.components, shorts ? 2 : 1), error);
    } else if (s.starts_with("WEIGHTS_") && a.components <= 4) {
      o.kind = "WEIGHTS";
      // Sets rounded apart would not sum to 255 together.
      if (p.find("WEIGHTS_1")) return keptFloat("more than one WEIGHTS set");
      if (!allWithin(a.data, 0.0f, 1.0f)) return keptFloat("values outside [0, 1]");
      const double error = snapWeights(a);
      a.encoding = ComponentType::UnsignedByte;
      a.encodingNormalized = true;
      encodedAs("UNSIGNED_BYTE normalized", encodedBytes(a.count(), a.components, 1), error);
    }
  });
  parallelFor(sameAs.size(), options.threads, [&](size_t i) {
    if (sameAs[i] == kNoEarlierStream) return;
    Attribute& a = *streamsToQuantize[i].first;
    const Attribute& original = *streamsToQuantize[sameAs[i]].first;
    a.data = original.data;
    a.encoding = original.encoding;
    a.encodingNormalized = original.encodingNormalized;
    outcomes[i] = outcomes[sameAs[i]];
  });
  for (const StreamOutcome& o : outcomes) {
    if (o.kind.empty()) continue;
    KindFigures& f = kinds[o.kind];
    if (o.kind == "COLOR" || o.kind == "WEIGHTS") {
      // A kind's encoding says what its streams took; colours may mix in shorts.
      if (f.encoding.empty() || o.kind == "WEIGHTS") f.encoding = "UNSIGNED_BYTE normalized";
      if (o.encoded && o.encoding != "UNSIGNED_BYTE normalized") f.encoding = o.encoding;
    }
    if (!o.encoded) {
      f.keptAsFloat(o.floatReason, o.before);
      continue;
    }
    if (o.kind != "COLOR" && o.kind != "WEIGHTS")
      f.encoding = f.encoding.empty() || f.encoding == o.encoding ? o.encoding : "BYTE or SHORT normalized";
    f.encoded(o.before, o.after, o.error);
  }

  quantizeToonRim(scene, kinds["_TOON_RIM"]);
  quantizeTexcoords(scene, kinds["TEXCOORD"], options.maxUvTexelError, options.threads);

  Json streams = Json::array();
  size_t before = 0, after = 0;
  for (const auto& [kind, f] : kinds) {
    if (f.streams == 0 && f.keptFloat == 0) continue;
    Json row = {{"kind", kind},
                {"encoding", f.encoding},
                {"streams", f.streams},
                {"keptFloat", f.keptFloat},
                {"bytesBefore", f.bytesBefore},
                {"bytesAfter", f.bytesAfter}};
    if (kind == "POSITION") {
      row["maxError"] = positionErrorMetres;
      row["maxErrorUnit"] = "metres";
      row["maxErrorPx"] = options.screen.pixels(positionErrorMetres, options.nearMetres);
      row["pxAtDistance"] = options.nearMetres;
    } else {
      row["maxError"] = f.maxError;
      row["maxErrorUnit"] = kind == "NORMAL" || kind == "_OUTLINE_NORMAL" || kind == "TANGENT" ? "degrees" : "value";
    }
    if (!f.floatReasons.empty()) row["keptFloatBecause"] = f.floatReasons;
    streams.push_back(std::move(row));
    before += f.bytesBefore;
    after += f.bytesAfter;
  }
  return {{"streams", streams}, {"bytesBefore", before}, {"bytesAfter", after}, {"skipped", skipped}};
}

}  // namespace toonbake
