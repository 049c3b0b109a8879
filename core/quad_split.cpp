#include "quad_split.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "edge_sort.h"
#include "errors.h"
#include "quad_pairing.h"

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

// Newell's normal of face f (mesh.h).
Vec3 polygonNormal(const PolygonMesh& mesh, int f) {
  return aq::polygonNormal(mesh.positions, mesh.face(f), mesh.faceSize(f));
}

// A new point q onto the surface: its closest point there, unless that lies
// farther than max_move from q or on a sheet facing the other way than
// `normal` (then q itself). `hint` carries the last face found.
Vec3 placeOnSurface(const AabbTree& tree, const TriangleMesh& surface, const Vec3& q,
                    const Vec3& normal, double max_move, int* hint) {
  const ClosestPoint closest = tree.closestPoint(q, *hint);
  if (closest.face < 0) return q;
  *hint = closest.face;
  const auto& t = surface.triangles[closest.face];
  const Vec3 surface_normal = (surface.positions[t[1]] - surface.positions[t[0]])
                                  .cross(surface.positions[t[2]] - surface.positions[t[0]]);
  // Where the triangle is degenerate its normal cannot tell.
  const bool same_side = surface_normal.dot(normal) > 0 || surface_normal.isZero(0);
  return same_side && closest.distance() <= max_move ? closest.point : q;
}

// The edges that get a midpoint so that every face has an even number of
// corners (a T-join of the odd faces), and the triangle pairs to merge
// (their shared edge). Per edge: its sides (one or two).
struct PureQuadPlan {
  std::vector<char> split;     // per edge
  std::vector<int> merge;      // edges between two triangles to remove
  std::vector<int> edge_of_side;
  std::vector<std::array<int, 2>> edge_sides;  // side indices, -1 where none
  std::vector<int> face_of_side;
  int num_edges = 0;
};

// Marks plan->split so that every odd face inside the region gains one
// corner and every face a path crosses two: the odd faces joined in pairs,
// or to a boundary edge, by paths across the region's faces.
void splitEdgesOnPaths(const PolygonMesh& mesh, const std::vector<char>* region,
                       PureQuadPlan* out) {
  PureQuadPlan& plan = *out;
  const int nf = mesh.numFaces();
  const std::vector<int>& face_of_side = plan.face_of_side;
  plan.split.assign(plan.num_edges, 0);
  std::vector<char> open(nf, 0);  // an odd face not yet joined
  // Outside the region (when given) nothing changes: no face there is joined
  // and no path crosses it.
  auto inside = [&](int f) { return !region || (*region)[f]; };
  for (int f = 0; f < nf; ++f) open[f] = inside(f) && mesh.faceSize(f) % 2;
  // The other face on interior edge e of f.
  auto otherFace = [&](int f, int e) {
    const auto& sides = plan.edge_sides[e];
    return face_of_side[sides[0]] == f ? face_of_side[sides[1]] : face_of_side[sides[0]];
  };
  // The face across edge e from f, or -1 (boundary, or outside the region).
  auto across = [&](int f, int e) {
    if (plan.edge_sides[e][1] < 0) return -1;
    const int g = otherFace(f, e);
    return g == f || !inside(g) ? -1 : g;
  };
  // A boundary edge of f, or -1.
  auto boundaryEdgeOf = [&](int f) {
    for (int i = 0; i < mesh.faceSize(f); ++i) {
      const int e = plan.edge_of_side[mesh.offsets[f] + i];
      if (plan.edge_sides[e][1] < 0) return e;
    }
    return -1;
  };
  std::vector<int> parent_edge(nf, -1), seen(nf, -1);
  std::deque<std::pair<int, int>> queue;  // (face, faces away from the search's start)
  int searches = 0;
  // Breadth-first across interior edges from s. visit(g, steps) is called for
  // every face reached and returns true to stop; the search stops anyway
  // past max_steps faces away.
  auto search = [&](int s, int max_steps, const auto& visit) {
    ++searches;
    queue.clear();
    queue.push_back({s, 0});
    seen[s] = searches;
    parent_edge[s] = -1;
    while (!queue.empty()) {
      const auto [f, k] = queue.front();
      queue.pop_front();
      if (k >= max_steps) continue;
      for (int i = 0; i < mesh.faceSize(f); ++i) {
        const int e = plan.edge_of_side[mesh.offsets[f] + i];
        const int g = across(f, e);
        if (g < 0 || seen[g] == searches) continue;
        seen[g] = searches;
        parent_edge[g] = e;
        if (visit(g, k + 1)) return;
        queue.push_back({g, k + 1});
      }
    }
  };
  auto toggleBack = [&](int s, int f) {
    while (f != s) {
      const int e = parent_edge[f];
      plan.split[e] ^= 1;
      f = otherFace(f, e);
    }
  };
  // Odd faces are paired nearest first over the whole mesh (pairing each in
  // turn with its nearest open one left later faces with far partners: 2.5-3
  // midpoints per odd face on the shared models at 1000 vertices). A face
  // near a boundary may take a midpoint on it instead. The cost is the
  // midpoints a face adds, doubled: k for a pair k faces apart, 2 (k + 1)
  // for a boundary edge on a face k away.
  constexpr int kCandidates = 4, kNearSteps = 12;
  std::vector<std::tuple<int, int, int, int>> options;  // (cost, a, b or -1, boundary edge)
  for (int s = 0; s < nf; ++s) {
    if (!open[s]) continue;
    int found = 0, boundary = boundaryEdgeOf(s);
    if (boundary >= 0) options.emplace_back(2, s, -1, boundary);
    search(s, kNearSteps, [&](int g, int steps) {
      if (open[g] && g > s) options.emplace_back(steps, s, g, -1);
      if (boundary < 0 && (boundary = boundaryEdgeOf(g)) >= 0)
        options.emplace_back(2 * (steps + 1), s, -1, boundary);
      return open[g] && ++found >= kCandidates && boundary >= 0;
    });
  }
  std::sort(options.begin(), options.end());
  for (const auto& option : options) {
    // Plain copies: a lambda may not capture a structured binding in C++17.
    const int cost = std::get<0>(option), a = std::get<1>(option), b = std::get<2>(option),
              edge = std::get<3>(option);
    if (!open[a] || (b >= 0 && !open[b])) continue;
    open[a] = 0;
    if (b >= 0) {
      search(a, cost, [&](int g, int) { return g == b; });
      open[b] = 0;
      toggleBack(a, b);
    } else {
      const int f = face_of_side[plan.edge_sides[edge][0]];
      search(a, cost / 2, [&](int g, int) { return g == f; });
      toggleBack(a, f);
      plan.split[edge] ^= 1;
    }
  }
  // The rest: the nearest open face at any distance, else the nearest boundary edge.
  for (int s = 0; s < nf; ++s) {
    if (!open[s]) continue;
    int found = -1, boundary_face = -1, boundary_edge = -1;
    auto noteBoundary = [&](int f) {
      if (boundary_face >= 0) return;
      boundary_edge = boundaryEdgeOf(f);
      if (boundary_edge >= 0) boundary_face = f;
    };
    noteBoundary(s);
    search(s, nf, [&](int g, int) {
      noteBoundary(g);
      if (open[g]) found = g;
      return found >= 0;
    });
    if (found >= 0) {
      open[s] = open[found] = 0;
      toggleBack(s, found);
    } else if (boundary_face >= 0) {
      // parent_edge still leads back from boundary_face: it was reached by this search.
      open[s] = 0;
      toggleBack(s, boundary_face);
      plan.split[boundary_edge] ^= 1;
    }
    // Neither: a closed part with an odd count of odd faces cannot happen on a
    // manifold mesh; the face stays as it is.
  }
}

PureQuadPlan planPureQuads(const PolygonMesh& mesh, const std::vector<char>* region) {
  PureQuadPlan plan;
  plan.edge_of_side = sideEdges(mesh, &plan.num_edges);
  const int nf = mesh.numFaces();
  plan.edge_sides.assign(plan.num_edges, {-1, -1});
  plan.face_of_side.assign(mesh.indices.size(), -1);
  std::vector<int>& face_of_side = plan.face_of_side;
  for (int f = 0; f < nf; ++f)
    for (int i = 0; i < mesh.faceSize(f); ++i) {
      const int side = mesh.offsets[f] + i;
      face_of_side[side] = f;
      auto& s = plan.edge_sides[plan.edge_of_side[side]];
      (s[0] < 0 ? s[0] : s[1]) = side;  // a third side (non-manifold) is ignored
    }
  splitEdgesOnPaths(mesh, region, &plan);
  // Two triangles whose only midpoint is on the edge between them: one quad instead.
  auto onlySplitSide = [&](int f) {
    if (mesh.faceSize(f) != 3) return -1;
    int edge = -1, count = 0;
    for (int i = 0; i < 3; ++i) {
      const int e = plan.edge_of_side[mesh.offsets[f] + i];
      if (plan.split[e]) ++count, edge = e;
    }
    return count == 1 ? edge : -1;
  };
  // Only where the quad is a good one (QuadPairingOptions' bounds: two
  // triangles the pairing refused stay apart, joined by their midpoint).
  const QuadPairingOptions good;
  auto goodQuad = [&](int f, int side_f, int g, int side_g) {
    const int* c = mesh.face(f);
    const int i = side_f - mesh.offsets[f], j = side_g - mesh.offsets[g];
    const Vec3& a = mesh.positions[c[i]];
    const Vec3& b = mesh.positions[c[(i + 1) % 3]];
    const Vec3& x = mesh.positions[c[(i + 2) % 3]];
    const Vec3& y = mesh.positions[mesh.face(g)[(j + 2) % 3]];
    const Vec3 n1 = (b - a).cross(x - a), n2 = (a - b).cross(y - b);
    if (!(n1.norm() > 0 && n2.norm() > 0)) return false;
    if (std::atan2(n1.cross(n2).norm(), n1.dot(n2)) > good.max_fold) return false;
    // Convex: a and b on either side of the other diagonal.
    if ((y - x).cross(a - x).dot((y - x).cross(b - x)) >= 0) return false;
    const Vec3 q[4] = {x, a, y, b};
    for (int k = 0; k < 4; ++k) {
      const Vec3 u = q[(k + 3) % 4] - q[k], v = q[(k + 1) % 4] - q[k];
      const double corner = std::atan2(u.cross(v).norm(), u.dot(v));
      if (corner < good.min_corner || corner > good.max_corner) return false;
    }
    return true;
  };
  for (int e = 0; e < plan.num_edges; ++e) {
    const auto& sides = plan.edge_sides[e];
    if (!plan.split[e] || sides[1] < 0) continue;
    const int f = face_of_side[sides[0]], g = face_of_side[sides[1]];
    if (f != g && onlySplitSide(f) == e && onlySplitSide(g) == e &&
        goodQuad(f, sides[0], g, sides[1])) {
      plan.split[e] = 0;
      plan.merge.push_back(e);
    }
  }
  return plan;
}

// Each triangle with a corner of at least min_corner (radians) joins the
// quad across its opposite side, which becomes a pentagon with that corner
// on its side; a quad takes one. A line that ended at a crossing line leaves
// such a corner on the cell across (a T-vertex), and the pentagon is cut
// into a quad and this flat triangle: as pure quads the triangle took a
// midpoint on a side to become a quad with a corner near 180°, where the
// pentagon's midpoint opposite its T-vertex cuts it into two good quads.
void mergeFlatTriangles(PolygonMesh* mesh, std::vector<char>* flags, double min_corner) {
  const int nf = mesh->numFaces();
  const bool with_flags = flags && !flags->empty();
  const std::map<std::pair<int, int>, int> face_of_edge = facesOfDirectedEdges(*mesh);
  std::vector<int> taken_by(nf, -1);  // per quad: the triangle it takes
  std::vector<int> flat_corner(nf, -1);
  for (int f = 0; f < nf; ++f) {
    if (mesh->faceSize(f) != 3) continue;
    const int* c = mesh->face(f);
    for (int i = 0; i < 3; ++i) {
      const Vec3 u = mesh->positions[c[(i + 2) % 3]] - mesh->positions[c[i]];
      const Vec3 v = mesh->positions[c[(i + 1) % 3]] - mesh->positions[c[i]];
      if (std::atan2(u.cross(v).norm(), u.dot(v)) < min_corner) continue;
      // The opposite side runs c[i+1] → c[i+2]; the quad across runs it the other way.
      const auto it = face_of_edge.find({c[(i + 2) % 3], c[(i + 1) % 3]});
      if (it == face_of_edge.end() || it->second < 0) break;
      const int g = it->second;
      if (g == f || mesh->faceSize(g) != 4 || taken_by[g] >= 0 ||
          (with_flags && (*flags)[g] != (*flags)[f]))
        break;
      taken_by[g] = f;
      flat_corner[f] = i;
      break;
    }
  }
  PolygonMesh out;
  out.positions = mesh->positions;
  std::vector<char> out_flags;
  for (int f = 0; f < nf; ++f) {
    if (flat_corner[f] >= 0) continue;  // in its quad
    std::vector<int> ring(mesh->face(f), mesh->face(f) + mesh->faceSize(f));
    if (taken_by[f] >= 0) {
      const int t = taken_by[f], i = flat_corner[t];
      const int* c = mesh->face(t);
      // The quad runs c[i+2] → c[i+1]; the triangle's corner goes between them.
      ring.insert(std::find(ring.begin(), ring.end(), c[(i + 2) % 3]) + 1, c[i]);
    }
    out.addFace(ring);
    if (with_flags) out_flags.push_back((*flags)[f]);
  }
  *mesh = std::move(out);
  if (with_flags) *flags = std::move(out_flags);
}

}  // namespace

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
    int hint = -1;
    auto place = [&](size_t k, const Vec3& q) {
      return placeOnSurface(*tree, surface, q, normal[k], options.max_move * length[k], &hint);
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

int pureQuadVertexCount(const PolygonMesh& mesh, const QuadSplitOptions& options) {
  QuadSplitOptions counting = options;
  counting.surface = nullptr;
  counting.surface_tree = nullptr;
  return makePureQuads(mesh, nullptr, counting).numVertices();
}

PolygonMesh makePureQuads(const PolygonMesh& input, std::vector<char>* flags,
                          const QuadSplitOptions& options, bool flagged_only) {
  if (flagged_only && (!flags || static_cast<int>(flags->size()) != input.numFaces()))
    throw InvalidInputError("pure quads: flagged_only needs a flag per face");
  // The flat triangles go back into the quads they were cut from, and odd
  // faces a few faces apart join across the strip between them: no new point.
  PolygonMesh joined;
  if (!flagged_only) {
    joined = input;
    if (options.min_flat_corner < M_PI) mergeFlatTriangles(&joined, flags, options.min_flat_corner);
    if (options.max_strip_faces > 0)
      joinOddPolygons(&joined, flags, options.strip_cut, options.max_strip_faces);
  }
  const PolygonMesh& mesh = joined.numFaces() > 0 ? joined : input;
  const PureQuadPlan plan = planPureQuads(mesh, flagged_only ? flags : nullptr);
  const std::vector<int>& face_of_side = plan.face_of_side;
  const int nv = mesh.numVertices(), nf = mesh.numFaces();
  PolygonMesh out;
  out.positions = mesh.positions;
  // A midpoint per split edge; where one side is a triangle the point moves
  // a quarter of the way to its third corner (the quad it makes is not flat there).
  std::vector<int> midpoint(plan.num_edges, -1);
  for (int e = 0; e < plan.num_edges; ++e) {
    if (!plan.split[e]) continue;
    const int side = plan.edge_sides[e][0];
    const int f = face_of_side[side], i = side - mesh.offsets[f], n = mesh.faceSize(f);
    Vec3 p = 0.5 * (mesh.positions[mesh.face(f)[i]] + mesh.positions[mesh.face(f)[(i + 1) % n]]);
    int triangles = 0;
    Vec3 towards = Vec3::Zero();
    for (int sk : plan.edge_sides[e]) {
      if (sk < 0) continue;
      const int g = face_of_side[sk], j = sk - mesh.offsets[g];
      if (mesh.faceSize(g) != 3) continue;
      int split_sides = 0;
      for (int c = 0; c < 3; ++c) split_sides += plan.split[plan.edge_of_side[mesh.offsets[g] + c]];
      if (split_sides != 1) continue;  // not a triangle turned quad
      ++triangles;
      towards += mesh.positions[mesh.face(g)[(j + 2) % 3]] - p;
    }
    if (triangles == 1) p += 0.25 * towards;
    midpoint[e] = out.numVertices();
    out.positions.push_back(p);
  }
  // Faces with their midpoints; merged triangle pairs as one quad.
  std::vector<char> merged_edge(plan.num_edges, 0);
  for (int e : plan.merge) merged_edge[e] = 1;
  std::vector<char> done(nf, 0), out_flags;
  const bool with_flags = flags && !flags->empty();
  for (int f = 0; f < nf; ++f) {
    if (done[f]) continue;
    const int n = mesh.faceSize(f);
    const int* c = mesh.face(f);
    const char flag = with_flags ? (*flags)[f] : 0;
    int merge_side = -1;
    for (int i = 0; i < n; ++i)
      if (merged_edge[plan.edge_of_side[mesh.offsets[f] + i]]) merge_side = i;
    if (merge_side >= 0) {
      // Triangle (a, b, x) with the shared edge a→b and the other (b, a, y): quad (x, a, y, b).
      const int side = mesh.offsets[f] + merge_side;
      const int e = plan.edge_of_side[side];
      const int other = plan.edge_sides[e][0] == side ? plan.edge_sides[e][1] : plan.edge_sides[e][0];
      const int g = face_of_side[other], j = other - mesh.offsets[g];
      const int a = c[merge_side], b = c[(merge_side + 1) % 3], x = c[(merge_side + 2) % 3];
      out.addFace({x, a, mesh.face(g)[(j + 2) % 3], b});
      out_flags.push_back(flag || (with_flags && (*flags)[g]));
      done[f] = done[g] = 1;
      continue;
    }
    std::vector<int> ring;
    for (int i = 0; i < n; ++i) {
      ring.push_back(c[i]);
      const int e = plan.edge_of_side[mesh.offsets[f] + i];
      if (plan.split[e]) ring.push_back(midpoint[e]);
    }
    out.addFace(ring);
    out_flags.push_back(flag);
  }
  cutPolygonsIntoQuads(&out, &out_flags);
  // What no diagonal cut and no star-shaped fan took: quads around a centre
  // point all the same (new edges only meet the new point, so none can
  // repeat an edge), the straightest corners in the quads' middles.
  PolygonMesh pure;
  pure.positions = std::move(out.positions);
  std::vector<char> pure_flags;
  for (int f = 0; f < out.numFaces(); ++f) {
    const int n = out.faceSize(f);
    const int* c = out.face(f);
    if (n <= 4 || n % 2 == 1 || (flagged_only && !out_flags[f])) {
      pure.addFace(std::vector<int>(c, c + n));
      pure_flags.push_back(out_flags[f]);
      continue;
    }
    Vec3 centre = Vec3::Zero();
    for (int i = 0; i < n; ++i) centre += pure.positions[c[i]];
    double straight[2] = {0, 0};
    for (int i = 0; i < n; ++i) {
      const Vec3 u = pure.positions[c[i]] - pure.positions[c[(i + n - 1) % n]];
      const Vec3 v = pure.positions[c[(i + 1) % n]] - pure.positions[c[i]];
      const double turn = std::atan2(u.cross(v).norm(), u.dot(v));
      straight[i % 2] += turn;  // small turn: straight corner
    }
    const int offset = straight[1] <= straight[0] ? 0 : 1;  // odd positions are the middles
    const int centre_index = pure.numVertices();
    pure.positions.push_back(centre / n);
    for (int k = 0; k < n; k += 2) {
      const int i = offset + k;
      pure.addFace({c[i % n], c[(i + 1) % n], c[(i + 2) % n], centre_index});
      pure_flags.push_back(out_flags[f]);
    }
  }
  if (options.surface && !options.surface->triangles.empty() && pure.numVertices() > nv) {
    // The new points onto the surface, each near where it is, within
    // max_move times its edges' mean length and on a sheet facing its faces' way.
    const int added = pure.numVertices() - nv;
    std::vector<Vec3> normal(added, Vec3::Zero());
    std::vector<double> length(added, 0.0);
    std::vector<int> count(added, 0);
    for (int f = 0; f < pure.numFaces(); ++f) {
      const Vec3 fn = polygonNormal(pure, f);
      const int n = pure.faceSize(f);
      const int* c = pure.face(f);
      for (int i = 0; i < n; ++i) {
        if (c[i] < nv) continue;
        normal[c[i] - nv] += fn;
        length[c[i] - nv] += (pure.positions[c[(i + 1) % n]] - pure.positions[c[i]]).norm() +
                             (pure.positions[c[(i + n - 1) % n]] - pure.positions[c[i]]).norm();
        count[c[i] - nv] += 2;
      }
    }
    std::optional<AabbTree> own_tree;
    const AabbTree* tree = options.surface_tree;
    if (!tree) tree = &own_tree.emplace(*options.surface);
    const TriangleMesh& surface = *options.surface;
    int hint = -1;
    for (int k = 0; k < added; ++k)
      if (count[k] > 0)
        pure.positions[nv + k] = placeOnSurface(*tree, surface, pure.positions[nv + k], normal[k],
                                                options.max_move * length[k] / count[k], &hint);
  }
  if (flags) *flags = std::move(pure_flags);
  return pure;
}

}  // namespace aq
