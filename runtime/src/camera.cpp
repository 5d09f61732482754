// Default camera and camera path (declared in renderer.h): both derive from
// the drawn scene's world bounds only, so the same file gives the same views
// before and after baking (batching keeps the geometry where it was).
#include <cmath>

#include "glm_math.h"
#include "toonbake/renderer.h"

namespace toonbake::rt {
namespace {

bool sceneBounds(const BakedScene& scene, const std::vector<Mat4d>& world, glm::vec3& lo, glm::vec3& hi) {
  lo = glm::vec3(INFINITY);
  hi = glm::vec3(-INFINITY);
  bool any = false;
  for (int n : drawnNodes(scene)) {
    Vec3 a, b;
    if (!nodeLocalBounds(scene, n, a, b)) continue;
    growByTransformedBox(toGlm(world[size_t(n)]), toGlm(a), toGlm(b), lo, hi);
    any = true;
  }
  if (!any) lo = hi = glm::vec3(0);
  return any;
}

}  // namespace

Camera defaultCamera(const BakedScene& scene, const std::vector<Mat4d>& world, float aspect) {
  glm::vec3 lo, hi;
  sceneBounds(scene, world, lo, hi);
  const glm::vec3 centre = (lo + hi) / 2.0f;
  const float radius = std::fmax(0.5f * glm::length(hi - lo), 1e-3f);
  Camera c;
  const float halfFov = c.fovYDegrees * 0.5f * 3.14159265f / 180.0f;
  // The sphere fits the narrower of the two fields of view.
  const float halfFit = aspect >= 1 ? halfFov : std::atan(std::tan(halfFov) * aspect);
  const float distance = radius / std::sin(halfFit) * 1.02f;
  const glm::vec3 dir{0.48f, 0.6f, 0.64f};  // unit length
  c.target = fromGlm(centre);
  c.eye = fromGlm(centre + dir * distance);
  c.nearZ = std::fmax(distance - radius, 0.0f) * 0.9f;
  if (c.nearZ < distance * 1e-3f) c.nearZ = distance * 1e-3f;
  c.farZ = (distance + radius) * 1.1f;
  return c;
}

std::vector<Camera> cameraPath(const BakedScene& scene, const std::vector<Mat4d>& world, int count) {
  glm::vec3 lo, hi;
  sceneBounds(scene, world, lo, hi);
  const glm::vec3 centre{(lo.x + hi.x) / 2, lo.y + 1.6f, (lo.z + hi.z) / 2};
  const glm::vec3 size = hi - lo;
  std::vector<Camera> path;
  for (int i = 0; i < count; ++i) {
    const float a = 2.0f * 3.14159265f * float(i) / float(count > 0 ? count : 1);
    Camera c;
    c.eye = {centre.x + 0.35f * size.x * std::cos(a), centre.y, centre.z + 0.35f * size.z * std::sin(a)};
    c.target = fromGlm(centre);
    if (std::fabs(c.eye[0] - c.target[0]) + std::fabs(c.eye[2] - c.target[2]) < 1e-4f)
      c.target[2] -= 1;  // a flat scene
    c.nearZ = 0.05f;
    c.farZ = std::fmax(2.0f * glm::length(size), 10.0f);
    path.push_back(c);
  }
  return path;
}

}  // namespace toonbake::rt
