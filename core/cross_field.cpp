#include "cross_field.h"

#include <cmath>
#include <string>

#include "errors.h"

namespace aq {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = kPi / 2;

// Wraps an angle into (−π, π].
double wrapAngle(double a) {
  a = std::remainder(a, 2 * kPi);
  if (a <= -kPi) a += 2 * kPi;
  return a;
}

}  // namespace

Vec3 transportVector(const Vec3& v, const Vec3& n_from, const Vec3& n_to) {
  const Vec3 t = v - n_from * n_from.dot(v);
  const double c = n_from.dot(n_to);
  if (c > -1.0 + 1e-12) {
    // Rodrigues with w = n_from × n_to: R = I + [w]× + [w]×² / (1 + c).
    const Vec3 w = n_from.cross(n_to);
    const Vec3 wt = w.cross(t);
    return t + wt + w.cross(wt) / (1.0 + c);
  }
  // Opposite normals: a half turn about any axis a ⟂ n_from maps n_from to −n_from.
  Vec3 a = n_from.unitOrthogonal();
  return 2.0 * a * a.dot(t) - t;
}

void computeMatchingsAndSingularities(const TriangleMesh& mesh, const Topology& topology,
                                      CrossField* field) {
  const int nv = mesh.numVertices();
  if (topology.numVertices() != nv || topology.numFaces() != mesh.numFaces())
    throw InvalidInputError("cross field: topology does not belong to the mesh");
  if (static_cast<int>(field->normals.size()) != nv ||
      static_cast<int>(field->directions.size()) != nv)
    throw InvalidInputError("cross field: normals/directions must have one entry per vertex (" +
                            std::to_string(nv) + ")");
  const int nh = topology.numHalfedges();
  // ρ per halfedge i→j: angle at j from directions[j] to directions[i] transported to j.
  std::vector<double> rho(nh, 0.0);
  std::vector<int> k(nh, 0);
  field->matching.assign(nh, 0);
  for (int e = 0; e < topology.numEdges(); ++e) {
    const int h = topology.edgeHalfedge(e);
    const int i = topology.from(h), j = topology.to(h);
    const Vec3& nj = field->normals[j];
    const Vec3 t = transportVector(field->directions[i], field->normals[i], nj);
    const Vec3& dj = field->directions[j];
    const double r = std::atan2(t.dot(nj.cross(dj)), t.dot(dj));
    const int kr = static_cast<int>(std::lround(r / kHalfPi));  // in {−2..2}
    rho[h] = r;
    k[h] = kr;
    field->matching[h] = ((kr % 4) + 4) % 4;
    const int g = topology.twin(h);
    if (g >= 0) {  // the transport back is the inverse: exactly opposite angles
      rho[g] = -r;
      k[g] = -kr;
      field->matching[g] = ((-kr % 4) + 4) % 4;
    }
  }
  field->singularities.clear();
  for (int f = 0; f < topology.numFaces(); ++f) {
    double sum_rho = 0.0;
    int sum_k = 0;
    for (int c = 0; c < 3; ++c) {
      sum_rho += rho[3 * f + c];
      sum_k += k[3 * f + c];
    }
    const double holonomy = wrapAngle(sum_rho);
    const int m = static_cast<int>(std::lround((holonomy - sum_rho) / (2 * kPi)));
    const int q = sum_k + 4 * m;
    if (q != 0) field->singularities.push_back({f, q});
  }
}

int singularityIndexSumQuarters(const CrossField& field) {
  int sum = 0;
  for (const FieldSingularity& s : field.singularities) sum += s.index_quarters;
  return sum;
}

}  // namespace aq
