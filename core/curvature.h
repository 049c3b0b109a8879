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
  // Passes of 1-ring averaging of the per-vertex tensors (area weighted) after
  // the estimate; 0 keeps the paper's smallest neighbourhood. Helps on noisy scans.
  int smoothing_iterations = 0;  // default 0
};

struct PrincipalCurvature {
  std::vector<Vec3> normals;  // unit vertex normals (outward for a consistently oriented mesh)
  std::vector<double> k1;     // maximum principal curvature (k1 >= k2), signed: > 0 convex
  std::vector<double> k2;     // minimum principal curvature
  std::vector<Vec3> d1;       // unit tangent direction of k1
  std::vector<Vec3> d2;       // unit tangent direction of k2 (= normal x d1)
  std::vector<double> areas;  // mixed (Voronoi) area of each vertex, the averaging weights
};

/// Unit vertex normals with Max's weights (face normal × sin of the corner
/// angle / product of the corner's edge lengths; exact on a sphere), as
/// Rusinkiewicz uses; isolated vertices get +z.
std::vector<Vec3> vertexNormals(const TriangleMesh& mesh);

/// Curvature of every vertex; isolated vertices get zero curvature and an
/// arbitrary tangent frame. Lengths are those of `mesh` (curvature scales as 1/length).
PrincipalCurvature computeCurvature(const TriangleMesh& mesh, const Topology& topology,
                                    const CurvatureOptions& options = {});

}  // namespace aq
