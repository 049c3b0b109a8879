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

#include <map>
#include <vector>

#include "lines.h"
#include "mesh.h"
#include "topology.h"

namespace aq {

struct ExtractOptions {
  bool keep_boundary_nodes =
      false;  // keep boundary hits of removed lines as vertices; default false
  bool record_cells = false;  // fill Extraction::cells (what repairCells needs); default false
};

/// A piece of a kept line between two consecutive active nodes (nodes whose
/// lines are all kept): lines.nodes[from_index] → lines.nodes[to_index]
/// (cyclic on closed lines). Half-arc 2a runs along the line, 2a + 1 against.
struct CellArc {
  int line = -1;
  int from_index = -1, to_index = -1;  // positions in graph.lines[line].nodes
  int from = -1, to = -1;              // node ids
  bool alive = true;                   // false: pruned as a dangling piece
};

/// The traced cycles of an extraction, for the local repair (cell_repair.h).
struct CellComplex {
  std::vector<CellArc> arcs;
  std::vector<int> cycle_start{0};  // cycle c: half-arcs cycle_arcs[cycle_start[c] .. [c + 1])
  std::vector<int> cycle_arcs;
  std::vector<int> cycle_face;       // output face of each cycle; -1 exterior, -2 collapsed
  std::vector<int> half_arc_cycle;   // per half-arc: its cycle, -1 when pruned
  // Per line l and node index i (at line_start[l] + i): the arc that covers
  // the piece of l after its node i, or -1.
  std::vector<int> line_start;
  std::vector<int> arc_cover;
  std::vector<char> node_is_vertex;  // per graph node
  std::vector<int> node_vertex;      // per graph node: output vertex, or -1
  int numCycles() const { return static_cast<int>(cycle_face.size()); }
};

struct Extraction {
  PolygonMesh mesh;
  std::vector<int> vertex_node;  // graph node of each output vertex (-1: a repaired cell's
                                 // vertex of the working mesh, or an input triangle's)
  std::vector<char> repaired;    // per face (or empty): a repaired cell's triangle
  int pruned_arcs = 0;           // dangling arcs removed
  int collapsed_faces = 0;       // 1- and 2-gons merged into edges
  int boundary_cycles = 0;       // traced cycles that run outside a boundary (not faces)
  CellComplex cells;             // with ExtractOptions::record_cells
};

/// Extracts the mesh of the lines with keep[l] != 0 (boundary lines are always
/// kept; an empty mask keeps every line). Throws InvalidInputError when the
/// mask size does not match.
Extraction extractMesh(const LineGraph& graph, const std::vector<char>& keep = {},
                       const ExtractOptions& options = {});

/// The replacement of each part that no line set closes, made once per part
/// (parts share no vertex, so each is coarsened on its own) and kept for
/// the next extraction of the same search.
struct PartReplacements {
  struct Parts {
    std::vector<PolygonMesh> parts;  // per component
    std::vector<char> made;          // per component
  };
  // Per coarsen_edge: a search that comes back to an edge (the pure quads'
  // eliminations, each with its own repair coarsening) makes a part once.
  std::map<double, Parts> by_edge;
};

/// Per connected component of the input, checks that the extracted faces on
/// it (located through the nodes' faces) form a valid mesh with the
/// component's Euler characteristic and boundary loops; a component that
/// fails (e.g. far smaller than the spacing: no line crosses it) is replaced
/// by its input triangles coarsened (edge_collapse.h) towards twice
/// `coarsen_edge` when it is positive, paired into quads and, where the
/// part spans more than a few cells, split into quads (quad_split.h), so the
/// result always has the input's topology, a part larger than a few cells
/// comes back as quads, and a part far smaller than a cell costs a few
/// vertices. `input_face` maps every face of the mesh the graph was traced
/// on to the input face that contains it. `replacements` (optional) keeps the
/// replacements between calls. Returns the number of replaced components.
int replaceFailedComponents(const TriangleMesh& mesh, const Topology& topology,
                            const LineGraph& graph, const std::vector<int>& input_face,
                            Extraction* extraction, double coarsen_edge = 0.0,
                            PartReplacements* replacements = nullptr);

}  // namespace aq
