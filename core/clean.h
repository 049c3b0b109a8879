// The `clean` stage: turns a triangle soup into a welded, manifold,
// consistently oriented triangle mesh and reports every repair.
#pragma once

#include "mesh.h"
#include "topology.h"

namespace aq {

struct CleanOptions {
  /// Vertices closer than this (relative to the bounding-box diagonal) are welded.
  double weld_tolerance = 1e-7;
  /// Faces with area below this (relative to diagonal²) are dropped as degenerate.
  double min_area = 1e-14;
};

struct RepairReport {
  int welded_vertices = 0;             // vertices merged into another
  int degenerate_faces = 0;            // repeated corner or zero area, dropped
  int duplicate_faces = 0;             // same corners as an earlier face, dropped
  int nonmanifold_edges = 0;           // edges with > 2 faces, split apart
  int nonmanifold_faces_dropped = 0;   // faces that could not be kept manifold
  int split_vertices = 0;              // extra vertex copies made to split fans
  int flipped_faces = 0;               // faces reoriented for consistency
  int unreferenced_vertices = 0;       // vertices used by no face, removed
  int components = 0;                  // connected components of the result
  int boundary_loops = 0;              // boundary loops of the result
};

/// Repairs `mesh`. Throws InvalidInputError if nothing survives. The
/// result's topology is built to check it; `topology` receives it when given.
TriangleMesh clean(const TriangleMesh& soup, RepairReport* report = nullptr,
                   const CleanOptions& options = {}, Topology* topology = nullptr);

}  // namespace aq
