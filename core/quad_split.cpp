#include "quad_split.h"

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "edge_sort.h"
#include "errors.h"

namespace aq {
namespace {

// Edge index of every face side (side i of face f runs from corner i to
// corner i + 1 and is entry offsets[f] + i), numbered in order of first use.
std::vector<int> sideEdges(const PolygonMesh& mesh, int* num_edges) {
  const int sides = static_cast<int>(mesh.indices.size());
  std::vector<std::pair<uint64_t, int>> keyed(sides);  // (undirected key, side)
  for (int f = 0; f < mesh.numFaces(); ++f) {
    const int* c = mesh.face(f);
    const int n = mesh.faceSize(f);
    if (n < 3)
      throw InvalidInputError("quad split: face " + std::to_string(f) + " has " +
                              std::to_string(n) + " corners (at least 3 needed)");
    for (int i = 0; i < n; ++i) {
      if (c[i] < 0 || c[i] >= mesh.numVertices())
        throw InvalidInputError("quad split: face " + std::to_string(f) + " has vertex index " +
                                std::to_string(c[i]) + " out of range");
      keyed[mesh.offsets[f] + i] = {detail::undirectedKey(c[i], c[(i + 1) % n]),
                                    mesh.offsets[f] + i};
    }
  }
  // Stable: within an edge the sides stay in face order, so its first side is its first use.
  detail::sortByEdgeKey(keyed, mesh.numVertices(), [](const auto& k) { return k.first; });
  std::vector<int> first_side;  // per edge in sorted order
  std::vector<int> edge_of_side(sides);
  for (int i = 0; i < sides; ++i) {
    if (i == 0 || keyed[i].first != keyed[i - 1].first) first_side.push_back(keyed[i].second);
    edge_of_side[keyed[i].second] = static_cast<int>(first_side.size()) - 1;
  }
  // Renumber by first use.
  std::vector<int> order(first_side.size());
  for (size_t e = 0; e < order.size(); ++e) order[e] = static_cast<int>(e);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return first_side[a] < first_side[b]; });
  std::vector<int> renumbered(order.size());
  for (size_t r = 0; r < order.size(); ++r) renumbered[order[r]] = static_cast<int>(r);
  for (int& e : edge_of_side) e = renumbered[e];
  *num_edges = static_cast<int>(first_side.size());
  return edge_of_side;
}

// Newell's normal of a polygon (length: twice its area for a planar one).
Vec3 polygonNormal(const PolygonMesh& mesh, int f) {
  const int* c = mesh.face(f);
  const int n = mesh.faceSize(f);
  Vec3 normal = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec3& a = mesh.positions[c[i]];
    const Vec3& b = mesh.positions[c[(i + 1) % n]];
    normal += a.cross(b);
  }
  return normal;
}

}  // namespace

int quadSplitVertexCount(const PolygonMesh& mesh) {
  std::vector<uint64_t> keys;
  keys.reserve(mesh.indices.size());
  for (int f = 0; f < mesh.numFaces(); ++f) {
    const int* c = mesh.face(f);
    const int n = mesh.faceSize(f);
    for (int i = 0; i < n; ++i) keys.push_back(detail::undirectedKey(c[i], c[(i + 1) % n]));
  }
  std::sort(keys.begin(), keys.end());
  const int edges = static_cast<int>(std::unique(keys.begin(), keys.end()) - keys.begin());
  return mesh.numVertices() + edges + mesh.numFaces();
}

PolygonMesh splitIntoQuads(const PolygonMesh& mesh, const QuadSplitOptions& options) {
  int num_edges = 0;
  const std::vector<int> edge_of_side = sideEdges(mesh, &num_edges);
  const int nv = mesh.numVertices(), nf = mesh.numFaces();
  PolygonMesh out;
  out.positions = mesh.positions;
  out.positions.resize(static_cast<size_t>(nv) + num_edges + nf, Vec3::Zero());
  // Per new point: the normal of the faces around it and the local edge length.
  std::vector<Vec3> normal(static_cast<size_t>(num_edges) + nf, Vec3::Zero());
  std::vector<double> length(normal.size(), 0.0);
  for (int f = 0; f < nf; ++f) {
    const int* c = mesh.face(f);
    const int n = mesh.faceSize(f);
    const Vec3 face_normal = polygonNormal(mesh, f);
    const Vec3 unit = face_normal.norm() > 0 ? Vec3(face_normal.normalized()) : Vec3::Zero();
    Vec3 centre = Vec3::Zero();
    double perimeter = 0;
    for (int i = 0; i < n; ++i) {
      const Vec3& a = mesh.positions[c[i]];
      const Vec3& b = mesh.positions[c[(i + 1) % n]];
      const int e = edge_of_side[mesh.offsets[f] + i];
      out.positions[nv + e] = 0.5 * (a + b);
      normal[e] += unit;
      length[e] = (b - a).norm();
      centre += a;
      perimeter += length[e];
    }
    out.positions[nv + num_edges + f] = centre / n;
    normal[num_edges + f] = unit;
    length[num_edges + f] = perimeter / n;
  }
  if (options.surface && !options.surface->triangles.empty()) {
    std::optional<AabbTree> own_tree;
    const AabbTree* tree = options.surface_tree;
    if (!tree) tree = &own_tree.emplace(*options.surface);
    const TriangleMesh& surface = *options.surface;
    // New point k onto the surface near q, unless that surface point lies too
    // far or on a sheet facing the other way (then q itself).
    int hint = -1;
    auto place = [&](size_t k, const Vec3& q) -> Vec3 {
      const ClosestPoint closest = tree->closestPoint(q, hint);
      if (closest.face < 0) return q;
      hint = closest.face;
      const auto& t = surface.triangles[closest.face];
      const Vec3 surface_normal = (surface.positions[t[1]] - surface.positions[t[0]])
                                      .cross(surface.positions[t[2]] - surface.positions[t[0]]);
      // Where the triangle is degenerate its normal cannot tell.
      const bool same_side = surface_normal.dot(normal[k]) > 0 || surface_normal.isZero(0);
      return same_side && closest.distance() <= options.max_move * length[k] ? closest.point : q;
    };
    for (size_t k = 0; k < normal.size(); ++k)
      out.positions[nv + k] = place(k, out.positions[nv + k]);
    // Smoothing: an edge point's neighbours in the split mesh are its edge's
    // ends and the centres of its two faces, a centre's the midpoints of its
    // sides. Boundary (and non-manifold) edge points stay.
    std::vector<Vec3> sum(normal.size()), moved(normal.size());
    std::vector<int> count(normal.size());
    for (int round = 0; round < options.smoothing_rounds; ++round) {
      std::fill(sum.begin(), sum.end(), Vec3::Zero());
      std::fill(count.begin(), count.end(), 0);
      for (int f = 0; f < nf; ++f) {
        const int* c = mesh.face(f);
        const int n = mesh.faceSize(f);
        const size_t centre = num_edges + f;
        for (int i = 0; i < n; ++i) {
          const int e = edge_of_side[mesh.offsets[f] + i];
          sum[e] += out.positions[nv + centre];
          if (count[e]++ == 0)  // the edge's ends, once
            sum[e] += mesh.positions[c[i]] + mesh.positions[c[(i + 1) % n]];
          sum[centre] += out.positions[nv + e];
          ++count[centre];
        }
      }
      for (size_t k = 0; k < normal.size(); ++k) {
        const bool edge_point = k < static_cast<size_t>(num_edges);
        const Vec3& p = out.positions[nv + k];
        if (edge_point && count[k] != 2) {
          moved[k] = p;
          continue;
        }
        const Vec3 mean = sum[k] / (edge_point ? 4.0 : static_cast<double>(count[k]));
        moved[k] = place(k, 0.5 * (p + mean));
      }
      std::copy(moved.begin(), moved.end(), out.positions.begin() + nv);
    }
  }
  out.indices.reserve(mesh.indices.size() * 4);
  out.offsets.reserve(mesh.indices.size() + 1);
  for (int f = 0; f < nf; ++f) {
    const int* c = mesh.face(f);
    const int n = mesh.faceSize(f);
    const int centre = nv + num_edges + f;
    for (int i = 0; i < n; ++i) {
      const int side = mesh.offsets[f] + i;
      const int previous_side = mesh.offsets[f] + (i + n - 1) % n;
      out.addFace({c[i], nv + edge_of_side[side], centre, nv + edge_of_side[previous_side]});
    }
  }
  return out;
}

}  // namespace aq
