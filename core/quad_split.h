// Pure quads. splitIntoQuads: every polygon split into quads through its
// centre and its edge midpoints, the face split of one Catmull-Clark step
// without its smoothing (the parts remeshed from their own triangles use it).
// An n-gon becomes n quads, and the split mesh has V + E + F vertices: the
// original ones, one per edge and one per face. makePureQuads (the
// --quads-only output, below) changes only the faces it must and adds a few
// per cent of points. Both keep the topology (components, boundary loops,
// Euler characteristic), manifoldness and orientation of their input.
#pragma once

#include <vector>

#include "aabb_tree.h"
#include "mesh.h"
#include "quad_pairing.h"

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
  /// makePureQuads only: a triangle with a corner of at least this
  /// (radians) first goes back into the quad across its opposite side, as
  /// the pentagon it was cut from (a T-vertex: the end of a line). Over the
  /// 126 rows of the shared models (--quads-only, 1000-4000 vertices): see
  /// BENCHMARKS.md, session 25. π: never. Default 135°.
  double min_flat_corner = 2.356;
  /// makePureQuads only: odd faces up to this many even faces apart are
  /// first joined with the strip of faces between them and cut into quads
  /// along diagonals (joinOddPolygons), with no new point; midpoints join
  /// the rest. Over the 126 rows of the shared models (--quads-only,
  /// 1000-4000 vertices): anisotropically 4.3 % fewer irregular vertices and
  /// RMS 0.996 ×, uniformly the same within 1 % (BENCHMARKS.md, session 25).
  /// 0: midpoints only.
  int max_strip_faces = 4;
  /// The strip's quads' bounds: a corner up to 160°, since a triangle's
  /// corner beside a quad's makes about 150° (a polygon's own cut takes 143°).
  PolygonCutOptions strip_cut = {0.3, 2.8, 0.7};
};

/// The split mesh: positions are the input's, then one midpoint per edge
/// (in order of first use by the faces), then one centre per face; face f's
/// corner i becomes the quad (corner i, midpoint of side i, centre, midpoint
/// of side i - 1), in the input's face order and orientation.
/// Throws InvalidInputError for a face with fewer than 3 corners.
PolygonMesh splitIntoQuads(const PolygonMesh& mesh, const QuadSplitOptions& options = {});

/// Pure quads from a quad-dominant mesh at nearly its own vertex count (the
/// --quads-only output): only the faces with an odd number of corners change.
/// Their count is even on every closed part (the corners add up to twice the
/// edges), so they are joined in pairs by paths across the faces between
/// them, each path edge gets a midpoint, and every face then has an even
/// number of corners (a path's ends gain one, the faces it crosses two); an
/// odd face left over on a part with boundary takes a midpoint on a boundary
/// edge. Two triangles paired across their shared edge become one quad
/// instead where that quad is a good one (QuadPairingOptions' bounds). The
/// even polygons are cut into quads along diagonals between their corners
/// (cutPolygonsIntoQuads), and around a centre point where no diagonal is
/// good. New
/// points are placed on options.surface as in splitIntoQuads; a midpoint
/// that turns a triangle into a quad moves a quarter of the way towards the
/// triangle's third corner first, so that the quad is not flat at it.
/// `flags` (per face, or empty) is carried to the pieces. With flagged_only
/// only the flagged faces change (the repaired patches of a quad-dominant
/// result): odd faces are joined by paths across flagged faces only, and one
/// with no partner there stays as it is. Keeps the topology, manifoldness
/// and orientation of the input.
PolygonMesh makePureQuads(const PolygonMesh& mesh, std::vector<char>* flags = nullptr,
                          const QuadSplitOptions& options = {}, bool flagged_only = false);

/// The vertex count of makePureQuads(mesh, nullptr, options) (run without a
/// surface: placing the points changes no count): the input's vertices, the
/// midpoints and the centre points.
int pureQuadVertexCount(const PolygonMesh& mesh, const QuadSplitOptions& options = {});

}  // namespace aq
