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
  double max_fold = 0.7;         // largest angle between the two triangles' normals (radians); default 40°
  double max_corner = 2.6;       // largest corner angle of the quad (radians; near π it is a triangle); default 150°
  double min_corner = 0.35;      // smallest corner angle (radians); default 20°
};

/// Faces (quads and the triangles left) over the same vertices, oriented
/// like the triangles. Only edges with a triangle on each side are removed,
/// so the border of the patch stays as it is.
std::vector<std::vector<int>> pairTrianglesIntoQuads(const std::vector<Vec3>& positions,
                                                     const std::vector<std::array<int, 3>>& triangles,
                                                     const QuadPairingOptions& options = {});

}  // namespace aq
