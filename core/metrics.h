// Quality metrics of a remeshing result (DESIGN.md §4 "Quality: how results
// are judged"): two-sided distance to the input, quad-mesh quality, and the
// alignment of output edges with the input's principal curvature directions.
// The paper (Globally Anisotropic Quad-Dominant Remeshing, §IV) judges its
// results by the two-sided Hausdorff distance relative to the bounding-box
// diagonal at equal vertex budget, and by how well edges follow curvature
// lines; these functions compute those figures reproducibly (fixed seed).
#pragma once

#include <cstdint>
#include <vector>

#include "aabb_tree.h"
#include "mesh.h"
#include "stats.h"

namespace aq {

// ---- two-sided distance ----------------------------------------------------

struct DistanceOptions {
  int samples_per_side = 20000;  // area-uniform (jittered-stratified) samples on each surface
  uint64_t seed = 1;             // fixed seed: the same figures run to run, native and wasm
  bool include_vertices = true;  // also measure every referenced vertex (enters the maxima only)
};

struct DistanceReport {
  // Two-sided figures, divided by the input's bounding-box diagonal.
  double hausdorff = 0;  // max of both one-sided maxima
  double mean = 0;       // mean over the area samples of both sides
  double rms = 0;        // root mean square over the area samples of both sides
  struct Side {
    double max = 0, mean = 0, rms = 0;  // / diagonal
    int samples = 0;                    // area samples (+ vertices) measured
  };
  Side output_to_input;  // points on the output, distance to the input surface
  Side input_to_output;  // points on the input, distance to the output surface
  double diagonal = 0;   // input bounding-box diagonal used for normalization
};

/// Two-sided distance between the output (fan-triangulated with aq::triangulate)
/// and the input surface. Vertices are not area-uniform, so they only enter the
/// maxima (they catch corners and feature tips that random samples miss); the
/// means are over the area samples. Throws InvalidInputError for an empty input,
/// an output without faces, a zero diagonal, bad indices or non-finite positions.
DistanceReport measureDistance(const TriangleMesh& input, const PolygonMesh& output,
                               const DistanceOptions& options = {});
/// Same, reusing a tree already built over `input`.
DistanceReport measureDistance(const TriangleMesh& input, const AabbTree& input_tree,
                               const PolygonMesh& output, const DistanceOptions& options = {});

// ---- mesh quality ------------------------------------------------------------

struct MeshQuality {
  int faces = 0;
  int triangles = 0;
  int quads = 0;
  int other_polygons = 0;     // faces with more than four (or fewer than three) corners
  double quad_fraction = 0;   // quads / faces
  int interior_vertices = 0;  // referenced vertices not on a boundary edge
  int boundary_vertices = 0;
  // Interior vertices whose valence (number of incident edges) is not 4. On a
  // closed mesh every vertex is interior, so the 8 valence-3 corners of a cube
  // are irregular: a quad mesh of genus 0 needs at least 8 of them (Euler).
  int irregular_interior_vertices = 0;
  // Quad corners (degrees); corners next to a zero-length edge are skipped.
  double quad_angle_deviation = 0;  // mean |corner angle - 90°|
  double quad_angle_min = 0;
  double quad_angle_max = 0;
  // All corners of all faces (degrees).
  double corner_angle_min = 0;
  double corner_angle_max = 0;
};

/// Face statistics, valences and corner angles. Throws InvalidInputError for
/// out-of-range indices.
MeshQuality measureMeshQuality(const PolygonMesh& mesh);

// ---- alignment with principal directions -------------------------------------

struct AlignmentOptions {
  // An edge counts where the interpolated |k1 - k2| times the input's diagonal
  // exceeds this, i.e. where the curvature radii differ at the scale of the model.
  double anisotropy_threshold = 1.0;  // default: anisotropic at scale 1 / diagonal
};

struct AlignmentReport {
  double mean_deg = 0;  // mean angle between an edge and the nearest of ±d1, ±d2, in [0°, 45°]
  double rms_deg = 0;
  double max_deg = 0;
  int edges_measured = 0;  // edges in anisotropic regions
  int edges_total = 0;     // unique output edges
};

/// For every unique output edge: the closest input point to its midpoint, the
/// principal cross there (per-vertex d1 interpolated barycentrically as a
/// 4-symmetric direction in the triangle's plane, so ±d1 and ±d2 = n × d1 are the
/// same cross and no sign or normal is needed), the edge projected to that plane
/// and its angle to the nearest cross direction. `d1`, `k1`, `k2` are per input
/// vertex, in the input's units (curvature scales as 1 / length).
AlignmentReport measureAlignment(const TriangleMesh& input, const AabbTree& input_tree,
                                 const PolygonMesh& output, const std::vector<Vec3>& d1,
                                 const std::vector<double>& k1, const std::vector<double>& k2,
                                 const AlignmentOptions& options = {});

// ---- everything at once --------------------------------------------------------

struct QualityOptions {
  DistanceOptions distance;    // see DistanceOptions
  AlignmentOptions alignment;  // see AlignmentOptions
};

struct QualityReport {
  DistanceReport distance;
  MeshQuality mesh;
  AlignmentReport alignment;  // zero unless principal directions were given
  bool has_alignment = false;
};

/// Distance and mesh quality (no alignment: no curvature given).
QualityReport measureQuality(const TriangleMesh& input, const PolygonMesh& output,
                             const QualityOptions& options = {});
/// Distance, mesh quality and alignment; one tree over `input` serves both.
QualityReport measureQuality(const TriangleMesh& input, const PolygonMesh& output,
                             const std::vector<Vec3>& d1, const std::vector<double>& k1,
                             const std::vector<double>& k2, const QualityOptions& options = {});

/// Same two, reusing a tree already built over `input` (e.g. kept across retargets).
QualityReport measureQuality(const TriangleMesh& input, const AabbTree& input_tree,
                             const PolygonMesh& output, const QualityOptions& options = {});
QualityReport measureQuality(const TriangleMesh& input, const AabbTree& input_tree,
                             const PolygonMesh& output, const std::vector<Vec3>& d1,
                             const std::vector<double>& k1, const std::vector<double>& k2,
                             const QualityOptions& options = {});

/// How well polylines (crease curves) are kept as edges: points sampled along
/// `curves` every `step` (and at every polyline vertex), and how many lie
/// within `tolerance` of an edge of `output`.
struct CurveCoverage {
  int samples = 0;
  int covered = 0;
  double fraction() const { return samples > 0 ? static_cast<double>(covered) / samples : 1.0; }
};
CurveCoverage curveCoverage(const std::vector<std::vector<Vec3>>& curves,
                            const PolygonMesh& output, double tolerance, double step);

/// Copies the two-sided distance into stats.error (hausdorff, mean, rms) and
/// the mesh quality and alignment into stats.quality (zeros where the report
/// has none).
void fillStatistics(const QualityReport& report, Statistics& stats);

}  // namespace aq
