#include "clean.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>

#include "edge_sort.h"
#include "union_find.h"
#include "errors.h"
#include "topology.h"

namespace aq {
namespace {

using detail::UnionFind;

uint64_t edgeKey(int a, int b) {
  const uint64_t lo = static_cast<uint32_t>(std::min(a, b)), hi = static_cast<uint32_t>(std::max(a, b));
  return lo << 32 | hi;
}

// Welds vertices closer than `tolerance` with a uniform grid of cells twice
// the tolerance: a partner lies in one of the 8 cells nearest to the point.
// Returns the representative of every vertex (the first of its cluster).
// Only vertices with used[i] take part (stray points could lie arbitrarily far away).
std::vector<int> weldVertices(const std::vector<Vec3>& points, const std::vector<char>& used, double tolerance) {
  const int n = static_cast<int>(points.size());
  std::vector<int> rep(n);
  std::iota(rep.begin(), rep.end(), 0);
  if (!(tolerance > 0) || n == 0) return rep;
  std::vector<Vec3> referenced;
  for (int i = 0; i < n; ++i)
    if (used[i]) referenced.push_back(points[i]);
  const BoundingBox box = boundingBox(referenced);
  const double cell = 2.0 * tolerance;
  if (!(cell > 0) || !std::isfinite(box.diagonal() / cell)) return rep;
  auto hashKey = [](int64_t x, int64_t y, int64_t z) {
    return (static_cast<uint64_t>(x) * 73856093ull) ^ (static_cast<uint64_t>(y) * 19349663ull) ^
           (static_cast<uint64_t>(z) * 83492791ull);
  };
  // Flat chained hash: head per bucket, next per representative.
  size_t buckets = 1;
  while (buckets < 2 * static_cast<size_t>(n)) buckets <<= 1;
  std::vector<int> head(buckets, -1), next(n, -1);
  std::vector<std::array<int64_t, 3>> cell_of(n);
  const double tol2 = tolerance * tolerance;
  for (int i = 0; i < n; ++i) {
    if (!used[i]) continue;
    const Eigen::Array3d g = (points[i] - box.min).array() / cell;
    const Eigen::Array3d f = g.floor();
    const std::array<int64_t, 3> c = {int64_t(f[0]), int64_t(f[1]), int64_t(f[2])};
    cell_of[i] = c;
    // Neighbour cells on the side of the point's half of its cell.
    const int64_t s[3] = {g[0] - f[0] < 0.5 ? -1 : 1, g[1] - f[1] < 0.5 ? -1 : 1, g[2] - f[2] < 0.5 ? -1 : 1};
    int found = -1;
    for (int k = 0; k < 8 && found < 0; ++k) {
      const std::array<int64_t, 3> q = {c[0] + ((k & 1) ? s[0] : 0), c[1] + ((k & 2) ? s[1] : 0),
                                        c[2] + ((k & 4) ? s[2] : 0)};
      for (int j = head[hashKey(q[0], q[1], q[2]) & (buckets - 1)]; j >= 0; j = next[j])
        if (cell_of[j] == q && (points[j] - points[i]).squaredNorm() <= tol2) {
          found = j;
          break;
        }
    }
    if (found >= 0) {
      rep[i] = found;
    } else {
      const size_t b = hashKey(c[0], c[1], c[2]) & (buckets - 1);
      next[i] = head[b];
      head[b] = i;
    }
  }
  return rep;
}

struct EdgeUse {
  uint64_t key;
  int face;
  int corner;  // edge runs from corner to corner+1
};

std::vector<EdgeUse> collectEdges(const std::vector<std::array<int, 3>>& tris, int num_vertices) {
  std::vector<EdgeUse> uses;
  uses.reserve(tris.size() * 3);
  for (int f = 0; f < static_cast<int>(tris.size()); ++f)
    for (int i = 0; i < 3; ++i) uses.push_back({edgeKey(tris[f][i], tris[f][(i + 1) % 3]), f, i});
  detail::sortByEdgeKey(uses, num_vertices, [](const EdgeUse& u) { return u.key; });  // stable: by face
  return uses;
}

// Splits every vertex into one copy per fan of faces joined through `paired`
// edges. pairs[i] = (face_a, corner_a, face_b, corner_b).
struct Pair {
  int fa, ca, fb, cb;
};
int splitFans(TriangleMesh* mesh, const std::vector<Pair>& pairs) {
  const int nf = mesh->numFaces();
  UnionFind corners(3 * nf);
  for (const Pair& p : pairs) {
    // Edge corner ca -> ca+1 in fa is the same edge as cb -> cb+1 (or reversed) in fb.
    const int a0 = mesh->triangles[p.fa][p.ca];
    const int b0 = mesh->triangles[p.fb][p.cb];
    const int fa_c[2] = {p.ca, (p.ca + 1) % 3};
    const int fb_c[2] = {p.cb, (p.cb + 1) % 3};
    if (a0 == b0) {  // same direction
      corners.unite(3 * p.fa + fa_c[0], 3 * p.fb + fb_c[0]);
      corners.unite(3 * p.fa + fa_c[1], 3 * p.fb + fb_c[1]);
    } else {  // opposite direction
      corners.unite(3 * p.fa + fa_c[0], 3 * p.fb + fb_c[1]);
      corners.unite(3 * p.fa + fa_c[1], 3 * p.fb + fb_c[0]);
    }
  }
  std::vector<int> class_vertex(3 * nf, -1);
  std::vector<char> vertex_used(mesh->positions.size(), 0);
  int copies = 0;
  for (int c = 0; c < 3 * nf; ++c) {
    const int root = corners.find(c);
    int& v = class_vertex[root];
    if (v < 0) {
      const int original = mesh->triangles[c / 3][c % 3];
      if (!vertex_used[original]) {
        vertex_used[original] = 1;
        v = original;
      } else {
        v = static_cast<int>(mesh->positions.size());
        mesh->positions.push_back(mesh->positions[original]);
        vertex_used.push_back(1);
        ++copies;
      }
    }
  }
  for (int c = 0; c < 3 * nf; ++c) mesh->triangles[c / 3][c % 3] = class_vertex[corners.find(c)];
  return copies;
}

double signedVolume(const TriangleMesh& mesh, const std::vector<int>& faces) {
  double volume = 0;
  for (int f : faces) {
    const auto& t = mesh.triangles[f];
    volume += mesh.positions[t[0]].dot(mesh.positions[t[1]].cross(mesh.positions[t[2]]));
  }
  return volume / 6.0;
}

}  // namespace

TriangleMesh clean(const TriangleMesh& soup, RepairReport* report_out, const CleanOptions& options,
                   Topology* topology_out) {
  RepairReport report;
  for (const Vec3& p : soup.positions)
    if (!p.allFinite()) throw InvalidInputError("vertex coordinate is not finite");
  for (const auto& t : soup.triangles)
    for (int v : t)
      if (v < 0 || v >= soup.numVertices()) throw InvalidInputError("face index out of range");
  if (soup.triangles.empty()) throw InvalidInputError("no triangles");

  // Work on the referenced vertices only, so the diagonal ignores stray points.
  std::vector<char> used(soup.positions.size(), 0);
  for (const auto& t : soup.triangles)
    for (int v : t) used[v] = 1;
  std::vector<Vec3> referenced;
  for (size_t i = 0; i < used.size(); ++i)
    if (used[i]) referenced.push_back(soup.positions[i]);
  const double diagonal = boundingBox(referenced).diagonal();
  if (!(diagonal > 0) || !std::isfinite(diagonal))
    throw InvalidInputError(diagonal > 0 ? "coordinates too large (bounding box overflows)"
                                         : "all vertices coincide (zero-size mesh)");

  // 1. Weld.
  const std::vector<int> rep = weldVertices(soup.positions, used, options.weld_tolerance * diagonal);
  for (size_t i = 0; i < rep.size(); ++i) report.welded_vertices += used[i] && rep[i] != int(i);

  // 2. Degenerate and duplicate faces.
  TriangleMesh mesh;
  mesh.positions = soup.positions;
  // Areas in units of the diagonal: squares of tiny (1e-160) or huge coordinates
  // would underflow or overflow.
  const double min_area = options.min_area;
  std::vector<std::array<int, 3>> kept;
  kept.reserve(soup.triangles.size());
  for (const auto& t : soup.triangles) {
    const std::array<int, 3> w = {rep[t[0]], rep[t[1]], rep[t[2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) {
      ++report.degenerate_faces;
      continue;
    }
    const Vec3& a = mesh.positions[w[0]];
    const double area =
        0.5 * ((mesh.positions[w[1]] - a) / diagonal).cross((mesh.positions[w[2]] - a) / diagonal).norm();
    if (!(area > min_area)) {
      ++report.degenerate_faces;
      continue;
    }
    kept.push_back(w);
  }
  // Duplicates: sort faces by their sorted corners, keep the first of each run.
  std::vector<std::pair<std::array<int, 3>, int>> order(kept.size());
  for (size_t f = 0; f < kept.size(); ++f) {
    std::array<int, 3> sorted = kept[f];
    std::sort(sorted.begin(), sorted.end());
    order[f] = {sorted, static_cast<int>(f)};
  }
  std::sort(order.begin(), order.end());
  std::vector<char> duplicate(kept.size(), 0);
  for (size_t i = 1; i < order.size(); ++i)
    if (order[i].first == order[i - 1].first) duplicate[order[i].second] = 1;
  for (size_t f = 0; f < kept.size(); ++f) {
    if (duplicate[f]) ++report.duplicate_faces;
    else mesh.triangles.push_back(kept[f]);
  }
  if (mesh.triangles.empty()) throw InvalidInputError("no triangles left after removing degenerate faces");

  // 3. Manifold edges and vertices: keep at most one pair of faces per edge,
  // then give every fan of faces around a vertex its own vertex copy. Faces
  // that still end up on an over-full edge are dropped. 4. Orientation.
  std::vector<char> drop(mesh.triangles.size(), 0);
  std::vector<uint64_t> cut_edges;  // edges that must not join faces (orientation conflicts)
  bool counted_nonmanifold = false;
  for (int round = 0;; ++round) {
    std::vector<EdgeUse> uses = collectEdges(mesh.triangles, mesh.numVertices());
    std::vector<Pair> pairs;
    bool overfull = false;
    int nonmanifold_edges = 0;
    for (size_t i = 0; i < uses.size();) {
      size_t j = i;
      while (j < uses.size() && uses[j].key == uses[i].key) ++j;
      const size_t n = j - i;
      const bool cut = std::binary_search(cut_edges.begin(), cut_edges.end(), uses[i].key);
      if (n == 2 && !cut) {
        pairs.push_back({uses[i].face, uses[i].corner, uses[i + 1].face, uses[i + 1].corner});
      } else if (n > 2) {
        ++nonmanifold_edges;
        overfull = true;
        if (round >= 2) {
          // Splitting did not separate them: keep two faces, drop the rest.
          for (size_t k = i + 2; k < j; ++k) drop[uses[k].face] = 1;
        } else if (!cut) {
          // Keep the first face with a partner of opposite direction (a consistent pair).
          const EdgeUse& first = uses[i];
          const int first_from = mesh.triangles[first.face][first.corner];
          size_t partner = i + 1;
          for (size_t k = i + 1; k < j; ++k)
            if (mesh.triangles[uses[k].face][uses[k].corner] != first_from) {
              partner = k;
              break;
            }
          pairs.push_back({first.face, first.corner, uses[partner].face, uses[partner].corner});
        }
      }
      i = j;
    }
    if (!counted_nonmanifold) {
      report.nonmanifold_edges = nonmanifold_edges;
      counted_nonmanifold = true;
    }
    if (round >= 2 && overfull) {
      TriangleMesh kept;
      kept.positions = mesh.positions;
      for (int f = 0; f < mesh.numFaces(); ++f)
        if (drop[f]) ++report.nonmanifold_faces_dropped;
        else kept.triangles.push_back(mesh.triangles[f]);
      mesh = std::move(kept);
      drop.assign(mesh.triangles.size(), 0);
      continue;
    }
    const int copies = splitFans(&mesh, pairs);
    report.split_vertices += copies;
    if (overfull) continue;

    // Orientation by breadth-first search over paired edges. Without split
    // vertices the faces are unchanged, and so are their edges.
    if (copies > 0) uses = collectEdges(mesh.triangles, mesh.numVertices());
    const int nf = mesh.numFaces();
    // Flat adjacency: after splitting every face has at most 3 neighbours,
    // (neighbour, same direction?) per side, -1 for none.
    std::vector<std::array<std::pair<int, bool>, 3>> adjacency(nf);
    for (auto& a : adjacency) a.fill({-1, false});
    for (size_t i = 0; i + 1 < uses.size(); ++i) {
      if (uses[i].key != uses[i + 1].key) continue;
      const int fa = uses[i].face, fb = uses[i + 1].face;
      const bool same = mesh.triangles[fa][uses[i].corner] == mesh.triangles[fb][uses[i + 1].corner];
      adjacency[fa][uses[i].corner] = {fb, same};
      adjacency[fb][uses[i + 1].corner] = {fa, same};
      ++i;
    }
    std::vector<int> flip(nf, -1);
    std::vector<uint64_t> conflicts;
    std::vector<int> queue;
    std::vector<std::vector<int>> components;
    for (int seed = 0; seed < nf; ++seed) {
      if (flip[seed] >= 0) continue;
      flip[seed] = 0;
      queue.assign(1, seed);
      for (size_t q = 0; q < queue.size(); ++q) {
        const int f = queue[q];
        for (auto [g, same] : adjacency[f]) {
          if (g < 0) continue;
          const int want = flip[f] ^ (same ? 1 : 0);
          if (flip[g] < 0) {
            flip[g] = want;
            queue.push_back(g);
          } else if (flip[g] != want) {
            // Non-orientable: find the shared edge and cut it.
            for (int a = 0; a < 3; ++a)
              for (int b = 0; b < 3; ++b)
                if (edgeKey(mesh.triangles[f][a], mesh.triangles[f][(a + 1) % 3]) ==
                    edgeKey(mesh.triangles[g][b], mesh.triangles[g][(b + 1) % 3]))
                  conflicts.push_back(edgeKey(mesh.triangles[f][a], mesh.triangles[f][(a + 1) % 3]));
          }
        }
      }
      components.push_back(queue);
    }
    if (!conflicts.empty() && round < 8) {
      cut_edges.insert(cut_edges.end(), conflicts.begin(), conflicts.end());
      std::sort(cut_edges.begin(), cut_edges.end());
      cut_edges.erase(std::unique(cut_edges.begin(), cut_edges.end()), cut_edges.end());
      continue;
    }
    for (int f = 0; f < nf; ++f)
      if (flip[f]) std::swap(mesh.triangles[f][1], mesh.triangles[f][2]);
    // Closed components face outwards; open ones keep the majority's orientation.
    for (const std::vector<int>& comp : components) {
      int flipped = 0;
      for (int f : comp) flipped += flip[f];
      bool closed = true;
      for (int f : comp)
        for (const auto& side : adjacency[f]) closed &= side.first >= 0;
      const bool invert = closed ? signedVolume(mesh, comp) < 0 : 2 * flipped > int(comp.size());
      if (invert) {
        for (int f : comp) std::swap(mesh.triangles[f][1], mesh.triangles[f][2]);
        flipped = static_cast<int>(comp.size()) - flipped;
      }
      report.flipped_faces += flipped;
    }
    break;
  }

  // 5. Unreferenced vertices.
  // Keep the input's vertex order (split copies come last).
  std::vector<int> remap(mesh.positions.size(), -1);
  for (const auto& t : mesh.triangles)
    for (int v : t) remap[v] = 0;
  TriangleMesh result;
  for (size_t v = 0; v < remap.size(); ++v)
    if (remap[v] == 0) {
      remap[v] = result.numVertices();
      result.positions.push_back(mesh.positions[v]);
    }
  for (auto& t : mesh.triangles)
    for (int& v : t) v = remap[v];
  result.triangles = std::move(mesh.triangles);
  // Vertices of the input that no face used, or that welding merged away, are gone.
  int input_used = 0;
  for (char u : used) input_used += u;
  report.unreferenced_vertices = soup.numVertices() - input_used;

  Topology topology(result);  // also asserts the result is manifold and oriented
  report.components = topology.numComponents();
  report.boundary_loops = static_cast<int>(topology.boundaryLoops().size());
  if (report_out) *report_out = report;
  if (topology_out) *topology_out = std::move(topology);
  return result;
}

}  // namespace aq
