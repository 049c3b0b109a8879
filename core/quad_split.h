// Pure-quad output (the --quads-only option): every polygon split into quads
// through its centre and its edge midpoints, the face split of one
// Catmull-Clark step without its smoothing. An n-gon becomes n quads, so
// triangles and pentagons of a quad-dominant mesh become quads too, and the
// split mesh has V + E + F vertices: the original ones, one per edge and one
// per face. The split keeps the topology (components, boundary loops, Euler
// characteristic), manifoldness and orientation of its input.
#pragma once

#include "aabb_tree.h"
#include "mesh.h"

namespace aq {

struct QuadSplitOptions {
  /// The surface the new points (edge midpoints and face centres) are placed
  /// on: each moves to its closest point there. nullptr: they stay at the
  /// averages of their corners.
  const TriangleMesh* surface = nullptr;
  /// A tree over `surface`, built here when not given.
  const AabbTree* surface_tree = nullptr;
  /// A new point moves only when its closest surface point lies within this
  /// many times the local edge length and faces the same way as the polygon
  /// (elsewhere it would jump to another sheet of a thin part).
  double max_move = 0.5;
  /// Smoothing rounds of the new interior points after they are placed: each
  /// moves halfway to the mean of its neighbours in the split mesh (the
  /// Catmull-Clark averages) and back onto the surface. Coarse polygons of
  /// uneven shape split into sub-quads of uneven size; this evens them out
  /// (spot at 2000 vertices: RMS 0.00210 -> 0.00173). The input's vertices
  /// and the midpoints of boundary edges stay where they are. Only with a surface.
  int smoothing_rounds = 3;
};

/// The split mesh: positions are the input's, then one midpoint per edge
/// (in order of first use by the faces), then one centre per face; face f's
/// corner i becomes the quad (corner i, midpoint of side i, centre, midpoint
/// of side i - 1), in the input's face order and orientation.
/// Throws InvalidInputError for a face with fewer than 3 corners.
PolygonMesh splitIntoQuads(const PolygonMesh& mesh, const QuadSplitOptions& options = {});

/// The vertex count of splitIntoQuads(mesh) without building it: V + E + F.
int quadSplitVertexCount(const PolygonMesh& mesh);

}  // namespace aq
