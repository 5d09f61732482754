#include "mesh/lod_simplify_openmesh.h"

#include <map>

#include <OpenMesh/Core/System/omstream.hh>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalDeviationT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

namespace toonbake {

namespace {
struct Traits : OpenMesh::DefaultTraits {
  // Double positions: the quadrics are accumulated in double anyway.
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<Traits>;
}  // namespace

OpenMeshSimplified simplifyWithOpenMesh(const TriangleSoup& in, size_t targetTriangles, double maxNormalDeviationDeg) {
  OpenMeshSimplified r;
  omerr().disable();  // one line per refused face otherwise; they are counted instead
  OmMesh m;
  std::map<std::array<float, 3>, OmMesh::VertexHandle> welded;
  std::vector<OmMesh::VertexHandle> handle(in.positions.size() / 3);
  for (size_t v = 0; v < handle.size(); ++v) {
    const std::array<float, 3> p = {in.positions[3 * v], in.positions[3 * v + 1], in.positions[3 * v + 2]};
    auto [it, inserted] = welded.try_emplace(p);
    if (inserted) it->second = m.add_vertex(OmMesh::Point(p[0], p[1], p[2]));
    handle[v] = it->second;
  }
  for (size_t t = 0; t + 2 < in.indices.size(); t += 3) {
    const OmMesh::VertexHandle a = handle[in.indices[t]], b = handle[in.indices[t + 1]], c = handle[in.indices[t + 2]];
    if (a == b || b == c || a == c || !m.add_face(a, b, c).is_valid()) ++r.facesRefused;
  }
  m.request_face_normals();
  m.update_face_normals();
  OpenMesh::Decimater::DecimaterT<OmMesh> decimater(m);
  OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle quadric;
  OpenMesh::Decimater::ModNormalFlippingT<OmMesh>::Handle flipping;
  OpenMesh::Decimater::ModNormalDeviationT<OmMesh>::Handle deviation;
  decimater.add(quadric);
  decimater.module(quadric).unset_max_err();  // priority only
  decimater.add(flipping);
  if (maxNormalDeviationDeg > 0) {
    decimater.add(deviation);
    decimater.module(deviation).set_normal_deviation(maxNormalDeviationDeg);
  }
  decimater.initialize();
  decimater.decimate_to_faces(0, targetTriangles);
  m.garbage_collection();
  r.soup.positions.reserve(m.n_vertices() * 3);
  for (const auto v : m.vertices()) {
    const OmMesh::Point& p = m.point(v);
    r.soup.positions.insert(r.soup.positions.end(), {float(p[0]), float(p[1]), float(p[2])});
  }
  for (const auto f : m.faces())
    for (const auto v : m.fv_range(f)) r.soup.indices.push_back(uint32_t(v.idx()));
  return r;
}

}  // namespace toonbake
