// Pairs the triangles of a patch into quads where two triangles across an
// edge make a good one (nearly flat, corners near right angles): the repaired
// cells (cell_repair.h) and the parts smaller than the spacing come as
// triangles, and two of them across a short diagonal are one cell of the
// output's size. Greedy by quality; a triangle with no good partner stays.
#pragma once

#include <array>
#include <vector>

#include "mesh.h"

namespace aq {

struct QuadPairingOptions {
  double max_fold = 1.0;    // largest angle between the triangles' normals (radians); default ~57°
  double max_corner = 2.8;  // largest corner angle (radians; near π a triangle); default ~160°
  double min_corner = 0.25;  // smallest corner angle (radians); default ~14°
};

/// Faces (quads and the triangles left) over the same vertices, oriented
/// like the triangles. Only edges with a triangle on each side are removed,
/// so the border of the patch stays as it is.
std::vector<std::vector<int>> pairTrianglesIntoQuads(
    const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
    const QuadPairingOptions& options = {});

struct PolygonCutOptions {
  double min_corner = 0.5;  // smallest corner angle of a quad cut off (radians); default ~29°
  double max_corner = 2.5;  // largest (radians); default ~143°
  double max_fold = 0.7;    // largest angle between the cut quad's halves' normals; default 40°
};

/// Cuts every face with more than four corners into quads (and one triangle
/// where the count is odd) along diagonals between its own corners, where
/// the quads come out convex and not too skewed: a pentagon whose side
/// carries a T-vertex (a line that ended at its neighbour) is a quad and a
/// triangle. No vertex is added; a diagonal that is already an edge of the
/// mesh is never used. A polygon neither cuts (not star-shaped, or wrapped
/// around a thin part) is split along diagonals until no piece has more than
/// four corners, unless it is flagged. `flags` (per face, or empty) is
/// carried to the pieces. Returns the number of faces cut.
int cutPolygonsIntoQuads(PolygonMesh* mesh, std::vector<char>* flags = nullptr,
                         const PolygonCutOptions& options = {});

/// Joins pairs of faces with an odd number of corners where their union
/// cuts entirely into good quads (the cut's bounds in `options`), and
/// replaces each such pair by those quads: a pentagon and a triangle beside
/// it (a line ending next to a hole) become two quads instead of a quad and
/// two triangles. With max_between > 0 the two may also be up to that many
/// even faces apart, joined with the strip of faces between them (two
/// triangles with a quad between them: a hexagon, two quads). The fewest
/// faces changed first, then the best-shaped; faces with other flags never
/// join; no vertex is added. Returns the number of pairs joined.
int joinOddPolygons(PolygonMesh* mesh, std::vector<char>* flags = nullptr,
                    const PolygonCutOptions& options = {}, int max_between = 0);

}  // namespace aq
