// Analytic cross fields and meshes for the parameterization / lines /
// extraction suites.
#pragma once

#include <cmath>
#include <functional>
#include <random>

#include "cross_field.h"
#include "extract.h"
#include "lines.h"
#include "mesh.h"
#include "pgp.h"
#include "topology.h"

namespace aq::test {

inline std::vector<Vec3> areaNormals(const TriangleMesh& m) {
  std::vector<Vec3> n(m.numVertices(), Vec3::Zero());
  for (const auto& t : m.triangles) {
    const Vec3 fn =
        (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
    for (int v : t) n[v] += fn;
  }
  for (Vec3& x : n) x = x.norm() > 0 ? x.normalized() : Vec3::UnitZ();
  return n;
}

/// Field d(p) projected on the tangent planes of the mesh's area normals; matchings computed.
inline CrossField analyticField(const TriangleMesh& m, const Topology& topo,
                                const std::function<Vec3(const Vec3& p, const Vec3& n)>& dir) {
  CrossField f;
  f.normals = areaNormals(m);
  f.directions.resize(m.numVertices());
  for (int v = 0; v < m.numVertices(); ++v) {
    const Vec3& n = f.normals[v];
    Vec3 d = dir(m.positions[v], n);
    d -= d.dot(n) * n;
    f.directions[v] = d.normalized();
  }
  f.alignment.assign(m.numVertices(), 1.0);
  computeMatchingsAndSingularities(m, topo, &f);
  return f;
}

/// Torus (axis z): direction along the parallels.
inline CrossField torusField(const TriangleMesh& m, const Topology& topo) {
  return analyticField(m, topo,
                       [](const Vec3& p, const Vec3&) { return Vec3(-p.y(), p.x(), 0.0); });
}

/// Sphere-like surfaces: the axis of x, y, z least aligned with the normal
/// (a cube-like cross field with 8 singularities of index +1/4).
inline CrossField cubeField(const TriangleMesh& m, const Topology& topo) {
  return analyticField(m, topo, [](const Vec3&, const Vec3& n) {
    int best = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(n[a]) < std::abs(n[best])) best = a;
    return Vec3(Vec3::Unit(best));
  });
}

/// Torus with a random diagonal per grid quad and jittered vertices (irregular valences and
/// shapes).
inline TriangleMesh irregularTorus(double R, double r, int nu, int nv, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jit(-0.25, 0.25);
  std::bernoulli_distribution coin(0.5);
  TriangleMesh m;
  const double pi2 = 2 * M_PI;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = pi2 * (i + jit(rng)) / nu, v = pi2 * (j + jit(rng)) / nv;
      m.positions.emplace_back((R + r * std::cos(v)) * std::cos(u),
                               (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  auto id = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (coin(rng)) {
        m.triangles.push_back({a, b, c});
        m.triangles.push_back({a, c, d});
      } else {
        m.triangles.push_back({a, b, d});
        m.triangles.push_back({b, c, d});
      }
    }
  return m;
}

/// Field → PGP (frequency multiplied, refined only when very coarse) → lines
/// → extraction, as the pipeline's dense stage runs it.
struct QuadRun {
  Parameterization param;
  LineGraph graph;
  Extraction extraction;
  PolygonMeshCheck check;
  int multiplier = 1;
  int refinement_levels = 0;
};

inline QuadRun runQuad(const TriangleMesh& mesh, const CrossField& field, double spacing) {
  QuadRun run;
  const Topology topo(mesh);
  DenseLineBuilder builder(mesh, topo, field);
  DenseLines dense = builder.build(spacing);
  run.param = std::move(dense.param);
  run.graph = std::move(dense.graph);
  run.multiplier = dense.frequency_multiplier;
  run.refinement_levels = dense.refinement_levels;
  run.extraction = extractMesh(run.graph);
  run.check = checkPolygonMesh(run.extraction.mesh);
  return run;
}

inline double quadFraction(const PolygonMesh& m) {
  int q = 0;
  for (int f = 0; f < m.numFaces(); ++f) q += m.faceSize(f) == 4;
  return m.numFaces() ? static_cast<double>(q) / m.numFaces() : 0.0;
}

/// Interior vertices whose valence is not 4.
inline int irregularVertices(const PolygonMesh& m) {
  std::vector<int> valence(m.numVertices(), 0);
  for (int f = 0; f < m.numFaces(); ++f)
    for (int i = 0; i < m.faceSize(f); ++i) ++valence[m.face(f)[i]];
  int bad = 0;
  for (int v : valence) bad += v != 4;
  return bad;
}

}  // namespace aq::test
