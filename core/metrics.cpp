#include "metrics.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <future>
#include <random>
#include <string>
#include <unordered_map>
#include <utility>

#include "errors.h"

namespace aq {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;

// Throws unless `mesh` is structurally sound: monotone offsets, indices in
// range, finite positions. Runs before anything dereferences an index.
void validatePolygonMesh(const PolygonMesh& mesh, const char* what) {
  const std::string name(what);
  if (mesh.offsets.empty() || mesh.offsets.front() != 0 ||
      mesh.offsets.back() != static_cast<int>(mesh.indices.size()))
    throw InvalidInputError("quality metrics: " + name + " mesh has inconsistent face offsets");
  for (size_t f = 0; f + 1 < mesh.offsets.size(); ++f)
    if (mesh.offsets[f + 1] < mesh.offsets[f])
      throw InvalidInputError("quality metrics: " + name + " mesh has inconsistent face offsets");
  const int nv = mesh.numVertices();
  for (int v : mesh.indices)
    if (v < 0 || v >= nv)
      throw InvalidInputError("quality metrics: " + name +
                              " mesh has an out-of-range vertex index");
  for (const Vec3& p : mesh.positions)
    if (!p.allFinite())
      throw InvalidInputError("quality metrics: " + name + " mesh has a non-finite position");
}

// Referenced-vertex flags of a triangle mesh whose indices are known valid.
std::vector<char> referenced(const TriangleMesh& mesh) {
  std::vector<char> used(mesh.positions.size(), 0);
  for (const auto& t : mesh.triangles)
    for (int v : t) used[v] = 1;
  return used;
}

double inputDiagonal(const TriangleMesh& input) {
  const std::vector<char> used = referenced(input);
  std::vector<Vec3> pts;
  pts.reserve(input.positions.size());
  for (size_t v = 0; v < used.size(); ++v)
    if (used[v]) pts.push_back(input.positions[v]);
  return boundingBox(pts).diagonal();
}

// Uniform double in [0, 1) from 53 random bits: mt19937_64 is fully specified by
// the standard (the std distributions are not), so samples match across platforms.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

struct SideSums {
  double max = 0;    // over area samples and vertices
  double sum = 0;    // over area samples
  double sumsq = 0;  // over area samples
  int area_samples = 0;
  int total = 0;
};

void accumulate(SideSums& s, double d, bool area) {
  s.max = std::max(s.max, d);
  ++s.total;
  if (area) {
    s.sum += d;
    s.sumsq += d * d;
    ++s.area_samples;
  }
}

// Distances from points of `from` (area samples, then vertices) to the surface in `to`.
SideSums measureSide(const TriangleMesh& from, const AabbTree& to, const DistanceOptions& options,
                     uint64_t seed) {
  SideSums sums;
  const int nt = from.numFaces();
  std::vector<double> cumulative(nt);
  double total = 0;
  for (int f = 0; f < nt; ++f) {
    total += triangleArea(from, f);
    cumulative[f] = total;
  }
  int hint = -1;
  const int n = options.samples_per_side;
  if (n > 0 && total > 0) {
    std::mt19937_64 rng(seed);
    int f = 0;
    for (int k = 0; k < n; ++k) {
      // Jittered stratification of the area CDF: one sample per stratum, so
      // samples come in face order (coherent queries) with low variance.
      const double u = (k + uniform01(rng)) / n * total;
      while (f + 1 < nt && cumulative[f] < u) ++f;
      const auto& t = from.triangles[f];
      const double s = std::sqrt(uniform01(rng)), r = uniform01(rng);
      const Vec3 p = (1 - s) * from.positions[t[0]] + s * (1 - r) * from.positions[t[1]] +
                     s * r * from.positions[t[2]];
      const ClosestPoint c = to.closestPoint(p, hint);
      hint = c.face;
      accumulate(sums, c.distance(), true);
    }
  }
  if (options.include_vertices || sums.area_samples == 0) {
    const std::vector<char> used = referenced(from);
    // Without area samples (none asked, or zero area) the vertices stand in for the means.
    const bool for_means = sums.area_samples == 0;
    for (int v = 0; v < from.numVertices(); ++v) {
      if (!used[v]) continue;
      const ClosestPoint c = to.closestPoint(from.positions[v], hint);
      hint = c.face;
      accumulate(sums, c.distance(), for_means);
    }
  }
  return sums;
}

DistanceReport::Side toSide(const SideSums& s, double diagonal) {
  DistanceReport::Side side;
  side.max = s.max / diagonal;
  if (s.area_samples > 0) {
    side.mean = s.sum / s.area_samples / diagonal;
    side.rms = std::sqrt(s.sumsq / s.area_samples) / diagonal;
  }
  side.samples = s.total;
  return side;
}

void checkInput(const TriangleMesh& input, const AabbTree& input_tree) {
  if (input.triangles.empty())
    throw InvalidInputError("quality metrics: input mesh has no triangles");
  if (input_tree.numTriangles() != input.numFaces())
    throw InvalidInputError("quality metrics: AABB tree was not built over the input mesh");
}

// Unique undirected edges (u < v) of a polygon mesh with the number of faces using each.
std::vector<std::pair<std::pair<int, int>, int>> uniqueEdges(const PolygonMesh& mesh) {
  std::vector<std::pair<int, int>> all;
  all.reserve(mesh.indices.size());
  for (int f = 0; f < mesh.numFaces(); ++f) {
    const int* v = mesh.face(f);
    const int n = mesh.faceSize(f);
    for (int i = 0; i < n; ++i) {
      const int a = v[i], b = v[(i + 1) % n];
      if (a != b) all.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(all.begin(), all.end());
  std::vector<std::pair<std::pair<int, int>, int>> edges;
  for (size_t i = 0; i < all.size();) {
    size_t j = i;
    while (j < all.size() && all[j] == all[i]) ++j;
    edges.push_back({all[i], static_cast<int>(j - i)});
    i = j;
  }
  return edges;
}

}  // namespace

DistanceReport measureDistance(const TriangleMesh& input, const AabbTree& input_tree,
                               const PolygonMesh& output, const DistanceOptions& options) {
  checkInput(input, input_tree);
  validatePolygonMesh(output, "output");
  const TriangleMesh out_tris = triangulate(output);
  if (out_tris.triangles.empty())
    throw InvalidInputError("quality metrics: output mesh has no faces");
  const double diagonal = inputDiagonal(input);
  if (!(diagonal > 0))
    throw InvalidInputError("quality metrics: input bounding box has zero diagonal");
  const AabbTree output_tree(out_tris);

  // The two sides are independent (own trees, own seeds): natively the second
  // runs on another thread. The wasm build is single-threaded.
  auto inputSide = [&] {
    return measureSide(input, output_tree, options, options.seed ^ 0x9e3779b97f4a7c15ULL);
  };
#ifdef __EMSCRIPTEN__
  const SideSums b = inputSide();
  const SideSums a = measureSide(out_tris, input_tree, options, options.seed);
#else
  std::future<SideSums> b_future = std::async(std::launch::async, inputSide);
  const SideSums a = measureSide(out_tris, input_tree, options, options.seed);
  const SideSums b = b_future.get();
#endif
  DistanceReport report;
  report.diagonal = diagonal;
  report.output_to_input = toSide(a, diagonal);
  report.input_to_output = toSide(b, diagonal);
  report.hausdorff = std::max(a.max, b.max) / diagonal;
  const int n = a.area_samples + b.area_samples;
  if (n > 0) {
    report.mean = (a.sum + b.sum) / n / diagonal;
    report.rms = std::sqrt((a.sumsq + b.sumsq) / n) / diagonal;
  }
  return report;
}

DistanceReport measureDistance(const TriangleMesh& input, const PolygonMesh& output,
                               const DistanceOptions& options) {
  if (input.triangles.empty())
    throw InvalidInputError("quality metrics: input mesh has no triangles");
  return measureDistance(input, AabbTree(input), output, options);
}

MeshQuality measureMeshQuality(const PolygonMesh& mesh) {
  validatePolygonMesh(mesh, "output");
  MeshQuality q;
  q.faces = mesh.numFaces();
  double dev_sum = 0;
  int quad_corners = 0;
  q.quad_angle_min = q.corner_angle_min = 180;
  q.quad_angle_max = q.corner_angle_max = 0;
  for (int f = 0; f < mesh.numFaces(); ++f) {
    const int n = mesh.faceSize(f);
    if (n == 3)
      ++q.triangles;
    else if (n == 4)
      ++q.quads;
    else
      ++q.other_polygons;
    if (n < 3) continue;
    const int* v = mesh.face(f);
    for (int i = 0; i < n; ++i) {
      const Vec3& p = mesh.positions[v[i]];
      const Vec3 e1 = mesh.positions[v[(i + n - 1) % n]] - p;
      const Vec3 e2 = mesh.positions[v[(i + 1) % n]] - p;
      if (e1.squaredNorm() == 0 || e2.squaredNorm() == 0) continue;
      // atan2 of |cross| and dot is accurate near 0° and 180°, unlike acos.
      const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2)) * kDeg;
      q.corner_angle_min = std::min(q.corner_angle_min, angle);
      q.corner_angle_max = std::max(q.corner_angle_max, angle);
      if (n == 4) {
        dev_sum += std::abs(angle - 90.0);
        ++quad_corners;
        q.quad_angle_min = std::min(q.quad_angle_min, angle);
        q.quad_angle_max = std::max(q.quad_angle_max, angle);
      }
    }
  }
  if (q.faces > 0) q.quad_fraction = static_cast<double>(q.quads) / q.faces;
  if (quad_corners > 0)
    q.quad_angle_deviation = dev_sum / quad_corners;
  else
    q.quad_angle_min = q.quad_angle_max = 0;
  if (q.corner_angle_min > q.corner_angle_max) q.corner_angle_min = q.corner_angle_max = 0;

  std::vector<int> valence(mesh.positions.size(), 0);
  std::vector<char> boundary(mesh.positions.size(), 0), used(mesh.positions.size(), 0);
  for (int v : mesh.indices) used[v] = 1;
  for (const auto& [e, faces] : uniqueEdges(mesh)) {
    ++valence[e.first];
    ++valence[e.second];
    if (faces == 1) boundary[e.first] = boundary[e.second] = 1;
  }
  for (size_t v = 0; v < used.size(); ++v) {
    if (!used[v]) continue;
    if (boundary[v]) {
      ++q.boundary_vertices;
    } else {
      ++q.interior_vertices;
      if (valence[v] != 4) ++q.irregular_interior_vertices;
    }
  }
  return q;
}

AlignmentReport measureAlignment(const TriangleMesh& input, const AabbTree& input_tree,
                                 const PolygonMesh& output, const std::vector<Vec3>& d1,
                                 const std::vector<double>& k1, const std::vector<double>& k2,
                                 const AlignmentOptions& options) {
  checkInput(input, input_tree);
  validatePolygonMesh(output, "output");
  const size_t nv = input.positions.size();
  if (d1.size() != nv || k1.size() != nv || k2.size() != nv)
    throw InvalidInputError(
        "quality metrics: principal directions/curvatures must be given per "
        "input vertex");
  const double diagonal = inputDiagonal(input);
  if (!(diagonal > 0))
    throw InvalidInputError("quality metrics: input bounding box has zero diagonal");

  using Complex = std::complex<double>;
  // Fourth power of a unit planar direction: the representation of a cross
  // (±d1, ±d2) in which the four directions coincide.
  auto cross4 = [](double x, double y) {
    const Complex z = Complex(x, y) / std::hypot(x, y);
    const Complex z2 = z * z;
    return z2 * z2;
  };

  AlignmentReport report;
  double sum = 0, sumsq = 0;
  int hint = -1;
  const auto edges = uniqueEdges(output);
  report.edges_total = static_cast<int>(edges.size());
  for (const auto& edge : edges) {
    const Vec3& p = output.positions[edge.first.first];
    const Vec3& q = output.positions[edge.first.second];
    const ClosestPoint c = input_tree.closestPoint(0.5 * (p + q), hint);
    hint = c.face;
    const auto& t = input.triangles[c.face];
    double aniso = 0;
    for (int i = 0; i < 3; ++i) aniso += c.barycentric[i] * std::abs(k1[t[i]] - k2[t[i]]);
    if (!(aniso * diagonal > options.anisotropy_threshold)) continue;

    // The closest triangle's plane is the tangent plane; (e1, e2) a frame in it.
    const Vec3& a = input.positions[t[0]];
    const Vec3 n = (input.positions[t[1]] - a).cross(input.positions[t[2]] - a);
    if (n.squaredNorm() == 0) continue;
    const Vec3 e1 = (input.positions[t[1]] - a).normalized();
    const Vec3 e2 = n.normalized().cross(e1);
    Complex field(0, 0);
    double best_w = -1;
    Complex nearest(0, 0);
    for (int i = 0; i < 3; ++i) {
      const Vec3& d = d1[t[i]];
      const double x = d.dot(e1), y = d.dot(e2);
      if (!(x * x + y * y > 1e-24)) continue;  // d1 missing or normal to the face
      const Complex z = cross4(x, y);
      field += c.barycentric[i] * z;
      if (c.barycentric[i] > best_w) best_w = c.barycentric[i], nearest = z;
    }
    if (best_w < 0) continue;
    // Crosses that cancel (near a singularity) fall back to the nearest vertex.
    if (std::abs(field) < 1e-6) field = nearest;
    const Vec3 dir = q - p;
    const double ex = dir.dot(e1), ey = dir.dot(e2);
    if (!(ex * ex + ey * ey > 1e-24 * dir.squaredNorm()) || dir.squaredNorm() == 0) continue;
    // Angle between the edge's cross and the field's cross, divided by 4.
    const double angle = std::abs(std::arg(cross4(ex, ey) * std::conj(field))) / 4.0 * kDeg;
    sum += angle;
    sumsq += angle * angle;
    report.max_deg = std::max(report.max_deg, angle);
    ++report.edges_measured;
  }
  if (report.edges_measured > 0) {
    report.mean_deg = sum / report.edges_measured;
    report.rms_deg = std::sqrt(sumsq / report.edges_measured);
  }
  return report;
}

QualityReport measureQuality(const TriangleMesh& input, const AabbTree& input_tree,
                             const PolygonMesh& output, const QualityOptions& options) {
  QualityReport report;
  report.distance = measureDistance(input, input_tree, output, options.distance);
  report.mesh = measureMeshQuality(output);
  return report;
}

QualityReport measureQuality(const TriangleMesh& input, const AabbTree& input_tree,
                             const PolygonMesh& output, const std::vector<Vec3>& d1,
                             const std::vector<double>& k1, const std::vector<double>& k2,
                             const QualityOptions& options) {
#ifdef __EMSCRIPTEN__
  QualityReport report = measureQuality(input, input_tree, output, options);
  report.alignment = measureAlignment(input, input_tree, output, d1, k1, k2, options.alignment);
#else
  // Alignment alongside the distance (read-only inputs; natively only).
  std::future<AlignmentReport> alignment = std::async(std::launch::async, [&] {
    return measureAlignment(input, input_tree, output, d1, k1, k2, options.alignment);
  });
  QualityReport report = measureQuality(input, input_tree, output, options);
  report.alignment = alignment.get();
#endif
  report.has_alignment = true;
  return report;
}

QualityReport measureQuality(const TriangleMesh& input, const PolygonMesh& output,
                             const QualityOptions& options) {
  if (input.triangles.empty())
    throw InvalidInputError("quality metrics: input mesh has no triangles");
  return measureQuality(input, AabbTree(input), output, options);
}

QualityReport measureQuality(const TriangleMesh& input, const PolygonMesh& output,
                             const std::vector<Vec3>& d1, const std::vector<double>& k1,
                             const std::vector<double>& k2, const QualityOptions& options) {
  if (input.triangles.empty())
    throw InvalidInputError("quality metrics: input mesh has no triangles");
  return measureQuality(input, AabbTree(input), output, d1, k1, k2, options);
}

void fillStatistics(const QualityReport& report, Statistics& stats) {
  stats.error.hausdorff = report.distance.hausdorff;
  stats.error.mean = report.distance.mean;
  stats.error.rms = report.distance.rms;
  stats.quality.quad_fraction = report.mesh.quad_fraction;
  stats.quality.irregular_vertices = report.mesh.irregular_interior_vertices;
  stats.quality.angle_deviation_deg = report.mesh.quad_angle_deviation;
  stats.quality.min_angle_deg = report.mesh.corner_angle_min;
  stats.quality.alignment_deg = report.alignment.mean_deg;
  stats.quality.alignment_edges = report.alignment.edges_measured;
}

CurveCoverage curveCoverage(const std::vector<std::vector<Vec3>>& curves, const PolygonMesh& output,
                            double tolerance, double step) {
  if (!(tolerance > 0) || !(step > 0))
    throw InvalidInputError("curve coverage: tolerance and step must be positive");
  // Output edges hashed into a grid of cells 2 × tolerance wide (by their
  // bounding boxes grown by the tolerance), so a query reads one cell.
  const double cell = 2.0 * tolerance;
  auto key = [cell](const Vec3& p, int axis) {
    return static_cast<long long>(std::floor(p[axis] / cell));
  };
  auto hash = [](long long x, long long y, long long z) {
    return (x * 73856093LL) ^ (y * 19349663LL) ^ (z * 83492791LL);
  };
  std::unordered_map<long long, std::vector<std::pair<int, int>>> grid;
  for (int f = 0; f < output.numFaces(); ++f)
    for (int k = 0, n = output.faceSize(f); k < n; ++k) {
      const int a = output.face(f)[k], b = output.face(f)[(k + 1) % n];
      const Vec3 lo = output.positions[a].cwiseMin(output.positions[b]) - Vec3::Constant(tolerance);
      const Vec3 hi = output.positions[a].cwiseMax(output.positions[b]) + Vec3::Constant(tolerance);
      const long long span = (key(hi, 0) - key(lo, 0) + 1) * (key(hi, 1) - key(lo, 1) + 1) *
                             (key(hi, 2) - key(lo, 2) + 1);
      if (span > 1000000)
        continue;  // an edge across the whole model: cannot be near a crease sample
      for (long long x = key(lo, 0); x <= key(hi, 0); ++x)
        for (long long y = key(lo, 1); y <= key(hi, 1); ++y)
          for (long long z = key(lo, 2); z <= key(hi, 2); ++z)
            grid[hash(x, y, z)].push_back({a, b});
    }
  CurveCoverage result;
  auto covered = [&](const Vec3& p) {
    const auto it = grid.find(hash(key(p, 0), key(p, 1), key(p, 2)));
    if (it == grid.end()) return false;
    for (const auto& e : it->second) {
      const Vec3& a = output.positions[e.first];
      const Vec3 d = output.positions[e.second] - a;
      const double len2 = d.squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
      if ((a + t * d - p).norm() <= tolerance) return true;
    }
    return false;
  };
  for (const auto& curve : curves)
    for (size_t i = 0; i + 1 < curve.size(); ++i) {
      const Vec3 d = curve[i + 1] - curve[i];
      const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / step)));
      for (int k = 0; k < n; ++k) {
        ++result.samples;
        result.covered += covered(curve[i] + (static_cast<double>(k) / n) * d);
      }
    }
  return result;
}

}  // namespace aq
