// Cancelling pairs of opposite cross-field singularities closer than the
// field's scale, and singularities that close to a free boundary: at the
// output's scale they are noise (two irregular vertices, or a cell that does
// not close, for nothing the output can show). The pair's period jumps
// (matchings) change along a path of faces between the two and the angles
// around are re-solved for the smoothest field with those jumps (in the
// spirit of the mixed-integer fields of Bommes et al., "Mixed-Integer
// Quadrangulation", 2009, where the jumps are the unknowns).
#pragma once

#include <vector>

#include "cross_field.h"
#include "mesh.h"
#include "topology.h"

namespace aq {

/// What the local re-solves need of the field's energy: per edge its
/// cotangent weight and the transport angle τ (the basis at the edge's
/// halfedge's tail, carried to its head, measured from the basis there, mod
/// 90°), per vertex whether its direction is fixed (held).
struct FieldEnergy {
  std::vector<double> weight;
  std::vector<double> transport_angle;
  std::vector<char> fixed;
};

/// Pairs each singularity of field with the nearest one of opposite index
/// within max_distance along the surface (else with a free boundary that
/// near) and cancels the pair where the field around can do without it:
/// around the pair (the vertices whose distances to the two add up to at
/// most their separation plus max_distance) the matchings are kept except
/// across a path of faces between the two, and the angles of the vertices
/// inside are solved for the smoothest field with those jumps. Where that
/// leaves no fewer singularities there, the old field stays. basis[v]: the
/// tangent of angle 0 at v (the angles are measured from it about the
/// field's normal). Updates directions, matchings and singularities.
void cancelDipoles(const TriangleMesh& mesh, const Topology& topology, const FieldEnergy& energy,
                   const std::vector<Vec3>& basis, double max_distance, CrossField* field);

}  // namespace aq
