// Dense curvature lines and their intersection graph (paper §II–III): the
// iso-lines θ = 2πk and φ = 2πk of the periodic global parameterization
// (pgp.h), traced into whole lines, plus the boundary loops, which are lines
// that are never removed.
//
// Exactness (DESIGN.md §1): iso-line crossings are computed once per mesh
// edge in the chart of the edge's first vertex and shared by both faces; a
// value exactly on a level is treated as lying just above it in its vertex's
// own chart (symbolic perturbation), so inside a regular face every level
// crosses the border exactly 0 or 2 times; two chords of different families
// cross iff their end points interleave along the face border. No epsilon is
// compared against geometry.
//
// The graph, for the line elimination (paper §III) and the extraction:
// * DenseLine: a whole curve. `nodes` lists, in order along the line, every
//   node on it (closed lines: cyclic, the first node is not repeated). A
//   line's family is the iso-line component in the chart where its tracing
//   started (charts swap the families around odd singularities, so "family"
//   is a label for display; the crossing line at a node is always the other
//   line of that node). Boundary lines have family -1 and removable = false.
// * LineNode: a crossing of two lines inside a face, a hit of an interior line
//   on a boundary, a sharp boundary corner, the end of a line in a singular
//   face (SingularEnd, pruned by the extraction), or — with
//   LineOptions::connect_singularities — the Singularity node where all lines
//   entering a disk-shaped cluster of singular faces meet. `around` lists the
//   directions leaving the node in counter-clockwise order (seen from the
//   outward normal); each direction is a (line, position in line.nodes, ±1)
//   step, so walking the graph needs nothing else.
// * Arcs are implicit: consecutive nodes of a line.
// Removing lines = a mask over `lines`; extract.h turns graph + mask into a
// polygon mesh.
//
// Periods finer than the mesh (DenseLineBuilder): the parameterization is
// solved at an integer multiple m of the spacing and its frequency multiplied
// (pgp.h multiplyFrequency), refining the mesh only when m would be large.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "mesh.h"
#include "pgp.h"
#include "topology.h"

namespace aq {

struct Creases;

enum class NodeKind : uint8_t {
  Crossing,     // two lines cross inside a regular face
  Boundary,     // an interior line ends on a boundary line
  SingularEnd,  // a line ends at a singular face (degree 1)
  Corner,       // a sharp corner of a boundary loop (degree 2, always a vertex)
  Singularity,  // centre of a disk-shaped cluster of singular faces: every line
                // entering the cluster ends here (any degree, always a vertex)
  Joint,        // where one piece of a cut line ends and the next begins (degree 2,
                // never a vertex; gone with either piece: cutLinesIntoPieces)
};

enum class LineEnd : uint8_t {
  None,      // closed line
  Boundary,  // ends on a mesh boundary
  Singular,  // ends in a singular face of the parameterization
  Joint,     // ends at a Joint: the next piece of the same line goes on from there
};

/// One step leaving a node along a line: from line.nodes[index] towards
/// line.nodes[index + dir] (cyclic for closed lines).
struct NodeDirection {
  int line = -1;
  int index = -1;
  int dir = 0;  // +1 or -1
};

struct LineNode {
  Vec3 position = Vec3::Zero();
  int face =
      -1;  // face containing it (the singular face for SingularEnd; a boundary face for Boundary)
  int edge = -1;  // mesh edge it lies on (Boundary, SingularEnd), else -1
  NodeKind kind = NodeKind::Crossing;
  /// Lines through it: Crossing: the two lines (may be the same line twice);
  /// Boundary: {interior line, boundary line}; SingularEnd: {line, -1};
  /// Corner: {boundary line, -1}; Singularity: the first two lines ending
  /// there (use `around` for all of them).
  std::array<int, 2> lines{-1, -1};
  std::vector<NodeDirection> around;  // counter-clockwise
};

/// A point of a line's polyline: an edge crossing, or a node inside a face.
struct LinePoint {
  Vec3 position = Vec3::Zero();
  int face = -1;  // face the polyline passes through right after this point
  int edge = -1;  // mesh edge it lies on, -1 inside a face
  int node = -1;  // node id when the point is a node
};

struct DenseLine {
  int family = 0;  // 0: θ iso-line, 1: φ iso-line, -1: boundary loop
  bool closed = false;
  bool removable = true;  // false for boundary lines
  bool crease = false;    // runs along a sharp crease (creases.h markCreaseLines)
  double crease_length = 0;  // of its pieces along crease edges
  LineEnd begin = LineEnd::None, end = LineEnd::None;
  std::vector<LinePoint> points;  // geometry in order (closed: not repeated)
  std::vector<int> nodes;         // node ids in order
  std::vector<int> node_points;   // index in points of each node
  int first_piece = -1;           // cut into pieces: the index of its first piece; else -1
  double length() const;
};

struct LineGraph {
  std::vector<DenseLine> lines;
  std::vector<LineNode> nodes;
  double spacing = 0;
  int inconsistent_faces =
      0;  // regular faces whose crossings did not pair (treated as singular; expect 0)
  int numInteriorLines() const;  // whole removable lines (the pieces of a cut one count once)
  /// Step from a node along a direction: the direction arriving at the next
  /// node, reversed (i.e. leaving that node back along the same arc).
  NodeDirection step(const NodeDirection& d) const;
  int nodeAt(const NodeDirection& d) const { return lines[d.line].nodes[d.index]; }
};

struct LineOptions {
  bool boundary_lines = true;  // add the boundary loops as non-removable lines; default true
  // Join the lines ending in a disk-shaped cluster of singular faces at one
  // Singularity node (its valence becomes the irregular vertex) instead of
  // leaving dangling ends for the extraction to prune. Pruning gives more
  // quads; joining closes cells more often (the pipeline tries it when a
  // component fails). Default false.
  bool connect_singularities = false;
  // Boundary vertices where the loop turns by more than this become Corner
  // nodes, so that corners stay crisp (radians; default 35°).
  double corner_angle = 0.61;
  // Corners are at least this many spacings apart along their loop, the
  // sharpest kept (a chamfer or a hole finer than the spacing does not keep
  // every vertex of its tessellation). 0: every vertex that turns. Default 0.5.
  double corner_window = 0.5;
};

/// The corners of one boundary loop (`loop`: its points in order), per
/// point: where it turns by more than corner_angle, at most one within
/// `window` along the loop (a quarter of the perimeter on a short loop), the
/// sharpest first. A chamfer, or a hole, finer than the lines keeps a corner
/// or four, not every vertex of its tessellation (the truck's 150 small holes
/// kept 1148 of its 1736 output vertices at 1000, now 917 of 1377). Window 0:
/// every such point.
std::vector<char> boundaryCorners(const std::vector<Vec3>& loop, double window,
                                  double corner_angle);

/// Traces the dense lines of a parameterization on `mesh` (the mesh the
/// parameterization was computed on) and builds the intersection graph.
LineGraph traceLines(const TriangleMesh& mesh, const Topology& topology,
                     const Parameterization& param, const LineOptions& options = {});

/// Cuts every removable line that is not a crease line and is longer than
/// 1.5 × piece_length into pieces of about piece_length (closed lines into at
/// least two), each cut at a Joint node halfway between two nodes. The
/// elimination then removes pieces: a whole line is too coarse where it winds
/// around a part several times (the cells between its turns would close
/// around the part once it went, so it stayed, however little it mattered).
/// A piece removed beside a kept one leaves a T where the kept one ends (at
/// its last crossing). The first piece keeps the line's index; the others
/// are appended. Returns the number of joints added.
int cutLinesIntoPieces(LineGraph* graph, double piece_length);

/// Consistency report of a graph (used by the tests): counts of violations.
struct LineGraphCheck {
  int bad_degree = 0;             // node whose degree does not match its kind
  int bad_direction = 0;          // around[] entry that does not point back to the node
  int same_family_crossings = 0;  // crossing of two lines of the same family in one chart
  bool valid() const { return bad_degree == 0 && bad_direction == 0 && same_family_crossings == 0; }
};
LineGraphCheck checkLineGraph(const LineGraph& graph);

/// The whole dense stage for one spacing: refine the working mesh until it
/// resolves the period, parameterize, trace. Keeps the refined meshes so that
/// trying several spacings (target search) refines only once per level.
struct DenseLinesOptions {
  double min_edges_per_period = 3.0;  // "the mesh must resolve the period"; default 3
  // How a period finer than the mesh is resolved: solve at an integer
  // multiple m of the spacing and multiply the frequency (multiplyFrequency:
  // cheap, lines straight inside each triangle, but every singular triangle
  // swallows ~m lines per family); the working mesh is midpoint-subdivided
  // only while m would exceed max_multiplier (and the result stays under
  // hybrid_max_faces). refine = true always subdivides down to m = 1.
  bool refine = false;  // default false
  // 4 rather than 3: the input-resolution solve costs a quarter of a refined
  // one, and on the real models it gave as many or more quads at 2000 vertices
  // (cheburashka 0.957 vs 0.938, suzanne 0.927 vs 0.890, fandisk 0.978 vs 0.976).
  int max_multiplier = 4;         // default 4
  // The least m: with 2 the lines are a solve at twice the spacing with its
  // frequency doubled, so each of that solve's cells is cut into four by the
  // lines between (a singular triangle into three quads, a pentagon into
  // five): the cells come nearly all quads (uniformly at 1000 vertices, the
  // bunny 93.1 -> 98.5 %), and the pure quads (--quads-only) spend few
  // midpoints on odd faces. Default 1.
  int min_multiplier = 1;
  int hybrid_max_faces = 100000;  // default 100k
  int max_faces = 2000000;        // refinement stops before this many triangles; default 2M
  // Per edge of the builder's mesh: a crease edge (creases.h creaseEdgesOf):
  // the parameterization is snapped so that every crease is an iso-line, and
  // the lines on them are marked as crease lines. Default none.
  const std::vector<char>* crease_edges = nullptr;
  // Creases are snapped to the levels over this many times the spacing (the
  // fading shift's reach, and how close two parallel creases may be before
  // the shorter is left out). Default 1; the anisotropic mode snaps over its
  // output spacing.
  double crease_radius_factor = 1.0;
  PgpOptions pgp;  // pgp.spacing is overridden by build()'s argument; pgp.star_index, if
                   // set, must be the input topology's (used on it, not on refined levels)
  LineOptions lines;
};

struct DenseLines {
  const TriangleMesh* mesh = nullptr;  // working (refined) mesh, owned by the builder
  const Topology* topology = nullptr;
  Parameterization param;
  LineGraph graph;
  int refinement_levels = 0;
  // Per face of *mesh: the face of the builder's mesh that contains it, or,
  // with DenseLineBuilder's face_origin, the input face that does.
  std::vector<int> input_face;
  int frequency_multiplier = 1;  // m of multiplyFrequency
  double parameterization_ms = 0, tracing_ms = 0;
};

class DenseLineBuilder {
 public:
  /// The references must outlive the builder. The field must match the mesh.
  /// face_origin (optional, per face of mesh): the input face holding it
  /// (WorkingMesh::face_origin), composed into DenseLines::input_face.
  DenseLineBuilder(const TriangleMesh& mesh, const Topology& topology, const CrossField& field,
                   const DenseLinesOptions& options = {},
                   const std::vector<int>* face_origin = nullptr);
  DenseLines build(double spacing);
  /// How many more vertices than area / s² the lines of spacing s give: the
  /// curl correction scales each family's density by e^{s₁} and e^{s₂}, and
  /// this is the area-weighted mean of e^{s₁ + s₂} (1 without it). Solved
  /// once (the scales do not depend on the spacing) and reused by build().
  double lineDensity();

 private:
  void addLevelZero();

  const std::vector<int>* face_origin_;
  const TriangleMesh& mesh_;
  const Topology& topology_;
  const CrossField& field_;
  DenseLinesOptions options_;
  std::deque<RefinedMesh> levels_;  // levels_[k]: k subdivisions (deque: stable addresses)
  std::deque<Topology> level_topology_;
  std::deque<std::vector<double>> curl_cache_;  // per level (pgp.h PgpOptions::curl_cache)
};

}  // namespace aq
