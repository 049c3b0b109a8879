// Sharp creases and corners (CAD edges): detection on the input, and what
// the later stages need to keep them sharp.
//
// The paper ("Globally Anisotropic Quad-dominant Remeshing") leaves creases to
// future work. Here a crease is a chain of input edges whose dihedral angle
// exceeds CreaseOptions::angle; it constrains every stage (DESIGN.md §1):
// * field: at a crease vertex one direction of the cross is the crease's
//   tangent (a hard constraint, creaseTangents);
// * parameterization: the coordinate that runs across a crease is set to the
//   nearest integer along the whole curve (snapCreasesToLevels), so the
//   crease is an iso-line, traced on the crease itself: its crossings with
//   the other family lie on the crease edges, shared by both sides;
// * lines: the lines along a crease are eliminated last (markCreaseLines,
//   elimination.h followsCrease), and crease corners are vertices of the
//   output.
// The stages run on refinements of the input (the working mesh, the
// parameterization's levels); creaseEdgesOf maps the creases to the working
// mesh through its map from halfedges to input edges,
// subdividedCreaseEdges on to the levels, and creaseNetwork computes, once
// per mesh, what the stages on it read (outgoing crease halfedges, corners).
#pragma once

#include <cstddef>
#include <vector>

#include "lines.h"
#include "mesh.h"
#include "topology.h"

namespace aq {

struct CreaseOptions {
  // Edges whose faces' normals differ by more than this are creases
  // (radians; default 35°). 0 turns crease detection off.
  double angle = 0.6108652381980153;
  // ... and by at least this many times the bend at the other edges of its
  // two faces (those that are not sharp themselves): a crease is sharp
  // against its sides, where a coarse mesh of a smooth surface (a low-poly
  // ear, a groove) bends nearly as much at the edges beside it. Default 4.
  double min_contrast = 4.0;
  // A crease curve shorter than this many times the bounding-box diagonal is
  // noise (a scan's spike, a sliver's fold) and dropped; default 0.05.
  double min_curve_length = 0.05;
  // A crease vertex where the curve turns by more than this is a corner
  // (radians; default 35°, as boundary corners).
  double corner_angle = 0.6108652381980153;
  // The sides of a crease are also compared over this radius (mesh units):
  // the area-weighted normals of the faces within it on either side must
  // differ by more than `angle` too. A groove, a seam or a chamfer narrower
  // than the radius, or a scan's ridge of noise, bends there and back within
  // it. The pipeline sets half its output spacing. Default 0: the two faces only.
  double scale = 0;
};

/// A crease curve: a chain of crease edges between corners or dart ends
/// (open), or a loop without either (closed).
struct CreaseCurve {
  std::vector<int> vertices;  // in order; closed: the first is not repeated
  bool closed = false;
  double length = 0;  // mesh units
};

struct Creases {
  std::vector<char> edge;  // per edge of the topology: on a crease curve
  std::vector<CreaseCurve> curves;
  std::vector<int> corners;  // vertices where ≥ 3 creases meet or a crease turns sharply
  // Vertices where a crease ends in a smooth surface (one crease edge).
  // Informational: the later stages read the CreaseNetwork instead.
  std::vector<int> dart_ends;
  double length = 0;  // total, mesh units
  bool empty() const { return curves.empty(); }
};

/// The creases of a clean mesh (manifold, oriented). Edges with a degenerate
/// face (no normal) are never creases. `marked` (optional, per edge of the
/// topology): edges the file marks as sharp, creases whatever their angle
/// (the networks shorter than min_curve_length still go). Throws
/// InvalidInputError when the topology does not belong to the mesh, an
/// option is negative or `marked` has the wrong size.
Creases detectCreases(const TriangleMesh& mesh, const Topology& topology,
                      const CreaseOptions& options = {}, const std::vector<char>* marked = nullptr);

/// The edges of a clean mesh between the positions of `segments` (the ends
/// of marked edges in the file, LoadInfo::marked_edges), per edge of the
/// topology: ends within `tolerance` of a vertex are that vertex.
std::vector<char> edgesAtSegments(const TriangleMesh& mesh, const Topology& topology,
                                  const std::vector<std::array<Vec3, 2>>& segments,
                                  double tolerance);

/// The creases on the working mesh (working_mesh.h): per edge of `working`,
/// whether the input edge it lies on is a crease. input_edge: per halfedge
/// of the working mesh, the input edge under it, -1 inside a face
/// (WorkingMesh::input_edge). Throws InvalidInputError on size mismatches.
std::vector<char> creaseEdgesOf(const Topology& working, const std::vector<int>& input_edge,
                                const Creases& creases);

/// The crease edges on a nested subdivision of a mesh (every face of
/// `refined` inside one face of `coarse`, coarse_face[f], and two refined
/// faces in different coarse faces meet on a coarse edge; no flips): per
/// edge of `refined`, whether it lies on a coarse edge of `crease_edge` (per
/// edge of `coarse`). Throws InvalidInputError on size mismatches.
std::vector<char> subdividedCreaseEdges(const Topology& refined,
                                        const std::vector<int>& coarse_face, const Topology& coarse,
                                        const std::vector<char>& crease_edge);

/// The crease edges of a mesh and what every crease stage reads off them,
/// computed once per mesh (creaseNetwork) and passed to the stages below.
struct CreaseNetwork {
  std::vector<char> edge;  // per edge of the topology: a crease edge
  // Per vertex: a crease curve ends here (its chains break): ≥ 3 crease edges,
  // 2 meeting at a turn above corner_angle, or 1 (a dart end, which counts
  // here; creaseCorners leaves dart ends out).
  std::vector<char> corner;
  // The outgoing crease halfedges of every vertex in increasing order (both
  // halfedges of an interior edge, each at its origin), packed: v's are
  // outgoing_halfedges[outgoing_start[v]] up to, not including,
  // outgoing_halfedges[outgoing_start[v + 1]]. Read them with outgoing(v).
  // (Packed: on the finest level the network lives through the tracing.)
  std::vector<int> outgoing_start;  // per vertex, and one past the last
  std::vector<int> outgoing_halfedges;

  /// A vertex's outgoing crease halfedges (a view into outgoing_halfedges).
  struct Halfedges {
    const int* first;
    const int* last;
    const int* begin() const { return first; }
    const int* end() const { return last; }
    std::size_t size() const { return static_cast<std::size_t>(last - first); }
    int operator[](std::size_t i) const { return first[i]; }
  };
  Halfedges outgoing(int v) const {
    const int* h = outgoing_halfedges.data();
    return {h + outgoing_start[v], h + outgoing_start[v + 1]};
  }
};

/// The crease network of a mesh with crease edges `crease_edge` (per edge of
/// the topology). Throws InvalidInputError when the topology does not belong
/// to the mesh or crease_edge to the topology.
CreaseNetwork creaseNetwork(const TriangleMesh& mesh, const Topology& topology,
                            std::vector<char> crease_edge,
                            double corner_angle = CreaseOptions().corner_angle);

/// Per vertex of a mesh with crease network `network`: the unit tangent of
/// the crease through it (zero where the vertex is on no crease, is a corner
/// or a dart end: there the field is free).
std::vector<Vec3> creaseTangents(const TriangleMesh& mesh, const Topology& topology,
                                 const CreaseNetwork& network);

/// Per vertex: a crease corner (≥ 3 crease edges, or 2 meeting at a turn
/// above the corner_angle the network was computed with; dart ends are not
/// corners).
std::vector<char> creaseCorners(const CreaseNetwork& network);

/// Makes every crease an iso-line of the parameterization: along each crease
/// curve of the mesh (the network's edges, split at its corners) at least
/// `radius` long, the coordinate that runs across it (the field's branch that
/// is not the crease tangent) is set, at every vertex of the curve, to the
/// integer nearest to its mean along the curve, in the curve's first chart;
/// the vertices within `radius` of a crease (the line spacing) move with it,
/// by a shift that fades to zero at `radius`, so the coordinate stays
/// monotone across the crease. Where two curves closer than `radius` cannot
/// both lie on levels without folding the parameterization, the shorter one
/// is set to its other level, or its partner is, or it is snapped only where
/// it has parted from the partner, or not at all. Vertices keep their charts
/// and the transforms stay exact. Returns the number of vertices moved.
int snapCreasesToLevels(const TriangleMesh& mesh, const Topology& topology, const CrossField& field,
                        const CreaseNetwork& network, double radius, Parameterization* param);

/// After tracing a snapped parameterization: the lines that run along a
/// crease (through two or more crease vertices) become crease lines, with the
/// length of their pieces along crease edges (DenseLine::crease_length), and
/// the crease corners they pass through become Corner nodes on them.
void markCreaseLines(const TriangleMesh& mesh, const Topology& topology,
                     const CreaseNetwork& network, LineGraph* graph);

}  // namespace aq
