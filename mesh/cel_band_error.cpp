#include "mesh/cel_band_error.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "mesh/triangle_grid.h"

namespace toonbake {

std::vector<Direction> sphereDirections(int n) {
  std::vector<Direction> d;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double y = 1.0 - 2.0 * (double(i) + 0.5) / double(n);
    const double r = std::sqrt(std::max(0.0, 1.0 - y * y));
    const double a = golden * double(i);
    d.push_back({r * std::cos(a), y, r * std::sin(a)});
  }
  return d;
}

namespace {

double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

constexpr int kMaxSubdivision = 16;  // the lattice's subdivision is clamped to this
constexpr int kMaxLatticePoints = (kMaxSubdivision + 1) * (kMaxSubdivision + 2) / 2;

}  // namespace

std::vector<double> bandThresholds(const Scene& scene, const Mesh& mesh) {
  std::vector<double> t;
  auto add = [&](int bands, double shift) {
    for (int j = 1; j < bands; ++j) {
      const double v = double(j) / bands - shift;
      if (v > -1 && v < 1) t.push_back(v);
    }
  };
  for (const Primitive& p : mesh.primitives) {
    const Json* toon = nullptr;
    if (p.material >= 0 && size_t(p.material) < scene.materials.size()) {
      const Json& ext = scene.materials[size_t(p.material)].extensions;
      if (ext.is_object() && ext.contains("TOONBAKE_materials_toon") && ext["TOONBAKE_materials_toon"].is_object())
        toon = &ext["TOONBAKE_materials_toon"];
    }
    if (!toon) {
      add(3, 0);
      continue;
    }
    if (toon->value("shading", std::string("cel")) == "unlit") continue;
    const Json& bands = (*toon)["bands"];
    const Json& shift = (*toon)["bandShift"];
    add(bands.is_number_integer() ? bands.get<int>() : 3, shift.is_number() ? shift.get<double>() : 0.0);
  }
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  return t;
}

BandError celBandError(const Mesh& mesh, const std::vector<Direction>& lights, const std::vector<double>& thresholds,
                       int subdivision, double budget) {
  BandError r;
  size_t triangles = 0;
  for (const Primitive& p : mesh.primitives)
    if (p.mode == PrimitiveMode::Triangles && p.find("NORMAL")) triangles += p.elementCount() / 3;
  if (triangles == 0) return r;
  r.hasNormals = true;
  // Lattice points inside a triangle for subdivision s: (s-1)(s-2)/2 + edge points 3(s-1).
  int s = std::clamp(subdivision, 2, kMaxSubdivision);
  auto pointsFor = [](int k) { return double((k + 1) * (k + 2) / 2 - 3); };
  while (s > 2 && double(triangles) * pointsFor(s) * double(lights.size()) > budget) --s;
  // At s = 2 only edge midpoints remain (3 points); below budget we still do them.
  // A displacement is capped at its triangle's longest edge, so triangles
  // are visited longest first: once the longest edge left is no longer than
  // the maximum found, no triangle left can raise it (the same maximum, for
  // the work of the few long triangles; their samples are counted).
  struct Visit {
    double longestSq;
    uint32_t primitive;
    uint32_t first;  // index of the triangle's first corner
  };
  std::vector<Visit> visits;
  visits.reserve(triangles);
  for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    const Primitive& p = mesh.primitives[pi];
    const Attribute* pos = p.find("POSITION");
    const Attribute* nrm = p.find("NORMAL");
    if (p.mode != PrimitiveMode::Triangles || !pos || !nrm || pos->components != 3 || nrm->components != 3) continue;
    const size_t count = p.elementCount() / 3 * 3;
    for (size_t t = 0; t < count; t += 3) {
      double P[3][3];
      for (int c = 0; c < 3; ++c) {
        const uint32_t i = p.hasIndices ? p.indices[t + size_t(c)] : uint32_t(t + size_t(c));
        for (int k = 0; k < 3; ++k) P[c][k] = pos->data[3 * size_t(i) + size_t(k)];
      }
      double l = 0;
      for (int c = 0; c < 3; ++c) {
        double e[3];
        for (int k = 0; k < 3; ++k) e[k] = P[(c + 1) % 3][k] - P[c][k];
        l = std::max(l, dot3(e, e));
      }
      visits.push_back({l, uint32_t(pi), uint32_t(t)});
    }
  }
  // A heap, not a sort: most meshes stop after a few of their longest
  // triangles. Ties in mesh order, so the visits are in one order always.
  auto before = [](const Visit& a, const Visit& b) {
    return a.longestSq < b.longestSq ||
           (a.longestSq == b.longestSq && (a.primitive > b.primitive || (a.primitive == b.primitive && a.first > b.first)));
  };
  std::make_heap(visits.begin(), visits.end(), before);
  const size_t perTriangle = size_t(pointsFor(s)) * lights.size();
  for (auto end = visits.end(); end != visits.begin(); --end) {
    std::pop_heap(visits.begin(), end, before);
    const Visit visit = *(end - 1);
    if (std::sqrt(visit.longestSq) <= r.displacement) {
      r.samples += size_t(end - visits.begin()) * perTriangle;
      break;
    }
    const Primitive& p = mesh.primitives[visit.primitive];
    const Attribute* pos = p.find("POSITION");
    const Attribute* nrm = p.find("NORMAL");
    const size_t t = visit.first;
    {
      uint32_t idx[3];
      for (int c = 0; c < 3; ++c) idx[c] = p.hasIndices ? p.indices[t + size_t(c)] : uint32_t(t + size_t(c));
      double P[3][3], N[3][3];
      for (int c = 0; c < 3; ++c) {
        double len = 0;
        for (int k = 0; k < 3; ++k) {
          P[c][k] = pos->data[3 * size_t(idx[c]) + size_t(k)];
          N[c][k] = nrm->data[3 * size_t(idx[c]) + size_t(k)];
          len += N[c][k] * N[c][k];
        }
        len = std::sqrt(len);
        for (int k = 0; k < 3; ++k) N[c][k] = len > 0 ? N[c][k] / len : 0;
      }
      double e1[3], e2[3], e3[3];
      for (int k = 0; k < 3; ++k) e1[k] = P[1][k] - P[0][k], e2[k] = P[2][k] - P[0][k], e3[k] = P[2][k] - P[1][k];
      const double a11 = dot3(e1, e1), a12 = dot3(e1, e2), a22 = dot3(e2, e2);
      const double det = a11 * a22 - a12 * a12;
      const double longest = std::sqrt(std::max({a11, a22, dot3(e3, e3)}));
      if (!(det > 1e-24 * longest * longest * longest * longest)) {  // zero area: covers no pixel
        r.samples += perTriangle;
        continue;
      }
      // One normal at all three corners (a flat-shaded face): per pixel and
      // per vertex N·L agree everywhere up to rounding (below the 1e-9 that
      // counts), for every light.
      if (std::equal(&N[0][0], &N[0][0] + 3, &N[1][0]) && std::equal(&N[0][0], &N[0][0] + 3, &N[2][0])) {
        r.samples += perTriangle;
        continue;
      }
      // The shortest interpolated normal over the triangle: |sum b_i N_i| is
      // the distance from the origin to the triangle (N0, N1, N2).
      const double shortest = std::sqrt(triangleDistanceSq(glm::dvec3(0.0), glm::dvec3(N[0][0], N[0][1], N[0][2]),
                                                           glm::dvec3(N[1][0], N[1][1], N[1][2]),
                                                           glm::dvec3(N[2][0], N[2][1], N[2][2])));
      // The lattice's interpolated normals do not depend on the light: made
      // once per triangle, when the first light that needs them comes.
      struct LatticePoint {
        double b[3], n[3], len;
      };
      LatticePoint lattice[kMaxLatticePoints];
      int points = -1;  // not made yet
      auto makeLattice = [&] {
        points = 0;
        for (int i = 0; i <= s; ++i)
          for (int j = 0; i + j <= s; ++j) {
            const int k3 = s - i - j;
            if (i == s || j == s || k3 == s) continue;
            LatticePoint& q = lattice[points];
            q.b[0] = double(i) / s, q.b[1] = double(j) / s, q.b[2] = double(k3) / s;
            for (int k = 0; k < 3; ++k) q.n[k] = q.b[0] * N[0][k] + q.b[1] * N[1][k] + q.b[2] * N[2][k];
            q.len = std::sqrt(dot3(q.n, q.n));
            if (q.len > 1e-12) ++points;
          }
      };
      for (const Direction& L : lights) {
        double v[3];
        for (int c = 0; c < 3; ++c) v[c] = dot3(N[c], L.data());
        // Per-pixel N·L over the triangle lies in [lo, hi]: dot(n, L) is
        // between the corners' values and |n| between `shortest` and 1. A
        // light that keeps it 0.1 or more away from every threshold moves
        // no band boundary here: its lattice points are counted, not
        // evaluated (the same result, for a fraction of the work).
        if (shortest > 1e-6) {
          const double vmin = std::min({v[0], v[1], v[2]}), vmax = std::max({v[0], v[1], v[2]});
          const double lo = std::min(vmin, vmin / shortest), hi = std::max(vmax, vmax / shortest);
          bool near = false;
          for (double th : thresholds) near |= th >= lo - 0.1 && th <= hi + 0.1;
          if (!near) {
            r.samples += size_t(pointsFor(s));
            continue;
          }
        }
        // grad v in the triangle's plane: g = a e1 + b e2 with g.e1 = dv1, g.e2 = dv2.
        const double d1 = v[1] - v[0], d2 = v[2] - v[0];
        const double ga = (a22 * d1 - a12 * d2) / det, gb = (a11 * d2 - a12 * d1) / det;
        double g[3];
        for (int k = 0; k < 3; ++k) g[k] = ga * e1[k] + gb * e2[k];
        const double grad = std::sqrt(dot3(g, g));
        // At a lattice point f - v = dot(n, L) (1 / |n| - 1), so |f - v| is
        // at most 1 - |n| <= 1 - shortest: when even that displacement does
        // not pass the maximum so far, no point of this light can raise it
        // (smooth meshes, whose corner normals nearly agree, skip most
        // lights so). The slack covers the rounding of f and v.
        if (grad > 0) {
          const double most = std::min((1 - shortest + 1e-12) / grad, longest);
          if (most < r.displacement) {
            r.samples += size_t(pointsFor(s));
            continue;
          }
        }
        if (points < 0) makeLattice();
        for (int q = 0; q < points; ++q) {
          const LatticePoint& pt = lattice[q];
          const double f = dot3(pt.n, L.data()) / pt.len;
          const double vi = pt.b[0] * v[0] + pt.b[1] * v[1] + pt.b[2] * v[2];
          ++r.samples;
          bool nearBoundary = false;
          for (double th : thresholds) nearBoundary |= std::abs(f - th) <= 0.1;
          if (!nearBoundary) continue;
          const double diff = std::abs(f - vi);
          if (diff <= 1e-9) continue;  // equal up to rounding (e.g. all normals equal)
          const double disp = grad > 0 ? std::min(diff / grad, longest) : (diff > 0 ? longest : 0.0);
          r.displacement = std::max(r.displacement, disp);
        }
      }
    }
  }
  return r;
}

}  // namespace toonbake
