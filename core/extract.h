// Extraction of the quad-dominant mesh from the line graph (paper §II, last
// step): vertices are the graph nodes where kept lines cross or meet the
// boundary, edges the line pieces between them, faces the cells, traced by
// walking arcs and turning at every node to the next arc in the
// counter-clockwise order of the tangent plane (LineNode::around), so the
// faces have the orientation of the input.
//
// Dangling pieces (lines ending in singular faces, or beyond their last
// crossing after elimination) are pruned so that every face closes; nodes
// where only one line passes straight through are dropped from the faces;
// 1- and 2-gons collapse into edges (which keeps the Euler characteristic).
#pragma once

#include <vector>

#include "lines.h"
#include "mesh.h"
#include "topology.h"

namespace aq {

struct ExtractOptions {
  bool keep_boundary_nodes =
      false;  // keep boundary hits of removed lines as vertices; default false
};

struct Extraction {
  PolygonMesh mesh;
  std::vector<int> vertex_node;  // graph node of each output vertex
  int pruned_arcs = 0;           // dangling arcs removed
  int collapsed_faces = 0;       // 1- and 2-gons merged into edges
  int boundary_cycles = 0;       // traced cycles that run outside a boundary (not faces)
};

/// Extracts the mesh of the lines with keep[l] != 0 (boundary lines are always
/// kept; an empty mask keeps every line). Throws InvalidInputError when the
/// mask size does not match.
Extraction extractMesh(const LineGraph& graph, const std::vector<char>& keep = {},
                       const ExtractOptions& options = {});

/// Per connected component of the input, checks that the extracted faces on
/// it (located through the nodes' faces) form a valid mesh with the
/// component's Euler characteristic and boundary loops; a component that
/// fails (e.g. too small for the spacing: no lines cross it, or a hole that
/// no line reaches) is replaced by its input triangles, so the result always
/// has the input's topology. The graph was traced on `mesh` midpoint-
/// subdivided `levels` times (refineForSpacing: face f of level k+1 lies in
/// face f / 4 of level k); replaced components get `mesh`'s own triangles.
/// Returns the number of replaced components.
int replaceFailedComponents(const TriangleMesh& mesh, const Topology& topology,
                            const LineGraph& graph, int levels, Extraction* extraction);

/// An extraction offered to composeComponents.
struct ComponentSource {
  const LineGraph* graph = nullptr;
  const Extraction* extraction = nullptr;  // extractMesh of *graph, unchanged
  int levels = 0;                          // subdivision levels of the mesh *graph lies on
};

/// The same check per component over several extractions (of different
/// spacings, say): every component takes its faces from the first source
/// that is valid on it, and its input triangles where none is. *result's
/// vertex_node holds nodes of the first source's graph (-1 elsewhere);
/// source_of, when given, gets each component's source (-1: triangles).
/// Returns the number of components left as triangles.
int composeComponents(const TriangleMesh& mesh, const Topology& topology,
                      const std::vector<ComponentSource>& sources, Extraction* result,
                      std::vector<int>* source_of = nullptr);

}  // namespace aq
