// A smooth 4-direction (cross) field aligned with the principal curvature
// directions where the surface is anisotropic and extrapolated smoothly
// elsewhere (paper §II; globally smoothest field with alignment weights in the
// style of Knöppel et al., "Globally Optimal Direction Fields", 2013).
#pragma once

#include <vector>

#include "curvature.h"
#include "mesh.h"
#include "topology.h"

namespace aq {

struct CrossFieldOptions {
  // (fields added by the implementation, each with a commented default)
};

struct FieldSingularity {
  int face = -1;          // triangle that holds the singularity
  int index_quarters = 0; // index in quarter turns: +1 = +1/4, -1 = -1/4, +2 = +1/2 ...
  double index() const { return index_quarters / 4.0; }
};

/// Conventions (the parameterization relies on them):
/// * normals[v]: unit vertex normal; directions[v]: a unit tangent vector at v,
///   one branch of the cross {d, n×d, -d, -n×d}. Where the surface is
///   anisotropic d follows the maximum-curvature direction d1 (or d2 — any
///   branch); the parameterization uses d for ∇θ and n×d for ∇φ.
/// * matching[h] for halfedge h from vertex i to vertex j: the integer
///   r in {0,1,2,3} such that the branch rotate(directions[j], r·90° about
///   normals[j]) is the one closest to directions[i] transported along the
///   edge to j. matching[twin(h)] == (4 - matching[h]) % 4.
/// * singularities: the faces around which the matched cross does not close;
///   on a closed surface the indices sum to the Euler characteristic.
struct CrossField {
  std::vector<Vec3> normals;
  std::vector<Vec3> directions;
  std::vector<double> alignment;  // per vertex weight used for alignment (0 = free, extrapolated)
  std::vector<int> matching;      // per halfedge
  std::vector<FieldSingularity> singularities;
};

CrossField computeCrossField(const TriangleMesh& mesh, const Topology& topology,
                             const PrincipalCurvature& curvature, const CrossFieldOptions& options = {});

}  // namespace aq
