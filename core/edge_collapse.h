// Topology-preserving coarsening of a triangle patch by edge collapses: the
// repaired cells (cell_repair.h) arrive as the working mesh's triangles cut
// along the lines, far finer than the output, and parts smaller than the
// spacing as their input triangles; both are coarsened to about the output's
// edge length.
//
// A collapse moves one vertex onto a neighbour. It is done only when it keeps
// the surface a manifold with the same topology (the link condition: the two
// vertices' common neighbours are exactly the corners opposite their edge,
// and a vertex on the border moves only along the border) and no triangle
// turns over or degenerates; pinned vertices never move. Shortest edges go
// first (Hoppe et al. 1993; Dey et al. 1999 for the link condition).
#pragma once

#include <array>
#include <limits>
#include <vector>

#include "mesh.h"

namespace aq {

class CollapsibleMesh {
 public:
  CollapsibleMesh(std::vector<Vec3> positions, const std::vector<std::array<int, 3>>& triangles);

  /// The vertex a vertex went into (itself while it exists).
  int resolve(int v) const;
  /// Moves u onto v along their edge when the link condition holds and no
  /// triangle turns over (its normal may turn by at most the angle whose
  /// cosine is min_cosine); `border_only`: only along an edge with one triangle.
  /// With max_deviation finite, also only when u's position stays within
  /// max_deviation of the triangles that take its place, less the deviation
  /// of the points that went into u before (summed along the way). Later
  /// collapses beside them are not checked against them, so it bounds each
  /// step, not the end (1.35x it on a needle in a flat square, tests).
  bool collapse(int u, int v, bool border_only = false, double min_cosine = 0.2,
                double max_deviation = std::numeric_limits<double>::infinity());
  /// Collapses edges shorter than target_edge, shortest first, moving only
  /// vertices that are not pinned (pinned: per vertex, or empty), and each
  /// only as far from the surface as max_deviation allows (a spike or a thin
  /// fin keeps its tip).
  void coarsen(double target_edge, const std::vector<char>& pinned,
               double max_deviation = std::numeric_limits<double>::infinity());
  /// The surviving triangles over the original vertex ids (resolved).
  std::vector<std::array<int, 3>> triangles() const;
  const std::vector<Vec3>& positions() const { return positions_; }

 private:
  /// v's living triangles, sorted.
  void around(int v, std::vector<int>* ring) const;
  /// Of v's triangles `ring` (around(v)): how many hold u; whether an edge at v has one.
  int edgeTriangles(const std::vector<int>& ring, int u) const;
  bool onBorder(int v, const std::vector<int>& ring) const;
  /// The distinct corners of the triangles `ring`, sorted.
  void cornersOf(const std::vector<int>& ring, std::vector<int>* corners) const;

  std::vector<Vec3> positions_;
  std::vector<std::array<int, 3>> tris_;
  std::vector<char> alive_;
  std::vector<double> deviation_;  // per vertex: how far the points it took in may lie off it
  std::vector<std::vector<int>> incident_;
  mutable std::vector<int> merged_;  // path-compressed by resolve()
  // Scratch of collapse() (no allocation per try).
  mutable std::vector<int> ring_u_, ring_v_, ring_w_, corners_u_, corners_v_, held_;
};

}  // namespace aq
