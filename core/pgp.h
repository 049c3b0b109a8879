// Periodic Global Parameterization (Ray, Li, Lévy, Sheffer, Alliez, "Periodic
// Global Parameterization", ACM TOG 2006), used by the paper (§II) to turn the
// cross field into dense curvature lines: per vertex two angles θ, φ with
// ∇θ ≈ ω d and ∇φ ≈ ω n×d, period 2π/ω = the dense line spacing.
//
// Formulation (DESIGN.md §1): X_v = (cos θ, sin θ, cos φ, sin φ); the matching
// r of an edge acts as the signed permutation P(θ, φ) = (φ, −θ) applied r
// times, so E = Σ w_ij |P^r X_j − R(Δ_ij) X_i|² is a 4n×4n quadratic form
// whose smallest eigenvector (inverse iteration on one sparse LDLᵀ) gives the
// phases. Coordinates are stored in units of periods, x = (θ, φ) / 2π, so the
// iso-lines are the integer levels.
#pragma once

#include <array>
#include <vector>

#include "cross_field.h"
#include "mesh.h"
#include "topology.h"

namespace aq {

/// Change of chart between the parameterization frames of two vertices:
/// x_a = P^r x_b + k, with P(u, v) = (v, −u) a quarter turn and k integer.
struct FrameTransform {
  int r = 0;                   // quarter turns, 0..3
  std::array<int, 2> k{0, 0};  // integer offset in periods

  // Inline: the tracing applies them for every crossing of every face.
  static Vec2 rotate(const Vec2& x, int r) {  // P^r x
    switch (((r % 4) + 4) % 4) {
      case 0:
        return x;
      case 1:
        return Vec2(x[1], -x[0]);
      case 2:
        return Vec2(-x[0], -x[1]);
      default:
        return Vec2(-x[1], x[0]);
    }
  }
  static std::array<int, 2> rotate(const std::array<int, 2>& x, int r) {
    switch (((r % 4) + 4) % 4) {
      case 0:
        return x;
      case 1:
        return {x[1], -x[0]};
      case 2:
        return {-x[0], -x[1]};
      default:
        return {-x[1], x[0]};
    }
  }
  Vec2 apply(const Vec2& x) const { return rotate(x, r) + Vec2(k[0], k[1]); }
  /// (this ∘ other)(x) = this(other(x)).
  FrameTransform compose(const FrameTransform& other) const {
    FrameTransform t;
    t.r = (r + other.r) % 4;
    const std::array<int, 2> k2 = rotate(other.k, r);
    t.k = {k2[0] + k[0], k2[1] + k[1]};
    return t;
  }
  FrameTransform inverse() const {
    FrameTransform t;
    t.r = (4 - r) % 4;
    const std::array<int, 2> kk = rotate(k, t.r);
    t.k = {-kk[0], -kk[1]};
    return t;
  }
  bool isIdentity() const { return r == 0 && k[0] == 0 && k[1] == 0; }
  /// Where the iso-line "component c of the source chart = level" goes:
  /// component *c_out of the target chart at level *level_out.
  void mapIsoLine(int c, long level, int* c_out, long* level_out) const;
};

/// Sorted vertex adjacency including the vertex itself, as CSR: the sparsity
/// of every per-vertex system of the parameterization (row v couples v with
/// its neighbours).
struct VertexStars {
  std::vector<int> start, col;
  /// Index in col of u within v's row (u must be v or a neighbour).
  int find(int v, int u) const;
};

/// The stars with the position of every diagonal and of both directions of
/// every halfedge, so that assemblies index their entries without searching.
/// Depends on the connectivity only: the pipeline builds it while the cross
/// field is solved and reuses it for every spacing.
struct StarIndex {
  VertexStars stars;
  std::vector<int> diagonal;  // (v, v)
  std::vector<int> forward;   // per halfedge h: (from(h), to(h))
  std::vector<int> backward;  // per halfedge h: (to(h), from(h))

  explicit StarIndex(const Topology& topology);
  /// Whether it was built from a topology with these counts.
  bool fits(const Topology& topology) const {
    return static_cast<int>(diagonal.size()) == topology.numVertices() &&
           static_cast<int>(forward.size()) == topology.numHalfedges();
  }
  /// Position of (from(3f+a), from(3f+b)) for corners a, b of face f;
  /// v_a = from(3f+a).
  int facePair(int f, int a, int b, int v_a) const {
    if (a == b) return diagonal[v_a];
    return b == (a + 1) % 3 ? forward[3 * f + a] : backward[3 * f + b];
  }
};

struct PgpOptions {
  double spacing = 0.05;  // line spacing (period 2π/ω) in mesh units; default 0.05
  bool cotan_weights =
      true;             // cotangent weights (clamped to >= 0.01·mean) or uniform; default true
  int iterations = 8;   // inverse iterations; default 8
  double shift = 1e-7;  // relative diagonal shift that makes LDLᵀ definite; default 1e-7
  // Meshes with at least this many vertices use the block aggregation
  // multigrid eigensolver instead of one direct LDLᵀ (0 = always direct).
  int multigrid_min_vertices = 6000;  // default 6000
  int multigrid_refinements = 1;      // inexact inverse iterations after the cascade; default 1
  // The multigrid's finest level stores each 4×4 block as two rotations and a
  // signed permutation (a quarter of the memory, the same bits); false stores
  // general blocks, as meshes with two edges between one vertex pair need.
  bool compact_blocks = true;  // default true
  // Curl correction (Ray et al. 2006, §5): per vertex log-scales of the two
  // line densities that make the scaled field as curl-free as possible, so
  // the line density may vary smoothly (e.g. around a torus) instead of
  // forcing singularity pairs. Gauss–Newton on the face circulations.
  bool curl_correction = true;    // default true
  double curl_smoothness = 0.01;  // weight of the log-scale smoothness term; default 0.01
  double max_log_scale = 1.1;     // |log-scale| clamp (density ratio e^1.1 ≈ 3); default 1.1
  int curl_iterations =
      5;  // Gauss–Newton steps (at most 2 / 1 on multigrid-sized meshes); default 5
  int curl_cg_iterations = 30;  // CG steps per Gauss–Newton step on large meshes; default 30
  // Optional cache of the curl correction's log-scales: it depends on the mesh
  // and field only (not on the spacing), so a spacing search solves it once.
  // Reused when sized 2 × vertices, filled otherwise. Default none.
  std::vector<double>* curl_cache = nullptr;
  // Optional StarIndex of the topology, built ahead (it must be this
  // topology's: checked by counts); built here when none. Default none.
  const StarIndex* star_index = nullptr;
  // Edges whose energy term is weighted stiff_weight times (creases: the
  // coordinate across a crease changes little along it, so that snapping it
  // to a level moves the lines beside it little). Default none.
  const std::vector<char>* stiff_edges = nullptr;
  double stiff_weight = 1000.0;  // default 1000
};

/// Result of the parameterization on a triangle mesh.
struct Parameterization {
  double spacing = 0;
  /// Per vertex (θ, φ) / 2π in [0, 1), in the vertex's own chart (the
  /// branch directions[v] of the field).
  std::vector<Vec2> coords;
  /// Per halfedge h = i→j: the chart change x_i = transform[h](x_j); twins are
  /// exact inverses, so both faces of an edge see the same values along it.
  std::vector<FrameTransform> transform;
  /// Per face: the chart changes do not close around it (field singularity or
  /// a parameterization singularity): lines end there.
  std::vector<char> singular;
  int numSingularFaces() const;

  /// Corner coordinates of face f in the chart of its corner 0 (linear inside
  /// a regular face).
  std::array<Vec2, 3> faceCoords(const Topology& topology, int f) const;
  /// Chart change from corner c (0..2) of face f to corner 0.
  FrameTransform cornerToFace(int f, int c) const {
    if (c == 0) return FrameTransform();
    if (c == 1) return transform[3 * f];
    return transform[3 * f + 2].inverse();
  }
};

/// Computes θ, φ. Uses field.matching when sized to the halfedges, otherwise
/// computes the matchings (computeMatchingsAndSingularities). Throws
/// InvalidInputError on size mismatches or a non-positive spacing.
Parameterization computeParameterization(const TriangleMesh& mesh, const Topology& topology,
                                         const CrossField& field, const PgpOptions& options = {});

/// The same parameterization with m times the frequency (spacing / m): the
/// coordinates are multiplied by m (exactly, integer jumps scale with them),
/// so its iso-lines are those of the input at levels k / m. This is how a
/// period finer than the mesh resolves is handled without refining: solve
/// at spacing m·s on the mesh, then multiply. Singular faces are unchanged.
Parameterization multiplyFrequency(const Parameterization& param, const Topology& topology, int m);

/// The curl correction's per-vertex log-scales of the two line densities
/// (2 per vertex, see PgpOptions::curl_cache). They depend on the mesh and
/// field only, not on the spacing. The field must carry its matchings.
std::vector<double> computeCurlScales(const TriangleMesh& mesh, const Topology& topology,
                                      const CrossField& field, const PgpOptions& options = {});

/// Log-scales on the midpoint subdivision of a mesh (refineForSpacing's
/// vertex order: old vertices, then one per edge), interpolated along the
/// edges with the matchings. A smooth field: solving on the coarse mesh and
/// interpolating costs a fraction of a solve on the fine one.
std::vector<double> prolongCurlScales(const std::vector<double>& scales, const Topology& coarse,
                                      const CrossField& coarse_field);

/// A working mesh fine enough for a spacing: "the mesh must resolve the
/// period". Midpoint-subdivides (1 → 4) until the mean edge length is at most
/// spacing / min_edges_per_period (or max_faces would be exceeded); the field
/// is interpolated (matched average of the endpoints) and re-matched.
struct RefinedMesh {
  TriangleMesh mesh;
  CrossField field;
  int levels = 0;  // subdivisions applied
};
RefinedMesh refineForSpacing(const TriangleMesh& mesh, const Topology& topology,
                             const CrossField& field, double spacing,
                             double min_edges_per_period = 3.0, int max_faces = 2000000);

/// Mean edge length of a mesh.
double meanEdgeLength(const TriangleMesh& mesh, const Topology& topology);

}  // namespace aq
