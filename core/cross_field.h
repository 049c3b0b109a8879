// A smooth 4-direction (cross) field aligned with the principal curvature
// directions where the surface is anisotropic and extrapolated smoothly
// elsewhere (paper §II; globally smoothest field with alignment weights in the
// style of Knöppel et al., "Globally Optimal Direction Fields", 2013).
#pragma once

#include <vector>

#include "curvature.h"
#include "mesh.h"
#include "topology.h"

namespace aq {

struct CrossFieldOptions {
  // The field lives at the output's scale (DESIGN.md): ℓ, in mesh units. The
  // anisotropy targets are averaged over about ℓ before the solve, and each
  // vertex pulls towards its target with weight λ c_v A_v / ℓ², so the field
  // follows the targets on scales above ℓ and is smooth below: curvature
  // noise smaller than a cell creates no singularity, and a larger ℓ gives
  // fewer. 0 = twice the mean edge length (the finest meaningful scale).
  double scale = 0.0;  // default 0 (automatic)
  // The tangent planes the field lives in are the normals averaged over
  // normal_smoothing × ℓ, each kept within max_normal_deviation of the true
  // normal: curvature concentrated in features smaller than that (the
  // corners of a nut trap, a chamfer) no longer forces a pair of
  // singularities, and the indices still sum to the Euler characteristic.
  // On a part with noise finer than its edges (faces whose vertex normals
  // span more than a quarter turn either way side by side: a scan's folded
  // faces) the true normals are the surface's vector area (the summed face
  // normals) over about 2ℓ: folds cancel in a sum of face normals.
  double normal_smoothing = 0.5;        // default 0.5 (0: the true normals)
  double max_normal_deviation = 0.785;  // default π/4 (radians)
  // λ: weight of the alignment term against the smoothness term
  // Σ_ij w_ij |z_i − r_ij z_j|² (w_ij cotangent weights); both are
  // dimensionless, so the field depends neither on units nor on resolution.
  double alignment_weight = 1.0;  // default 1
  // Confidence c_v in [0, 1] of a target: alignment only where anisotropy is
  // confident. Coherence = |mean of the 4th-power directions (k1 − k2)² d1⁴|
  // over the mean of (k1 − k2)² (1 where all directions agree, about 1/√n for
  // noise); c ramps from 0 at min_coherence to 1 at full_coherence ...
  double min_coherence = 0.3;   // default 0.3
  double full_coherence = 0.7;  // default 0.7
  // ... times x² / (x² + τ²) with x = ℓ |k1 − k2| (how far the normal turns
  // differently along the two directions across ℓ, radians) and τ =
  // significant_turn: anisotropy that bends the surface less than that within
  // a cell does not matter at the output's scale.
  double significant_turn = 0.1;  // default 0.1 rad
  // Inverse iterations for components without any anisotropy (flat, umbilic):
  // they get the globally smoothest field.
  int eigen_iterations = 20;  // default 20
  // Inexact inverse iterations on the full mesh after the multigrid's coarse
  // eigenvector is carried down (large meshes only).
  int eigen_refinements = 0;  // default 0 (the carried-down eigenvector is smooth already)
  // Systems up to this many vertices are solved by a sparse LDLT; larger ones
  // by multigrid-preconditioned conjugate gradients (same field to ~1e-4°),
  // which is faster already at a few thousand vertices.
  int direct_solver_max_vertices = 2000;  // default 2000
  // A pair of opposite singularities closer than dipole_distance × ℓ (along
  // the surface) is cancelled where the smoothest field around it has none:
  // at the output's scale it is noise. 0 keeps every pair.
  double dipole_distance = 1.0;  // default 1
  // Hard constraints (creases.h): per vertex a tangent the cross must
  // contain (zero: free). The crease tangents, so that one family of lines
  // runs along every crease. Default none.
  const std::vector<Vec3>* fixed_directions = nullptr;
};

struct FieldSingularity {
  int face = -1;           // triangle that holds the singularity
  int index_quarters = 0;  // index in quarter turns: +1 = +1/4, -1 = -1/4, +2 = +1/2 ...
  double index() const { return index_quarters / 4.0; }
};

/// Conventions (the parameterization relies on them):
/// * normals[v]: unit vertex normal; directions[v]: a unit tangent vector at v,
///   one branch of the cross {d, n×d, -d, -n×d}. Where the surface is
///   anisotropic d follows the maximum-curvature direction d1 (or d2 — any
///   branch); the parameterization uses d for ∇θ and n×d for ∇φ.
/// * matching[h] for halfedge h from vertex i to vertex j: the integer
///   r in {0,1,2,3} such that the branch rotate(directions[j], r·90° about
///   normals[j]) is the one closest to directions[i] transported along the
///   edge to j (transportVector below). matching[twin(h)] == (4 - matching[h]) % 4.
/// * singularities: the faces around which the matched cross does not close;
///   on a closed surface the indices sum to the Euler characteristic.
struct CrossField {
  std::vector<Vec3> normals;
  std::vector<Vec3> directions;
  std::vector<double> alignment;  // per vertex weight used for alignment (0 = free, extrapolated)
  std::vector<int> matching;      // per halfedge
  std::vector<FieldSingularity> singularities;
};

/// The field minimising the smoothness + alignment energy above (one sparse
/// Hermitian solve in z_v = e^{4iθ_v}, θ_v measured from d1 in v's tangent
/// plane; directions = the 4th root). The targets q_v are the directions of
/// the averaged (k1 − k2)² d1⁴; alignment[v] = c_v A_v / ℓ². Connected
/// components whose total pull λ Σ alignment is below 1e-6 (flat, spherical)
/// get the globally smoothest field (smallest eigenvector) instead. Matchings and singularities are filled by
/// computeMatchingsAndSingularities. Throws InvalidInputError on mismatched
/// inputs or negative options.
CrossField computeCrossField(const TriangleMesh& mesh, const Topology& topology,
                             const PrincipalCurvature& curvature,
                             const CrossFieldOptions& options = {});

/// Discrete Levi-Civita transport of a tangent vector v at a vertex with unit
/// normal n_from to the tangent plane of unit normal n_to: the smallest
/// rotation taking n_from to n_to (about n_from × n_to) applied to v (after
/// projecting v onto the plane of n_from). Opposite normals rotate about an
/// axis in the plane of n_from. The transport back is the exact inverse.
Vec3 transportVector(const Vec3& v, const Vec3& n_from, const Vec3& n_to);

/// Fills field->matching (per halfedge, convention above) and
/// field->singularities from field->normals and field->directions.
/// Per edge i→j let ρ be the angle at j from directions[j] to the transported
/// directions[i], and k = round(ρ / 90°) (matching = k mod 4, twins get −k).
/// Around a face, the index in quarter turns is Σk + 4m, where 2πm is the
/// multiple of 2π between Σρ and the transport's holonomy around the face (the
/// signed area of the spherical triangle of its vertex normals, ≈ its Gaussian
/// curvature). The k cancel over interior edges and the holonomies sum to 2πχ,
/// so on a closed mesh the indices sum to the Euler characteristic.
/// Throws InvalidInputError when the sizes do not match the mesh.
void computeMatchingsAndSingularities(const TriangleMesh& mesh, const Topology& topology,
                                      CrossField* field);

/// computeMatchingsAndSingularities after the directions of `vertices`
/// changed: only the edges and faces at them are measured again (the same
/// values as a full pass).
void updateMatchingsAndSingularities(const TriangleMesh& mesh, const Topology& topology,
                                     const std::vector<int>& vertices, CrossField* field);

/// Sum of the singularity indices (in quarter turns) of a field.
int singularityIndexSumQuarters(const CrossField& field);

}  // namespace aq
