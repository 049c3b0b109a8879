// The working mesh: the input refined until it resolves the dense line
// spacing everywhere (DESIGN.md: "the mesh must resolve the period").
//
// CAD tessellations are long slivers (a flat face may be two triangles, a
// bolt hole a fan of needles) and scans are fine but uneven, so a uniform
// subdivision either leaves the long edges long or multiplies the fine
// regions for nothing. Here only the edges longer than `max_edge` are split,
// by conforming longest-edge bisection (Rivara 1984: a triangle with a marked
// edge always bisects its longest edge first, so the shapes stay bounded and
// no T-junction is left). Every new vertex is the midpoint of an edge of the
// mesh it was split from, so the working mesh lies exactly on the input
// surface (no change of shape) and every working face lies inside one input
// face (`face_origin`, the map back for metrics, components and display).
#pragma once

#include <vector>

#include "mesh.h"
#include "topology.h"

namespace aq {

struct WorkingMeshOptions {
  double max_edge = 0.0;   // split every edge longer than this (mesh units); 0 = no split
  int max_faces = 400000;  // stop splitting before the mesh would exceed this; default 400k
};

struct WorkingMesh {
  TriangleMesh mesh;             // manifold and oriented like the input
  std::vector<int> face_origin;  // input face that contains each face
  // Per halfedge 3f + k: the input edge (its topology's index) the halfedge
  // lies on, -1 inside an input face. A flip between two coplanar input
  // faces makes faces that straddle both, so the origins of an edge's two
  // faces need not be the input faces beside it: this map is exact.
  std::vector<int> input_edge;
  bool resolved = true;          // every edge is at most max_edge (false: stopped at max_faces)
  double longest_edge = 0.0;     // longest edge after refinement
};

/// Splits the edges of a clean (manifold, oriented) mesh that are longer than
/// options.max_edge. The topology of the input is kept: components, Euler
/// characteristic, boundary loops. Throws InvalidInputError when the topology
/// does not belong to the mesh or max_edge is negative.
WorkingMesh refineLongEdges(const TriangleMesh& mesh, const Topology& topology,
                            const WorkingMeshOptions& options = {});

}  // namespace aq
