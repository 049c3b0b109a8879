// Local repair of an extraction (DESIGN.md: "repair locally"): a cell of the
// lines that does not close as a disk — a hole or a handle smaller than the
// spacing inside it, a singular cluster, a face that repeats a vertex or
// meets another badly — is replaced where it is by the working mesh's own
// triangles, cut exactly along the cell's lines and stitched to the cell's
// corners, so that its neighbours keep their polygons and the part keeps
// its quads.
//
// Finding the bad cells (once, on the dense lines: findCellDefects). Every
// working triangle of a part whose dense faces lack the part's topology is
// cut by the lines into the pieces of an exact planar arrangement; pieces
// that share a piece of a mesh edge lie in one cell. A cell region that two
// cycles bound (a cell around a hole: its outer cycle and the hole's), or
// whose Euler characteristic is not a disk's (a handle inside), is bad, as
// is a face that repeats a vertex or joins another in a non-manifold way.
// The elimination keeps every other cell a disk (elimination.h's cell
// guard) and joins a bad one with its neighbours only up to a bounded area,
// so later extractions find their bad faces through the dense cells they
// hold (the dense cells joined across the arcs the extraction lacks).
//
// Replacing them (repairCells, per extraction): the triangles under a bad
// face (those its lines cross, and the uncut ones inside, by a flood fill)
// are cut the same way; the pieces inside the face are triangulated, and
// their points on the face's lines are moved to the nearest corner along the
// line, which stitches them to the corners the neighbouring polygons use. A
// repair that leaves the part invalid is retried with the faces around it,
// a ring at a time.
#pragma once

#include <limits>
#include <vector>

#include "extract.h"
#include "lines.h"
#include "mesh.h"
#include "topology.h"

namespace aq {

/// Euler characteristic and boundary loops of one part (component) of a mesh.
struct PartTopology {
  int euler = 0;
  int boundary_loops = 0;
};
/// Per component of `topology` (the topology of `mesh`).
std::vector<PartTopology> partTopologies(const TriangleMesh& mesh, const Topology& topology);
/// Validity report of a subset of a polygon mesh's faces (the mesh's
/// positions are not copied: cost is the subset's size).
PolygonMeshCheck checkFaces(const PolygonMesh& mesh, const std::vector<int>& faces);
/// The faces are one valid (manifold, oriented) piece with the part's topology.
bool partValid(const PolygonMesh& mesh, const std::vector<int>& faces, const PartTopology& want);

/// The bad cells of a dense extraction (all lines kept), and what it takes
/// to find them again in the extraction of any subset of the lines.
struct CellDefects {
  std::vector<char> bad;            // per cycle of the dense extraction
  // Per vertex of the mesh: the dense cycle whose face is nearest to it in
  // its part (-1: none). The face of an extraction that holds that cycle
  // stands for the surface at the vertex (CellRepairOptions::max_height).
  std::vector<int> vertex_cycle;
  std::vector<int> half_arc_cycle;  // the dense extraction's half-arc → cycle
  std::vector<int> arc_at;          // per line_start[l] + node index i: the dense arc i → i + 1
  std::vector<int> line_start;      // per line (+1): offset into arc_at
  int count = 0;                    // bad cells
  // Where the lines run, for cutting triangles in any extraction: per
  // triangle of the mesh the segments (line, point) of interior lines that
  // start in it (face_segment_start[t] .. [t + 1]), per line point the node
  // index at or before it (point_start[l] + p), and the boundary Corner node
  // on each mesh vertex that has one.
  std::vector<int> face_segment_start;
  std::vector<std::pair<int, int>> face_segments;
  std::vector<int> point_start, point_node;
  std::vector<std::pair<int, int>> vertex_corners;  // sorted (mesh vertex, node)
  // Per mesh edge on the border: the global point index (point_start[l] + p)
  // of the boundary line's point at the edge's first vertex, or -1.
  std::vector<int> border_edge_point;
  /// The dense cycle on the left of the first piece of a current half-arc
  /// (of an extraction of the same graph), or -1.
  int denseCycle(const LineGraph& graph, const CellArc& arc, bool forward) const;
};

/// Finds the bad cells of `dense` (extracted from `graph` with every line
/// kept and record_cells) on the parts of `mesh` (the mesh the graph was
/// traced on) whose faces lack the part's topology.
CellDefects findCellDefects(const LineGraph& graph, const TriangleMesh& mesh,
                            const Topology& topology, const Extraction& dense);

struct CellRepairOptions {
  // Rings of neighbouring faces a failed repair may grow by before the part
  // is reported as failed.
  int max_growth = 2;  // default 2
  // The repaired triangles are coarsened (shortest edges collapsed first,
  // the cells' corners fixed, no triangle turned over) until their edges
  // reach this length (mesh units), about the output's spacing. 0 keeps
  // the working mesh's triangles.
  double target_edge = 0.0;  // default 0
  // A face with a vertex of the mesh under it farther than this from it
  // (mesh units) is repaired in any part, valid or not: the surface rises
  // there far above the face (a horn, an ear or a fin that no kept line
  // reaches) and the face would cut it off. 0 = off.
  double max_height = 0.0;  // default 0 (off)
  // The repaired triangles stay within this distance of the working mesh
  // while they are coarsened (mesh units): a spike inside a repaired cell
  // keeps its tip. Infinite: coarsened by edge length alone.
  double max_deviation = std::numeric_limits<double>::infinity();  // default unbounded
};

struct CellRepairReport {
  int repaired_cells = 0;     // faces of the extraction replaced by triangles
  int repaired_faces = 0;     // triangles written for them
  double repaired_area = 0;   // area of those triangles (mesh units²)
  int failed_components = 0;  // parts whose faces still lack the mesh's topology
  long long work = 0;         // working-mesh pieces cut and coarsened (what the repair cost)
};

/// Repairs the bad faces of `ex` (extracted from `graph` with record_cells)
/// on the parts of `mesh` whose faces lack the part's topology: faces that
/// run along a bad dense cell, and faces that repeat a vertex or join
/// others badly; and on every part the raised faces (options.max_height;
/// one whose repair would break its valid part stays). New faces are
/// flagged in ex->repaired; new vertices (the working mesh's) get
/// vertex_node -1. Throws InvalidInputError when ex holds no cells.
CellRepairReport repairCells(const LineGraph& graph, const TriangleMesh& mesh,
                             const Topology& topology, const CellDefects& defects, Extraction* ex,
                             const CellRepairOptions& options = {});

}  // namespace aq
