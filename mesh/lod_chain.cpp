#include "mesh/lod_chain.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>

#include "mesh/flat_change_bound.h"
#include "mesh/hausdorff_bound.h"
#include "mesh/lod_simplify.h"
#include "mesh/similar_part.h"
#include "scene/fnv1a.h"

namespace toonbake {

double ScreenModel::pixels(double errMetres, double distance) const {
  if (!(distance > 0)) return errMetres > 0 ? HUGE_VAL : 0;
  return errMetres * heightPx / (2 * distance * std::tan(fovYRadians / 2));
}

double ScreenModel::errorFor(double px, double distance) const {
  return px * 2 * distance * std::tan(fovYRadians / 2) / heightPx;
}

double ScreenModel::distanceFor(double errMetres, double px) const {
  return errMetres * heightPx / (2 * std::tan(fovYRadians / 2) * px);
}

double switchDistance(double errorUnits, const LodChainSettings& s, double pxThreshold) {
  return s.screen.distanceFor(errorUnits * s.metresPerUnit, pxThreshold) + s.radiusMetres;
}

size_t triangleCount(const Mesh& mesh) {
  size_t n = 0;
  for (const Primitive& p : mesh.primitives)
    if (p.mode == PrimitiveMode::Triangles) n += p.elementCount() / 3;
  return n;
}

size_t vertexCount(const Mesh& mesh) {
  size_t n = 0;
  for (const Primitive& p : mesh.primitives) n += p.vertexCount();
  return n;
}

Mesh indexLod0Streams(const Mesh& lod0, const LodLevel& level) {
  Mesh out = level.mesh;
  for (size_t i = 0; i < out.primitives.size() && i < lod0.primitives.size(); ++i) {
    Primitive& p = out.primitives[i];
    const std::vector<uint32_t>& source =
        i < level.sourceVertex.size() ? level.sourceVertex[i] : std::vector<uint32_t>{};
    const Primitive& base = lod0.primitives[i];
    if (source.empty()) {
      p = base;
      continue;
    }
    for (uint32_t& index : p.indices) index = source[index];
    // The chain may have been built for another mesh of the same geometry:
    // everything but the index list is this mesh's.
    p.attributes = base.attributes;
    p.material = base.material;
    p.extensions = base.extensions;
    p.extras = base.extras;
  }
  return out;
}

namespace {

// Byte equality, defined for empty ranges too (whose data() may be null).
bool sameBytes(const void* a, const void* b, size_t n) { return n == 0 || std::memcmp(a, b, n) == 0; }

bool sameAttributes(const std::vector<Attribute>& a, const std::vector<Attribute>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].semantic != b[i].semantic || a[i].components != b[i].components || a[i].data.size() != b[i].data.size() ||
        !sameBytes(a[i].data.data(), b[i].data.data(), a[i].data.size() * sizeof(float)))
      return false;
  return true;
}

// The settings as bytes (every field but threads), for hashing and comparing.
std::vector<double> settingsValues(const LodChainSettings& s) {
  std::vector<double> v = {
      s.nearMetres,      s.farMetres,         s.metresPerUnit,   s.radiusMetres,       s.pxThreshold,
      s.bandPxThreshold, double(s.maxLevels), s.screen.heightPx, s.screen.fovYRadians, double(s.lights.size())};
  for (const Direction& d : s.lights) v.insert(v.end(), d.begin(), d.end());
  v.insert(v.end(), s.bandThresholds.begin(), s.bandThresholds.end());
  return v;
}

}  // namespace

uint64_t chainInputHash(const Mesh& mesh, const LodChainSettings& settings) {
  const std::vector<double> values = settingsValues(settings);
  uint64_t h = fnv1a64(values.data(), values.size() * sizeof(double));
  h = fnv1a64(mesh.weights.data(), mesh.weights.size() * sizeof(float), h);
  for (const Primitive& p : mesh.primitives) {
    const int mode = int(p.mode);
    h = fnv1a64(&mode, sizeof mode, h);
    h = fnv1a64(&p.hasIndices, sizeof p.hasIndices, h);
    // Positions and counts only: cheap, and meshes that differ elsewhere are
    // told apart by sameChainInput.
    const size_t counts[3] = {p.indices.size(), p.attributes.size(), p.targets.size()};
    h = fnv1a64(counts, sizeof counts, h);
    if (const Attribute* position = p.find("POSITION"))
      h = fnv1a64(position->data.data(), position->data.size() * sizeof(float), h);
  }
  return h;
}

bool sameChainInput(const Mesh& a, const LodChainSettings& sa, const Mesh& b, const LodChainSettings& sb) {
  const std::vector<double> va = settingsValues(sa), vb = settingsValues(sb);
  if (va.size() != vb.size() || !sameBytes(va.data(), vb.data(), va.size() * sizeof(double))) return false;
  if (a.weights.size() != b.weights.size() ||
      !sameBytes(a.weights.data(), b.weights.data(), a.weights.size() * sizeof(float)))
    return false;
  if (a.primitives.size() != b.primitives.size()) return false;
  for (size_t i = 0; i < a.primitives.size(); ++i) {
    const Primitive& p = a.primitives[i];
    const Primitive& q = b.primitives[i];
    if (p.mode != q.mode || p.hasIndices != q.hasIndices || p.indices != q.indices ||
        !sameAttributes(p.attributes, q.attributes) || p.targets.size() != q.targets.size())
      return false;
    for (size_t t = 0; t < p.targets.size(); ++t)
      if (!sameAttributes(p.targets[t].attributes, q.targets[t].attributes)) return false;
  }
  return true;
}

namespace {

constexpr double kBoundTolerance = 0.01;  // the LOD error: certified within 1 % ...
constexpr double kInvisiblePx = 0.01;     // ... or 0.01 px at `near`, whichever is larger
constexpr size_t kFloorFirstTriangles = 16384;  // meshes up to this size get the no-limit run first

double msSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

// A level's error against LOD0, a certified bound: never below the true
// distance, at most 1 % or the slack above it. A level that only
// re-triangulated flat regions is bounded by its planes
// (flat_change_bound.h), the others by searches (hausdorff_bound.h; LOD0's
// search grid built on the first search and kept in `surface`).
double certifiedError(const TriangleSoup& lod0, std::unique_ptr<PreparedSurface, PreparedSurfaceDeleter>& surface,
                      const TriangleSoup& level, double slack, int threads) {
  if (const std::optional<FlatChangeBound> flat = flatChangeBound(lod0, level, slack)) return flat->bound;
  if (!surface) surface = prepareSurface(lod0);
  return hausdorffBound(*surface, level, kBoundTolerance, threads, slack).upper;
}

}  // namespace

LodChain buildLodChain(const Mesh& mesh, const LodChainSettings& s) {
  LodChain chain;
  LodLevel base;
  base.triangles = triangleCount(mesh);
  base.vertices = vertexCount(mesh);
  chain.levels.push_back(base);  // its band error once there is a chain (below)
  if (base.triangles == 0) {
    chain.noChainReason = "no triangles";
    return chain;
  }
  for (const Primitive& p : mesh.primitives)
    if (!p.targets.empty()) {
      chain.noChainReason = "morph targets (levels would need the same simplification of every target)";
      return chain;
    }
  // Shared by every trial; its time is counted in the first trial's.
  const auto tPrepare = std::chrono::steady_clock::now();
  std::vector<SimplifyInput> prepared;
  for (const Primitive& p : mesh.primitives) prepared.push_back(prepareSimplify(p));
  // The fewest triangles the simplifier reaches with no error limit. No
  // trial is run once a fifth of the previous level's triangles cannot come
  // off even so: on the fixture every level after the first, and every trial
  // of half the meshes (props whose seams and open borders lock their
  // vertices), came back with the same triangles, 815 of 969 trials. The
  // no-limit run costs about one trial: a small mesh has it first, a large
  // one only once a trial has failed (a 1M-triangle torus, whose trials all
  // succeed, took 7 % longer with it).
  std::optional<size_t> floorTriangles;
  auto simplifierFloor = [&] {
    size_t n = 0;
    for (const SimplifyInput& p : prepared) n += simplifyIndices(p, 0, HUGE_VAL).triangles;
    return n;
  };
  if (base.triangles <= kFloorFirstTriangles) floorTriangles = simplifierFloor();
  bool trialFailed = false;
  double prepareMs = msSince(tPrepare);
  // LOD0's search grid, built when a first trial is measured: half of the
  // fixture's meshes have none (no trial removes a fifth of the triangles).
  TriangleSoup lod0;
  std::unique_ptr<PreparedSurface, PreparedSurfaceDeleter> lod0Surface;
  // The bound's absolute slack: an error of 0.01 px at the nearest viewing
  // distance (3.1e-6 m at 0.3 m on the default display), which moves a switch
  // distance by 0.01 px worth of error. Certifying a 7e-6 m level to 1 %
  // cost 100x its simplification (the fixture's tentacles) for nothing seen.
  const double slack = invisibleUnits(s);
  // meshopt's estimate runs below the measured error (about 3x on smooth
  // surfaces): later aims are divided by the ratio the last trial showed.
  double calibration = 1;
  size_t previousTriangles = base.triangles;
  double previousSwitch = 0;
  std::vector<double> switches = {0};
  std::optional<LodLevel> spare;  // the discarded first try
  int spareTrial = -1;
  for (int k = 1; k <= s.maxLevels; ++k) {
    // Spread the remaining levels geometrically between the last switch and far.
    const double from =
        std::max({previousSwitch, s.nearMetres, s.radiusMetres, s.farMetres / std::pow(2.0, double(s.maxLevels + 1))});
    const double aimDistance = from * std::pow(s.farMetres / from, 1.0 / double(s.maxLevels - k + 2));
    const double geometric = std::max(aimDistance - s.radiusMetres, 0.25 * aimDistance);
    const double aim = s.screen.errorFor(s.pxThreshold, geometric) / s.metresPerUnit;
    LodLevel level;
    bool reduced = false;
    double sw = HUGE_VAL;
    LodTrial trial;
    // The first level's uncalibrated try, when it was discarded, often lands
    // near a later level's aim: within 1.25x of it, it is that level (its
    // error is measured already) instead of a new simplification.
    int reusedTrial = -1;
    if (spare && std::abs(std::log(spare->targetError * calibration / aim)) <= std::log(1.25)) {
      level = std::move(*spare);
      spare.reset();
      reusedTrial = spareTrial;
      trial = chain.trials[size_t(spareTrial)];
      reduced =
          double(level.triangles) <= 0.8 * double(previousTriangles) && level.triangles > 0 && level.hausdorff > 0;
      sw = reduced ? switchDistance(level.hausdorff, s, s.pxThreshold) : HUGE_VAL;
    }
    if (reusedTrial < 0) {
      if (!floorTriangles && trialFailed) {
        const auto t = std::chrono::steady_clock::now();
        floorTriangles = simplifierFloor();
        prepareMs += msSince(t);  // counted in the next trial's time
      }
      if (floorTriangles && double(*floorTriangles) > 0.8 * double(previousTriangles)) {
        if (chain.levels.size() < 2)
          chain.noChainReason = "the simplifier cannot remove a fifth of the triangles: " +
                                std::to_string(*floorTriangles) + " of " + std::to_string(base.triangles) +
                                " are left with no error limit";
        break;
      }
    }
    // The first level is tried again once with a calibrated aim when the
    // measured error exceeds meshopt's estimate by more than 1.5x.
    for (int attempt = 0; reusedTrial < 0 && attempt < 2; ++attempt) {
      const double target = aim / calibration;
      level = LodLevel{};
      level.targetError = target;
      const auto t0 = std::chrono::steady_clock::now();
      level.mesh.name = mesh.name;
      level.mesh.weights = mesh.weights;
      std::vector<SimplifiedIndices> parts;
      for (const SimplifyInput& p : prepared) {
        parts.push_back(simplifyIndices(p, 0, target));
        level.simplifierError = std::max(level.simplifierError, parts.back().simplifierError);
        level.zeroAreaRemoved += parts.back().zeroAreaRemoved;
        level.triangles += parts.back().triangles;
      }
      reduced = double(level.triangles) <= 0.8 * double(previousTriangles) && level.triangles > 0;
      // Only a level that is measured (and may be kept) is built.
      for (size_t i = 0; reduced && i < prepared.size(); ++i) {
        SimplifiedPrimitive sp = finishSimplified(prepared[i], std::move(parts[i]));
        level.mesh.primitives.push_back(std::move(sp.primitive));
        level.sourceVertex.push_back(std::move(sp.sourceVertex));
      }
      level.vertices = vertexCount(level.mesh);
      const double simplifyMs = msSince(t0) + prepareMs;
      prepareMs = 0;
      trialFailed = trialFailed || !reduced;
      const auto t1 = std::chrono::steady_clock::now();
      if (reduced) {
        if (lod0.indices.empty()) lod0 = triangleSoup(mesh);
        level.hausdorff = certifiedError(lod0, lod0Surface, triangleSoup(level.mesh), slack, s.threads);
      }
      const double measureMs = msSince(t1);
      level.milliseconds = simplifyMs + measureMs;
      sw = reduced ? switchDistance(level.hausdorff, s, s.pxThreshold) : HUGE_VAL;
      trial =
          LodTrial{k, target, level.simplifierError, level.hausdorff, level.triangles, simplifyMs, measureMs, false};
      const double ratio = reduced && level.simplifierError > 0 ? level.hausdorff / level.simplifierError : 1.0;
      if (reduced) calibration = std::max(1.0, ratio);
      if (k != 1 || attempt == 1 || !(ratio > 1.5)) break;
      if (reduced) spare = level, spareTrial = int(chain.trials.size());
      chain.trials.push_back(trial);  // the uncalibrated try, not kept (unless reused below)
    }
    if (reduced && sw < s.farMetres) {
      // Coarser and no worse than the previous level: that one is never selected.
      while (chain.levels.size() > 1 && sw <= previousSwitch) {
        chain.levels.pop_back();
        switches.pop_back();
        previousSwitch = switches.back();
      }
      trial.kept = true;
      if (reusedTrial >= 0) chain.trials[size_t(reusedTrial)].kept = true, chain.trials[size_t(reusedTrial)].level = k;
      chain.levels.push_back(std::move(level));
      switches.push_back(sw);
      previousTriangles = chain.levels.back().triangles;
      previousSwitch = sw;
    }
    if (reusedTrial < 0) chain.trials.push_back(trial);
    if (reduced && sw >= s.farMetres) break;  // coarser aims only get worse
  }
  // A level whose successor already switches at or before `near` is never used.
  for (size_t k = 1; k + 1 < chain.levels.size();) {
    if (switches[k + 1] <= s.nearMetres) {
      chain.levels.erase(chain.levels.begin() + ptrdiff_t(k));
      switches.erase(switches.begin() + ptrdiff_t(k));
    } else {
      ++k;
    }
  }
  for (size_t k = 0; chain.levels.size() > 1 && k < chain.levels.size(); ++k) {
    const BandError band = celBandError(k == 0 ? mesh : chain.levels[k].mesh, s.lights, s.bandThresholds);
    chain.levels[k].band = band.hasNormals ? band.displacement : -1;
  }
  if (chain.levels.size() < 2 && chain.noChainReason.empty())
    chain.noChainReason = "no level below the error threshold within the view range";
  return chain;
}

double invisibleUnits(const LodChainSettings& s) {
  return s.screen.errorFor(kInvisiblePx, s.nearMetres) / s.metresPerUnit;
}

bool sameChainChoices(const LodChainSettings& a, const LodChainSettings& b) {
  return a.nearMetres == b.nearMetres && a.farMetres == b.farMetres && a.metresPerUnit == b.metresPerUnit &&
         a.pxThreshold == b.pxThreshold && a.bandPxThreshold == b.bandPxThreshold && a.maxLevels == b.maxLevels &&
         a.screen.heightPx == b.screen.heightPx && a.screen.fovYRadians == b.screen.fovYRadians &&
         a.bandThresholds == b.bandThresholds;
}

double carryTolerance(const LodChainSettings& s) {
  return std::max(0.25 * invisibleUnits(s), 1e-6 * s.radiusMetres / s.metresPerUnit);
}

std::optional<LodChain> carryChain(const LodChain& chain, const Mesh& copy, double scale, double deviation,
                                   const LodChainSettings& s) {
  for (size_t k = 1; k < chain.levels.size(); ++k)
    if (2 * deviation > std::max(0.5 * kBoundTolerance * scale * chain.levels[k].hausdorff, 0.5 * invisibleUnits(s)))
      return std::nullopt;
  LodChain out;
  out.noChainReason = chain.noChainReason;
  out.levels = chain.levels;
  for (size_t k = 0; k < out.levels.size(); ++k) {
    LodLevel& level = out.levels[k];
    level.milliseconds = 0;
    // The level's own copy of the original's streams is not read again:
    // indexLod0Streams takes the copy's.
    for (Primitive& p : level.mesh.primitives) p.attributes.clear();
    // (1 + 1e-12): the rotation, built in double, is orthonormal to ~1e-15,
    // and the scale is a quotient of two lengths.
    if (k > 0) level.hausdorff = level.hausdorff * scale * (1 + 1e-12) + 2 * deviation;
  }
  for (size_t k = 0; out.levels.size() > 1 && k < out.levels.size(); ++k) {
    const BandError band =
        celBandError(k == 0 ? copy : indexLod0Streams(copy, out.levels[k]), s.lights, s.bandThresholds);
    out.levels[k].band = band.hasNormals ? band.displacement : -1;
  }
  return out;
}

std::optional<LodChain> carryChainToPart(const LodChain& chain, const Mesh& original, const Mesh& mesh,
                                         const SimilarPart& part, const LodChainSettings& s) {
  const double scale = part.copy.scale, deviation = part.copy.deviation;
  if (chain.levels.size() < 2) return std::nullopt;
  for (size_t k = 1; k < chain.levels.size(); ++k)
    if (2 * deviation > std::max(0.5 * kBoundTolerance * scale * chain.levels[k].hausdorff, 0.5 * invisibleUnits(s)))
      return std::nullopt;
  const double slack = invisibleUnits(s);
  // The extra triangles as a mesh of their own, over the vertices they use
  // (extraVertex: its vertex -> the mesh's): simplified and measured alone.
  Mesh extra;
  extra.weights = mesh.weights;
  std::vector<size_t> extraOf;  // extra's primitive -> the mesh's
  std::vector<std::vector<uint32_t>> extraVertex;
  for (size_t i = 0; i < mesh.primitives.size(); ++i) {
    if (part.extra[i].empty()) continue;
    std::vector<uint32_t> used;
    std::vector<uint32_t> indices = compactIndices(part.extra[i], mesh.primitives[i].vertexCount(), used);
    extra.primitives.push_back(primitiveOverVertices(mesh.primitives[i], used, std::move(indices)));
    extraOf.push_back(i);
    extraVertex.push_back(std::move(used));
  }
  std::vector<SimplifyInput> prepared;
  for (const Primitive& x : extra.primitives) prepared.push_back(prepareSimplify(x));
  const TriangleSoup extraSoup = triangleSoup(extra);
  std::unique_ptr<PreparedSurface, PreparedSurfaceDeleter> extraSurface;

  LodChain out;
  out.levels.push_back(chain.levels[0]);
  LodLevel& base = out.levels[0];
  base.mesh = Mesh{};
  base.triangles = triangleCount(mesh);
  base.vertices = vertexCount(mesh);
  base.milliseconds = 0;
  base.sourceVertex.clear();
  for (size_t k = 1; k < chain.levels.size(); ++k) {
    const LodLevel& from = chain.levels[k];
    // (1 + 1e-12) and twice the deviation: as carryChain.
    const double carried = from.hausdorff * scale * (1 + 1e-12) + 2 * deviation;
    // The extra triangles aim at the original level's own aim, then once
    // more at the carried error if they came out above it.
    double target = from.targetError * scale, extraError = 0, extraSimplifierError = 0;
    size_t extraZeroArea = 0;
    std::vector<SimplifiedPrimitive> extraLevel;
    const auto t0 = std::chrono::steady_clock::now();
    double measureMs = 0;
    for (int attempt = 0; attempt < 2; ++attempt) {
      extraLevel.clear();
      Mesh simplified;
      extraSimplifierError = 0, extraZeroArea = 0;
      for (const SimplifyInput& in : prepared) {
        extraLevel.push_back(simplifyPrepared(in, 0, target));
        extraSimplifierError = std::max(extraSimplifierError, extraLevel.back().simplifierError);
        extraZeroArea += extraLevel.back().zeroAreaRemoved;
        simplified.primitives.push_back(extraLevel.back().primitive);
      }
      const auto t1 = std::chrono::steady_clock::now();
      extraError = extra.primitives.empty()
                       ? 0.0
                       : certifiedError(extraSoup, extraSurface, triangleSoup(simplified), slack, s.threads);
      measureMs += msSince(t1);
      if (!(extraError > carried) || !(extraError > 0)) break;
      target *= carried / extraError;
    }
    LodLevel level;
    level.mesh.name = mesh.name;
    level.mesh.weights = mesh.weights;
    level.targetError = from.targetError * scale;
    level.simplifierError = std::max(from.simplifierError * scale, extraSimplifierError);
    level.hausdorff = std::max(carried, extraError);
    level.zeroAreaRemoved = from.zeroAreaRemoved + extraZeroArea;
    // Per primitive: the original level's triangles on the mesh's vertices,
    // then the extra level's; as index lists over the vertices they use.
    for (size_t i = 0; i < mesh.primitives.size(); ++i) {
      std::vector<uint32_t> lod0Indices;
      const std::vector<uint32_t>& vertexOf = part.vertexOf[i];
      const std::vector<uint32_t> none;
      const std::vector<uint32_t>& source = i < from.sourceVertex.size() ? from.sourceVertex[i] : none;
      if (source.empty()) {
        for (uint32_t v : original.primitives[i].indices) lod0Indices.push_back(vertexOf[v]);
      } else {
        for (uint32_t v : from.mesh.primitives[i].indices) lod0Indices.push_back(vertexOf[source[v]]);
      }
      // (Every vertex a triangle of the original uses has its place.)
      for (uint32_t v : lod0Indices)
        if (v >= mesh.primitives[i].vertexCount()) return std::nullopt;
      for (size_t e = 0; e < extraOf.size(); ++e) {
        if (extraOf[e] != i) continue;
        const SimplifiedPrimitive& x = extraLevel[e];
        // Passed through when it could not be simplified; simplified to
        // nothing, it adds nothing (and its error is unbounded: the level is
        // never selected).
        if (!prepared[e].simplifiable)
          lod0Indices.insert(lod0Indices.end(), part.extra[i].begin(), part.extra[i].end());
        else
          for (uint32_t v : x.primitive.indices) lod0Indices.push_back(extraVertex[e][x.sourceVertex[v]]);
      }
      std::vector<uint32_t> sourceVertex;
      Primitive p;
      p.mode = PrimitiveMode::Triangles;
      p.hasIndices = true;
      p.material = mesh.primitives[i].material;
      p.indices = compactIndices(lod0Indices, mesh.primitives[i].vertexCount(), sourceVertex);
      level.triangles += p.indices.size() / 3;
      level.vertices += sourceVertex.size();
      level.mesh.primitives.push_back(std::move(p));
      level.sourceVertex.push_back(std::move(sourceVertex));
    }
    level.milliseconds = msSince(t0);
    out.trials.push_back(LodTrial{int(k), level.targetError, level.simplifierError, level.hausdorff, level.triangles,
                                  level.milliseconds - measureMs, measureMs, false});
    // As buildLodChain: a level keeps at most 80 % of the previous one's triangles.
    if (double(level.triangles) > 0.8 * double(out.levels.back().triangles)) continue;
    out.trials.back().kept = true;
    out.levels.push_back(std::move(level));
  }
  if (out.levels.size() < 2) return std::nullopt;
  for (size_t k = 0; k < out.levels.size(); ++k) {
    const BandError band =
        celBandError(k == 0 ? mesh : indexLod0Streams(mesh, out.levels[k]), s.lights, s.bandThresholds);
    out.levels[k].band = band.hasNormals ? band.displacement : -1;
  }
  return out;
}

}  // namespace toonbake
