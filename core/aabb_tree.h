// Bounding-volume hierarchy (axis-aligned boxes) over the triangles of a mesh
// for exact closest-point queries. Used by the quality metrics (two-sided
// distance, edge alignment; DESIGN.md §4) and by anything that needs to project
// points back onto the input surface. Built once, queried many times: nodes
// live in one flat array in depth-first order, queries traverse with a fixed
// stack and allocate nothing.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "mesh.h"

namespace aq {

/// Closest point on triangle (a, b, c) to p (Ericson, "Real-Time Collision
/// Detection", §5.1.5), exact up to rounding, also for degenerate triangles.
/// Writes the barycentric coordinates of the result to `bary` when non-null.
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                            Vec3* bary = nullptr);

struct AabbTreeOptions {
  int leaf_size = 4;  // maximum triangles per leaf (small leaves: fewer exact tests per query)
};

/// Result of a closest-point query.
struct ClosestPoint {
  Vec3 point = Vec3::Zero();        // closest point on the mesh
  Vec3 barycentric = Vec3::Zero();  // of `point` in triangle `face` (corners in mesh order)
  int face = -1;                    // index into mesh.triangles; -1 when the tree is empty
  double squared_distance = std::numeric_limits<double>::infinity();
  double distance() const;
};

class AabbTree {
 public:
  AabbTree() = default;
  /// Builds the tree (Morton-order spatial splits, boxes bottom-up).
  /// Throws InvalidInputError for out-of-range indices or non-finite positions.
  explicit AabbTree(const TriangleMesh& mesh, const AabbTreeOptions& options = {});

  bool empty() const { return tris_.empty(); }
  int numTriangles() const { return static_cast<int>(tris_.size()); }
  int numNodes() const { return static_cast<int>(nodes_.size()); }

  /// Closest point of the mesh to p (exact: same answer as testing every face).
  /// `hint_face` (a face index of the mesh, or -1) seeds the search radius with
  /// that face's distance; passing the previous answer for coherent queries is
  /// safe but, the nearer child being visited first anyway, gains little.
  ClosestPoint closestPoint(const Vec3& p, int hint_face = -1) const;

 private:
  struct Node {
    float lo[3], hi[3];  // box, rounded outward so float storage never shrinks it
    int start = 0;       // leaf: first triangle; inner: index of the second child
    int count = 0;       // leaf: number of triangles; inner: 0 (first child is this + 1)
  };
  struct Tri {
    Vec3 a, b, c;
  };
  struct Prim {  // a triangle while building: its box
    float lo[3], hi[3];
    int face;
  };
  int build(const std::vector<Prim>& prims, const std::vector<uint32_t>& code, int begin, int end,
            int leaf_size);
  double testTriangle(int t, const Vec3& p, ClosestPoint& best) const;

  std::vector<Node> nodes_;
  std::vector<Tri> tris_;  // triangle corners in tree order
  std::vector<int> face_;  // tree order -> mesh face
  std::vector<int> slot_;  // mesh face -> tree order
};

}  // namespace aq
