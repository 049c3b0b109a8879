// Collapses the output's edges much shorter than its spacing where that
// turns odd faces into quads. A line that ends on a boundary just beside a
// corner of it, or two line ends on either side of a slit narrower than the
// spacing, leave an edge of a fraction of a cell: the faces on it are a
// pentagon with one tiny side, or a sliver triangle. Merging the edge's two
// vertices makes the pentagon a quad and removes the triangle (Hoppe et al.
// 1993; the link condition of Dey et al. 1999, for polygons).
#pragma once

#include <vector>

#include "mesh.h"

namespace aq {

struct ShortEdgeOptions {
  double max_length = 0.0;  // collapse only edges shorter than this (mesh units); 0 = none
  double min_cosine = 0.2;  // a face's normal may turn by at most acos of this; default ~78°
  // The moved vertex may lie at most this far from the faces that replace
  // it (mesh units); 0 = a tenth of max_length.
  double max_deviation = 0.0;
  int max_passes = 8;  // rounds of independent collapses; default 8
};

/// Merges the two vertices of edges shorter than options.max_length,
/// shortest first, when that brings the faces on the edge closer to quads
/// (Σ |corners − 4| falls: a pentagon loses its short side, a triangle on it
/// disappears, a hexagon becomes a pentagon; a quad beside a pentagon stops
/// it). Only collapses that keep the mesh a manifold
/// with the same components, Euler characteristic and boundary loops are
/// made: the polygons' link condition (the two vertices share no neighbour
/// but the third corners of triangles on the edge, and no face holds both
/// apart), no border pinched (two border vertices merge only along a border
/// edge, and every loop keeps three vertices), no face turned over.
/// The survivor is the vertex on the border, or the sharper corner of it;
/// `pinned` vertices (per vertex, or empty) never move. `flags` (per face,
/// or empty) stay with their faces. Vertices left unused are removed;
/// `vertex_map` (if given) receives each old vertex's new index, or -1.
/// Returns the number of edges collapsed.
int collapseShortEdges(PolygonMesh* mesh, std::vector<char>* flags, const ShortEdgeOptions& options,
                       const std::vector<char>& pinned = {},
                       std::vector<int>* vertex_map = nullptr);

}  // namespace aq
