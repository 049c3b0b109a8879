// Principal curvatures and directions per vertex from 1-ring estimates, after
// Rusinkiewicz, "Estimating Curvatures and Their Derivatives on Triangle
// Meshes" (3DPVT 2004), as the paper's §II prescribes (smallest neighbourhood,
// per-face second fundamental forms averaged to vertices with mixed-area
// (Voronoi) weights).
#pragma once

#include <vector>

#include "mesh.h"
#include "topology.h"

namespace aq {

struct CurvatureOptions {
  // (fields added by the implementation, each with a commented default)
};

struct PrincipalCurvature {
  std::vector<Vec3> normals;  // unit vertex normals (outward for a consistently oriented mesh)
  std::vector<double> k1;     // maximum principal curvature (k1 >= k2), signed: > 0 convex
  std::vector<double> k2;     // minimum principal curvature
  std::vector<Vec3> d1;       // unit tangent direction of k1
  std::vector<Vec3> d2;       // unit tangent direction of k2 (= normal x d1)
};

/// Curvature of every vertex; isolated vertices get zero curvature and an
/// arbitrary tangent frame. Lengths are those of `mesh` (curvature scales as 1/length).
PrincipalCurvature computeCurvature(const TriangleMesh& mesh, const Topology& topology,
                                    const CurvatureOptions& options = {});

}  // namespace aq
