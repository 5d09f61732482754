// Default camera and camera path (declared in renderer.h): both derive from
// the drawn scene's world bounds only, so the same file gives the same views
// before and after baking (batching keeps the geometry where it was).
#include <cmath>

#include "toonbake/renderer.h"

namespace toonbake::rt {
namespace {

bool sceneBounds(const BakedScene& scene, const std::vector<Mat4d>& world, Vec3& lo, Vec3& hi) {
  lo = {INFINITY, INFINITY, INFINITY};
  hi = {-INFINITY, -INFINITY, -INFINITY};
  bool any = false;
  for (int n : drawnNodes(scene)) {
    Vec3 a, b;
    if (!nodeLocalBounds(scene, n, a, b)) continue;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p = transformPoint(world[size_t(n)], {corner & 1 ? b[0] : a[0], corner & 2 ? b[1] : a[1], corner & 4 ? b[2] : a[2]});
      for (size_t c = 0; c < 3; ++c) {
        lo[c] = std::fmin(lo[c], p[c]);
        hi[c] = std::fmax(hi[c], p[c]);
      }
    }
    any = true;
  }
  if (!any) lo = hi = {0, 0, 0};
  return any;
}

}  // namespace

Camera defaultCamera(const BakedScene& scene, const std::vector<Mat4d>& world, float aspect) {
  Vec3 lo, hi;
  sceneBounds(scene, world, lo, hi);
  const Vec3 centre{(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
  const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
  const float radius = std::fmax(0.5f * std::sqrt(dx * dx + dy * dy + dz * dz), 1e-3f);
  Camera c;
  const float halfFov = c.fovYDegrees * 0.5f * 3.14159265f / 180.0f;
  // The sphere fits the narrower of the two fields of view.
  const float halfFit = aspect >= 1 ? halfFov : std::atan(std::tan(halfFov) * aspect);
  const float distance = radius / std::sin(halfFit) * 1.02f;
  const Vec3 dir{0.48f, 0.6f, 0.64f};  // unit length
  c.target = centre;
  c.eye = {centre[0] + dir[0] * distance, centre[1] + dir[1] * distance, centre[2] + dir[2] * distance};
  c.nearZ = std::fmax(distance - radius, 0.0f) * 0.9f;
  if (c.nearZ < distance * 1e-3f) c.nearZ = distance * 1e-3f;
  c.farZ = (distance + radius) * 1.1f;
  return c;
}

std::vector<Camera> cameraPath(const BakedScene& scene, const std::vector<Mat4d>& world, int count) {
  Vec3 lo, hi;
  sceneBounds(scene, world, lo, hi);
  const Vec3 centre{(lo[0] + hi[0]) / 2, lo[1] + 1.6f, (lo[2] + hi[2]) / 2};
  const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
  std::vector<Camera> path;
  for (int i = 0; i < count; ++i) {
    const float a = 2.0f * 3.14159265f * float(i) / float(count > 0 ? count : 1);
    Camera c;
    c.eye = {centre[0] + 0.35f * dx * std::cos(a), centre[1], centre[2] + 0.35f * dz * std::sin(a)};
    c.target = centre;
    if (std::fabs(c.eye[0] - c.target[0]) + std::fabs(c.eye[2] - c.target[2]) < 1e-4f) c.target[2] -= 1;  // a flat scene
    c.nearZ = 0.05f;
    c.farZ = std::fmax(2.0f * std::sqrt(dx * dx + dy * dy + dz * dz), 10.0f);
    path.push_back(c);
  }
  return path;
}

}  // namespace toonbake::rt
