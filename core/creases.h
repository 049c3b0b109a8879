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
// * lines: the lines on a crease are never eliminated (markCreaseLines), and
//   crease corners are vertices of the output.
// The stages run on refinements of the input (the working mesh, the
// parameterization's levels); creaseEdgesOf maps the creases to them through
// the map from refined faces to input faces.
#pragma once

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
  // noise (a scan's spike, a sliver's fold) and dropped; default 0.01.
  double min_curve_length = 0.05;
  // A crease vertex where the curve turns by more than this is a corner
  // (radians; default 35°, as boundary corners).
  double corner_angle = 0.6108652381980153;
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
  std::vector<int> corners;    // vertices where ≥ 3 creases meet or a crease turns sharply
  std::vector<int> dart_ends;  // vertices where a crease ends in a smooth surface
  double length = 0;           // total, mesh units
  bool empty() const { return curves.empty(); }
};

/// The creases of a clean mesh (manifold, oriented). Edges with a degenerate
/// face (no normal) are never creases. Throws InvalidInputError when the
/// topology does not belong to the mesh or an option is negative.
Creases detectCreases(const TriangleMesh& mesh, const Topology& topology,
                      const CreaseOptions& options = {});

/// The creases on a refinement of the input: per edge of `refined`, whether
/// it lies on an input crease edge. input_face[f]: the input face that holds
/// refined face f (every refined face lies inside one input face, and two
/// refined faces in different input faces meet on an input edge).
std::vector<char> creaseEdgesOf(const Topology& refined, const std::vector<int>& input_face,
                                const Topology& input, const Creases& creases);

/// Per vertex of a mesh with crease edges `crease_edge`: the unit tangent of
/// the crease through it (zero where the vertex is on no crease, is a corner
/// or a dart end: there the field is free).
std::vector<Vec3> creaseTangents(const TriangleMesh& mesh, const Topology& topology,
                                 const std::vector<char>& crease_edge,
                                 double corner_angle = CreaseOptions().corner_angle);

/// Per vertex: a crease corner (≥ 3 crease edges, or 2 meeting at a turn
/// above corner_angle; dart ends are not corners).
std::vector<char> creaseCorners(const TriangleMesh& mesh, const Topology& topology,
                                const std::vector<char>& crease_edge,
                                double corner_angle = CreaseOptions().corner_angle);

/// Makes every crease an iso-line of the parameterization: along each crease
/// curve of the mesh (crease_edge, split at corners) at least `radius` long,
/// the coordinate that runs across it (the field's branch that is not the
/// crease tangent) is set, at every
/// vertex of the curve, to the integer nearest to its mean along the curve,
/// in the curve's first chart; the vertices within `radius` of a crease (the
/// line spacing) move with it, by a shift that fades to zero at `radius`, so
/// the coordinate stays monotone across the crease. Vertices keep their
/// charts and the transforms stay exact. Returns the number of vertices moved.
int snapCreasesToLevels(const TriangleMesh& mesh, const Topology& topology,
                        const CrossField& field, const std::vector<char>& crease_edge,
                        double radius,
                        Parameterization* param,
                        double corner_angle = CreaseOptions().corner_angle);

/// After tracing a snapped parameterization: the lines that run along a
/// crease (through two or more crease vertices) become non-removable crease
/// lines, and the crease corners they pass through become Corner nodes on
/// them. Returns the share of crease edges covered by crease lines.
double markCreaseLines(const TriangleMesh& mesh, const Topology& topology,
                       const std::vector<char>& crease_edge, LineGraph* graph,
                       double corner_angle = CreaseOptions().corner_angle);

}  // namespace aq
