#include "lines.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <unordered_map>
#include <utility>

#include "creases.h"
#include "errors.h"
#include "parallel.h"

namespace aq {

namespace {

// Iso-line (component c, level L) of chart B seen in chart A, with x_A = T x_B:
// component c_out of A at level L_out, and the sign s with
// x_A[c_out] − L_out = s (x_B[c] − L).
struct IsoMap {
  int c = 0;
  long level = 0;
  int sign = 1;
};

IsoMap mapIso(const FrameTransform& t, int c, long level) {
  IsoMap m;
  int comp = c;
  int sign = 1;
  for (int i = 0; i < t.r; ++i) {
    if (comp == 1) {
      comp = 0;
    } else {
      comp = 1;
      sign = -sign;
    }
  }
  m.c = comp;
  m.sign = sign;
  m.level = sign * level + t.k[comp];
  return m;
}

// Symbolic "value just above level" test in a vertex's own chart.
inline bool aboveOwn(double x, long level) { return x >= static_cast<double>(level); }

// Is x_A[c] (of the vertex v whose own coords are xv, with x_A = T x_v) above
// level L in chart A, under the perturbation x_v + ε in v's own chart?
bool aboveInChart(const Vec2& xv, const FrameTransform& t, int c, long level) {
  // Pull the level back to v's chart: x_A[c] − L = s (x_v[c'] − L').
  const FrameTransform inv = t.inverse();
  const IsoMap m = mapIso(inv, c, level);
  // x_v[m.c] − m.level = m.sign (x_A[c] − L)  ⇒  x_A[c] − L = m.sign (x_v[m.c] − m.level).
  const bool own = aboveOwn(xv[m.c], m.level);
  return m.sign > 0 ? own : !own;
}

struct Crossing {
  int edge = -1;
  double t = 0;    // from from(edgeHalfedge(edge))
  int family = 0;  // component in the chart of from(edgeHalfedge(edge))
  long level = 0;
  Vec3 pos;
  // Per side (0: face of edgeHalfedge, 1: face of its twin): segment id, or -1.
  std::array<int, 2> seg{-1, -1};
  std::array<int, 2> end_node{-1, -1};
};

struct Segment {
  int face = -1;
  int fam = 0;  // component in the face chart
  long level = 0;
  std::array<int, 2> cr{-1, -1};               // crossing ids
  std::array<double, 2> key{0, 0};             // border parameter k + t_h of each end (CCW)
  std::array<double, 2> other{0, 0};           // the other component's value at each end
  int line = -1, dir = 0;                      // traversing line, +1 when it runs cr[0] → cr[1]
  std::vector<std::pair<double, int>> protos;  // (τ from cr[0], proto id)
};

struct Proto {
  int face = -1;
  std::array<int, 2> seg{-1, -1};  // family 0 chord, family 1 chord
  Vec3 pos;
  int node = -1;
  std::array<int, 2> line{-1, -1}, index{-1, -1};
};

}  // namespace

double DenseLine::length() const {
  double len = 0;
  for (size_t i = 1; i < points.size(); ++i)
    len += (points[i].position - points[i - 1].position).norm();
  if (closed && points.size() > 1) len += (points.front().position - points.back().position).norm();
  return len;
}

int LineGraph::numInteriorLines() const {
  int n = 0;
  for (size_t i = 0; i < lines.size(); ++i)
    n += lines[i].removable && (lines[i].first_piece < 0 || lines[i].first_piece == int(i));
  return n;
}

NodeDirection LineGraph::step(const NodeDirection& d) const {
  const DenseLine& l = lines[d.line];
  const int n = static_cast<int>(l.nodes.size());
  int j = d.index + d.dir;
  if (l.closed) j = ((j % n) + n) % n;
  NodeDirection out;
  out.line = d.line;
  out.index = j;
  out.dir = -d.dir;
  return out;
}

std::vector<char> boundaryCorners(const std::vector<Vec3>& loop, double window,
                                  double corner_angle) {
  const int len = static_cast<int>(loop.size());
  std::vector<char> corner(len, 0);
  if (len < 3) return corner;
  // Arc length of every point along the loop.
  std::vector<double> arc(len, 0);
  for (int q = 1; q < len; ++q) arc[q] = arc[q - 1] + (loop[q] - loop[q - 1]).norm();
  const double perimeter = arc[len - 1] + (loop[0] - loop[len - 1]).norm();
  // A square hole keeps its four corners (a tolerance for the perimeter's rounding).
  window = std::min(window, perimeter / 4) * (1 - 1e-9);
  std::vector<std::pair<double, int>> candidates;  // (-turn, q)
  for (int q = 0; q < len; ++q) {
    const Vec3 u = loop[q] - loop[(q + len - 1) % len], w = loop[(q + 1) % len] - loop[q];
    const double turn = std::atan2(u.cross(w).norm(), u.dot(w));
    if (turn > corner_angle) candidates.push_back({-turn, q});
  }
  std::sort(candidates.begin(), candidates.end());
  std::set<double> kept;  // the kept corners' arc lengths
  auto farFromKept = [&](double at) {
    if (kept.empty()) return true;
    auto next = kept.lower_bound(at);
    // The nearest kept corners ahead and behind, around the loop.
    const double ahead = next != kept.end() ? *next - at : *kept.begin() + perimeter - at;
    const double behind =
        next != kept.begin() ? at - *std::prev(next) : at + perimeter - *kept.rbegin();
    return ahead >= window && behind >= window;
  };
  for (const auto& candidate : candidates) {
    const int q = candidate.second;
    if (!farFromKept(arc[q])) continue;
    kept.insert(arc[q]);
    corner[q] = 1;
  }
  return corner;
}

namespace {

// Marks the point nearest the middle of the longest stretch of `loop`
// between two marked corners (at least one is marked).
void addCornerInLongestGap(const std::vector<Vec3>& loop, std::vector<char>* corner) {
  const int len = static_cast<int>(loop.size());
  std::vector<double> arc(len + 1, 0);
  for (int q = 0; q < len; ++q) arc[q + 1] = arc[q] + (loop[(q + 1) % len] - loop[q]).norm();
  int first = 0;
  while (first < len && !(*corner)[first]) ++first;
  if (first == len) return;
  double best_gap = -1;
  int best = -1;
  for (int k = 0, from = first; k < len; ++k) {
    const int q = (first + k + 1) % len;
    if (!(*corner)[q]) continue;
    // The stretch from..q (around the loop): its middle point.
    const double start = arc[from], end = q > from ? arc[q] : arc[q] + arc[len];
    if (end - start > best_gap) {
      double mid = 0.5 * (start + end), nearest = 1e300;
      int at = -1;
      for (int j = (from + 1) % len; j != q; j = (j + 1) % len) {
        const double a = j > from ? arc[j] : arc[j] + arc[len];
        if (std::abs(a - mid) < nearest) nearest = std::abs(a - mid), at = j;
      }
      if (at >= 0) best_gap = end - start, best = at;
    }
    from = q;
  }
  if (best >= 0) (*corner)[best] = 1;
}

}  // namespace

LineGraph traceLines(const TriangleMesh& mesh, const Topology& topo, const Parameterization& param,
                     const LineOptions& options) {
  if (static_cast<int>(param.coords.size()) != mesh.numVertices() ||
      static_cast<int>(param.transform.size()) != topo.numHalfedges() ||
      static_cast<int>(param.singular.size()) != topo.numFaces())
    throw InvalidInputError("tracing: parameterization does not match the mesh");
  const int ne = topo.numEdges();
  const int nf = topo.numFaces();

  // ---- crossings, once per edge ------------------------------------------
  // This loop and the chords' run natively as two halves whose outputs are
  // joined in order (ids offset): the serial loop's result.
  std::vector<Crossing> cross, cross_high;
  std::vector<int> edge_begin(ne + 1, 0);
  const int mid_edge = inTwoHalves(ne, [&](int e0, int e1, int half) {
    std::vector<Crossing>& out = half ? cross_high : cross;
    for (int e = e0; e < e1; ++e) {
      edge_begin[e] = static_cast<int>(out.size());
      const int h = topo.edgeHalfedge(e);
      const int i = topo.from(h), j = topo.to(h);
      const Vec2& xi = param.coords[i];
      const FrameTransform& tj = param.transform[h];
      const Vec2 xj = tj.apply(param.coords[j]);
      const FrameTransform id;
      for (int c = 0; c < 2; ++c) {
        const double a = xi[c], b = xj[c];
        const long lo = static_cast<long>(std::floor(std::min(a, b))) - 1;
        const long hi = static_cast<long>(std::ceil(std::max(a, b))) + 1;
        if (hi - lo > 1000000) throw ResourceLimitError("tracing: too many lines on one edge");
        for (long L = lo; L <= hi; ++L) {
          const bool ai = aboveInChart(param.coords[i], id, c, L);
          const bool bj = aboveInChart(param.coords[j], tj, c, L);
          if (ai == bj) continue;
          Crossing x;
          x.edge = e;
          x.family = c;
          x.level = L;
          x.t = b != a ? std::clamp((static_cast<double>(L) - a) / (b - a), 0.0, 1.0) : 0.5;
          x.pos = (1.0 - x.t) * mesh.positions[i] + x.t * mesh.positions[j];
          out.push_back(x);
        }
      }
    }
  });
  for (int e = mid_edge; e < ne; ++e) edge_begin[e] += static_cast<int>(cross.size());
  cross.insert(cross.end(), cross_high.begin(), cross_high.end());
  edge_begin[ne] = static_cast<int>(cross.size());

  // ---- chords per regular face ---------------------------------------------
  std::vector<char> singular(param.singular.begin(), param.singular.end());
  std::vector<Segment> segs;
  struct Entry {
    int fam;
    long level;
    int cr;
    double key;
    double other;
  };
  std::vector<std::vector<int>> face_segs(nf);
  std::vector<Segment> segs_high;
  int inconsistent_halves[2] = {0, 0};
  const int mid_face = inTwoHalves(nf, [&](int f0, int f1, int half) {
    std::vector<Segment>& out = half ? segs_high : segs;
    int& bad = inconsistent_halves[half];
    std::vector<Entry> entries;
    for (int f = f0; f < f1; ++f) {
      if (singular[f]) continue;
      entries.clear();
      const std::array<Vec2, 3> xf = param.faceCoords(topo, f);
      for (int k = 0; k < 3; ++k) {
        const int h = 3 * f + k;
        const int e = topo.edge(h);
        const bool forward = topo.edgeHalfedge(e) == h;
        const int corner = forward ? k : (k + 1) % 3;
        const FrameTransform t = param.cornerToFace(f, corner);
        for (int x = edge_begin[e]; x < edge_begin[e + 1]; ++x) {
          const IsoMap m = mapIso(t, cross[x].family, cross[x].level);
          const double th = forward ? cross[x].t : 1.0 - cross[x].t;
          const Vec2 val = (1.0 - th) * xf[k] + th * xf[(k + 1) % 3];
          entries.push_back({m.c, m.level, x, k + th, val[1 - m.c]});
        }
      }
      std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
        if (a.fam != b.fam) return a.fam < b.fam;
        if (a.level != b.level) return a.level < b.level;
        return a.key < b.key;
      });
      bool ok = true;
      for (size_t a = 0; a < entries.size(); a += 2) {
        if (a + 1 >= entries.size() || entries[a].fam != entries[a + 1].fam ||
            entries[a].level != entries[a + 1].level ||
            (a + 2 < entries.size() && entries[a + 2].fam == entries[a].fam &&
             entries[a + 2].level == entries[a].level)) {
          ok = false;
          break;
        }
      }
      if (!ok) {  // cannot happen with exact charts; treat as singular rather than fail
        singular[f] = 1;
        ++bad;
        continue;
      }
      for (size_t a = 0; a < entries.size(); a += 2) {
        Segment s;
        s.face = f;
        s.fam = entries[a].fam;
        s.level = entries[a].level;
        for (int q = 0; q < 2; ++q) {
          s.cr[q] = entries[a + q].cr;
          s.key[q] = entries[a + q].key;
          s.other[q] = entries[a + q].other;
        }
        face_segs[f].push_back(static_cast<int>(out.size()));
        out.push_back(s);
      }
    }
  });
  const int inconsistent = inconsistent_halves[0] + inconsistent_halves[1];
  for (int f = mid_face; f < nf; ++f)
    for (int& id : face_segs[f]) id += static_cast<int>(segs.size());
  segs.insert(segs.end(), std::make_move_iterator(segs_high.begin()),
              std::make_move_iterator(segs_high.end()));
  for (int s = 0; s < static_cast<int>(segs.size()); ++s) {
    for (int q = 0; q < 2; ++q) {
      Crossing& x = cross[segs[s].cr[q]];
      const int side = Topology::face(topo.edgeHalfedge(x.edge)) == segs[s].face ? 0 : 1;
      x.seg[side] = s;
    }
  }
  auto sideFace = [&](const Crossing& x, int side) {
    const int h = topo.edgeHalfedge(x.edge);
    if (side == 0) return Topology::face(h);
    const int tw = topo.twin(h);
    return tw >= 0 ? Topology::face(tw) : -1;
  };

  // ---- intersections (chord end points interleave along the face border) ----
  std::vector<Proto> protos;
  for (int f = 0; f < nf; ++f) {
    for (int sa : face_segs[f]) {
      if (segs[sa].fam != 0) continue;
      for (int sb : face_segs[f]) {
        if (segs[sb].fam != 1) continue;
        const Segment& A = segs[sa];
        const Segment& B = segs[sb];
        const double lo = std::min(A.key[0], A.key[1]), hi = std::max(A.key[0], A.key[1]);
        const bool in0 = B.key[0] > lo && B.key[0] < hi;
        const bool in1 = B.key[1] > lo && B.key[1] < hi;
        if (in0 == in1) continue;
        // Along A the φ value runs linearly from other[0] to other[1].
        const double dA = A.other[1] - A.other[0];
        const double tauA =
            dA != 0 ? std::clamp((static_cast<double>(B.level) - A.other[0]) / dA, 0.0, 1.0) : 0.5;
        const double dB = B.other[1] - B.other[0];
        const double tauB =
            dB != 0 ? std::clamp((static_cast<double>(A.level) - B.other[0]) / dB, 0.0, 1.0) : 0.5;
        Proto p;
        p.face = f;
        p.seg = {sa, sb};
        p.pos = (1.0 - tauA) * cross[A.cr[0]].pos + tauA * cross[A.cr[1]].pos;
        const int id = static_cast<int>(protos.size());
        protos.push_back(p);
        segs[sa].protos.emplace_back(tauA, id);
        segs[sb].protos.emplace_back(tauB, id);
      }
    }
  }

  // ---- clusters of singular faces ------------------------------------------
  // A cluster that is a disk away from the boundary (one border cycle, Euler
  // characteristic 1) gets one Singularity node; the cyclic order of the
  // lines ending there is their order along the cluster's border cycle.
  std::vector<int> cluster_of(nf, -1);
  struct Cluster {
    bool simple = false;
    int node = -1;
    int face = -1;
    Vec3 centre = Vec3::Zero();
    std::map<int, int> border_pos;  // border halfedge → position along the cycle
    std::vector<std::pair<double, NodeDirection>> ends;
  };
  std::vector<Cluster> clusters;
  if (options.connect_singularities) {
    std::vector<int> stack, faces;
    for (int f0 = 0; f0 < nf; ++f0) {
      if (!singular[f0] || cluster_of[f0] >= 0) continue;
      const int cid = static_cast<int>(clusters.size());
      clusters.emplace_back();
      faces.clear();
      stack.assign(1, f0);
      cluster_of[f0] = cid;
      bool touches_boundary = false;
      while (!stack.empty()) {
        const int f = stack.back();
        stack.pop_back();
        faces.push_back(f);
        for (int k = 0; k < 3; ++k) {
          const int tw = topo.twin(3 * f + k);
          if (tw < 0) {
            touches_boundary = true;
            continue;
          }
          const int g = Topology::face(tw);
          if (singular[g] && cluster_of[g] < 0) {
            cluster_of[g] = cid;
            stack.push_back(g);
          }
        }
      }
      Cluster& cl = clusters[cid];
      cl.face = f0;
      for (int f : faces)
        for (int k = 0; k < 3; ++k)
          cl.centre += mesh.positions[topo.from(3 * f + k)] / (3.0 * faces.size());
      if (touches_boundary) continue;
      std::vector<int> border;
      std::vector<int> verts, edges;
      for (int f : faces)
        for (int k = 0; k < 3; ++k) {
          const int h = 3 * f + k;
          verts.push_back(topo.from(h));
          edges.push_back(topo.edge(h));
          if (cluster_of[Topology::face(topo.twin(h))] != cid) border.push_back(h);
        }
      std::sort(verts.begin(), verts.end());
      std::sort(edges.begin(), edges.end());
      const long chi = static_cast<long>(std::unique(verts.begin(), verts.end()) - verts.begin()) -
                       static_cast<long>(std::unique(edges.begin(), edges.end()) - edges.begin()) +
                       static_cast<long>(faces.size());
      if (chi != 1 || border.empty()) continue;
      // Walk the border cycle: after h, turn around to(h) inside the cluster.
      int h = border[0], pos = 0;
      do {
        cl.border_pos[h] = pos++;
        int g = Topology::next(h);
        while (cluster_of[Topology::face(topo.twin(g))] == cid) g = Topology::next(topo.twin(g));
        h = g;
      } while (h != border[0] && pos <= static_cast<int>(border.size()));
      cl.simple = pos == static_cast<int>(border.size()) && h == border[0];
    }
  }
  auto simpleCluster = [&](int f) {
    return f >= 0 && cluster_of[f] >= 0 && clusters[cluster_of[f]].simple ? cluster_of[f] : -1;
  };

  // ---- whole lines ----------------------------------------------------------
  LineGraph graph;
  graph.spacing = param.spacing;
  graph.inconsistent_faces = inconsistent;
  std::vector<char> visited(cross.size(), 0);
  auto otherEnd = [&](int s, int c) { return segs[s].cr[0] == c ? segs[s].cr[1] : segs[s].cr[0]; };
  auto sideOf = [&](int c, int s) { return cross[c].seg[0] == s ? 0 : 1; };

  for (int c0 = 0; c0 < static_cast<int>(cross.size()); ++c0) {
    if (visited[c0]) continue;
    // Walk from c0 through side 0, then (if open) through side 1.
    std::vector<int> fwd_cr, fwd_seg;  // crossings after c0 and the segments leading to them
    bool closed = false;
    int fwd_end_side = -1;  // side of the last crossing where the line ends
    {
      int cur = c0, side = 0;
      visited[c0] = 1;
      while (true) {
        const int s = cross[cur].seg[side];
        if (s < 0) {
          fwd_end_side = side;
          break;
        }
        const int nx = otherEnd(s, cur);
        fwd_seg.push_back(s);
        if (nx == c0) {
          closed = true;
          break;
        }
        fwd_cr.push_back(nx);
        visited[nx] = 1;
        side = 1 - sideOf(nx, s);
        cur = nx;
      }
    }
    std::vector<int> bwd_cr, bwd_seg;
    int bwd_end_side = -1;
    if (!closed) {
      int cur = c0, side = 1;
      while (true) {
        const int s = cross[cur].seg[side];
        if (s < 0) {
          bwd_end_side = side;
          break;
        }
        const int nx = otherEnd(s, cur);
        bwd_seg.push_back(s);
        bwd_cr.push_back(nx);
        visited[nx] = 1;
        side = 1 - sideOf(nx, s);
        cur = nx;
      }
    }
    // Sequence x_0 .. x_m and segments s_0 .. s_{m-1} (closed: s_m back to x_0).
    std::vector<int> xs, ss;
    for (int q = static_cast<int>(bwd_cr.size()) - 1; q >= 0; --q) {
      xs.push_back(bwd_cr[q]);
      ss.push_back(bwd_seg[q]);
    }
    xs.push_back(c0);
    for (size_t q = 0; q < fwd_seg.size(); ++q) {
      ss.push_back(fwd_seg[q]);
      if (q < fwd_cr.size()) xs.push_back(fwd_cr[q]);
    }
    if (!closed) {
      // A piece with both ends in the same singular cluster and no crossing
      // in between would only be a loop at its Singularity node: skip it.
      const int cb = simpleCluster(sideFace(cross[xs.front()], bwd_end_side));
      const int ce = simpleCluster(sideFace(cross[xs.back()], fwd_end_side));
      bool any_cross = false;
      for (int sg : ss) any_cross = any_cross || !segs[sg].protos.empty();
      if (cb >= 0 && cb == ce && !any_cross) continue;
    }
    const int lid = static_cast<int>(graph.lines.size());
    graph.lines.emplace_back();
    DenseLine& line = graph.lines.back();
    line.closed = closed;
    line.family = cross[xs[0]].family;
    // Key of a line end entering a simple cluster: position along its border.
    auto clusterKey = [&](int c, int side, int cid) {
      const Crossing& x = cross[c];
      const int h0 = topo.edgeHalfedge(x.edge);
      const int f = sideFace(x, side);
      const int h = Topology::face(h0) == f ? h0 : topo.twin(h0);
      const double th = h == h0 ? x.t : 1.0 - x.t;
      return clusters[cid].border_pos.at(h) + th;
    };
    auto attach = [&](int id, int c, int side, const NodeDirection& d) {
      const int cid = simpleCluster(sideFace(cross[c], side));
      if (cid >= 0 && graph.nodes[id].kind == NodeKind::Singularity) {
        clusters[cid].ends.emplace_back(clusterKey(c, side, cid), d);
      } else {
        graph.nodes[id].around.push_back(d);
      }
    };
    auto addEndNode = [&](int c, int side) {
      const Crossing& x = cross[c];
      const int cid = simpleCluster(sideFace(x, side));
      if (cid >= 0) {
        Cluster& cl = clusters[cid];
        if (cl.node < 0) {
          LineNode node;
          node.kind = NodeKind::Singularity;
          node.position = cl.centre;
          node.face = cl.face;
          node.lines = {lid, -1};
          cl.node = static_cast<int>(graph.nodes.size());
          graph.nodes.push_back(node);
        } else if (graph.nodes[cl.node].lines[1] < 0) {
          graph.nodes[cl.node].lines[1] = lid;
        }
        cross[c].end_node[side] = cl.node;
        return cl.node;
      }
      LineNode node;
      node.position = x.pos;
      node.edge = x.edge;
      const int f = sideFace(x, side);
      if (f < 0) {
        node.kind = NodeKind::Boundary;
        node.face = sideFace(x, 1 - side);
      } else {
        node.kind = NodeKind::SingularEnd;
        node.face = f;
      }
      node.lines = {lid, -1};
      const int id = static_cast<int>(graph.nodes.size());
      graph.nodes.push_back(node);
      cross[c].end_node[side] = id;
      return id;
    };
    auto pushNode = [&](int node, LinePoint p) {
      p.node = node;
      line.nodes.push_back(node);
      line.node_points.push_back(static_cast<int>(line.points.size()));
      line.points.push_back(p);
    };
    const int m = static_cast<int>(xs.size());
    for (int q = 0; q < m; ++q) {
      const Crossing& x = cross[xs[q]];
      LinePoint p;
      p.position = x.pos;
      p.edge = x.edge;
      p.face = q < static_cast<int>(ss.size()) ? segs[ss[q]].face : -1;
      if (q == 0 && !closed) {
        const int side = bwd_end_side;
        const int id = addEndNode(xs[0], side);
        line.begin =
            graph.nodes[id].kind == NodeKind::Boundary ? LineEnd::Boundary : LineEnd::Singular;
        attach(id, xs[0], side, {lid, 0, +1});
        pushNode(id, p);
      } else {
        line.points.push_back(p);
      }
      if (q < static_cast<int>(ss.size())) {
        Segment& s = segs[ss[q]];
        s.line = lid;
        s.dir = s.cr[0] == xs[q] ? +1 : -1;
        std::sort(s.protos.begin(), s.protos.end());
        if (s.dir < 0) std::reverse(s.protos.begin(), s.protos.end());
        const int which = s.fam;  // proto seg slot: 0 for family-0 chords
        for (const auto& tp : s.protos) {
          Proto& pr = protos[tp.second];
          if (pr.node < 0) {
            LineNode node;
            node.kind = NodeKind::Crossing;
            node.position = pr.pos;
            node.face = pr.face;
            pr.node = static_cast<int>(graph.nodes.size());
            graph.nodes.push_back(node);
          }
          pr.line[which] = lid;
          pr.index[which] = static_cast<int>(line.nodes.size());
          graph.nodes[pr.node].lines[which] = lid;
          LinePoint ip;
          ip.position = pr.pos;
          ip.face = s.face;
          pushNode(pr.node, ip);
        }
      }
    }
    if (!closed) {
      const int id = addEndNode(xs[m - 1], fwd_end_side);
      line.end = graph.nodes[id].kind == NodeKind::Boundary ? LineEnd::Boundary : LineEnd::Singular;
      attach(id, xs[m - 1], fwd_end_side, {lid, static_cast<int>(line.nodes.size()), -1});
      if (m == 1 && line.nodes.size() == 1) {
        // One-point line: both end nodes sit on the same point.
        line.nodes.push_back(id);
        line.node_points.push_back(0);
      } else {
        line.nodes.push_back(id);
        line.node_points.push_back(static_cast<int>(line.points.size()) - 1);
        line.points.back().node = id;
      }
    }
  }

  // ---- counter-clockwise order at Singularity nodes --------------------------
  for (Cluster& cl : clusters) {
    if (cl.node < 0) continue;
    std::stable_sort(cl.ends.begin(), cl.ends.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& e : cl.ends) graph.nodes[cl.node].around.push_back(e.second);
  }

  // ---- counter-clockwise order at crossings --------------------------------
  for (const Proto& pr : protos) {
    LineNode& node = graph.nodes[pr.node];
    std::array<std::pair<double, NodeDirection>, 4> dirs;
    for (int w = 0; w < 2; ++w) {
      const Segment& s = segs[pr.seg[w]];
      // Line direction +1 heads to cr[1] when the line runs cr[0] → cr[1].
      const double key_plus = s.dir > 0 ? s.key[1] : s.key[0];
      const double key_minus = s.dir > 0 ? s.key[0] : s.key[1];
      dirs[2 * w] = {key_plus, {pr.line[w], pr.index[w], +1}};
      dirs[2 * w + 1] = {key_minus, {pr.line[w], pr.index[w], -1}};
    }
    std::sort(dirs.begin(), dirs.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    node.around.clear();
    for (const auto& d : dirs) node.around.push_back(d.second);
  }

  // ---- boundary loops: lines that are never removed --------------------------
  if (options.boundary_lines) {
    std::vector<int> loops_of_part(topo.numComponents(), 0);
    for (const std::vector<int>& loop : topo.boundaryLoops())
      if (!loop.empty()) ++loops_of_part[topo.faceComponent()[Topology::face(loop[0])]];
    for (const std::vector<int>& loop : topo.boundaryLoops()) {
      if (loop.empty()) continue;
      const int lid = static_cast<int>(graph.lines.size());
      graph.lines.emplace_back();
      DenseLine& line = graph.lines.back();
      line.family = -1;
      line.closed = true;
      line.removable = false;
      // Topology's loops follow the boundary halfedges (face on the left).
      std::vector<int> hs = loop;
      if (hs.size() > 1 && topo.to(hs[0]) != topo.from(hs[1])) std::reverse(hs.begin(), hs.end());
      // Corner vertices: sharp turns, plus enough to give the loop 3 nodes.
      const int len = static_cast<int>(hs.size());
      int hits_total = 0;
      std::vector<Vec3> points(len);
      for (int q = 0; q < len; ++q) {
        const int e = topo.edge(hs[q]);
        for (int x = edge_begin[e]; x < edge_begin[e + 1]; ++x)
          hits_total += cross[x].end_node[1] >= 0;
        points[q] = mesh.positions[topo.from(hs[q])];
      }
      std::vector<char> corner =
          boundaryCorners(points, options.corner_window * param.spacing, options.corner_angle);
      int total = hits_total;
      for (char c : corner) total += c;
      if (total < 3 && len >= 3)
        for (int q = 0; q < 3; ++q) corner[(q * len) / 3] = 1;
      // The only loop of a part (a disk, mostly): every line that crosses it
      // hits it twice, so its corners decide the parity of its faces. An odd
      // number of corners takes one more, halfway along its longest side:
      // where every line across it is removed it is one face, a quad rather
      // than a triangle (the truck at 1000 vertices had 16 clips and caps as
      // single triangles).
      int corners = 0;
      for (char c : corner) corners += c;
      if (loops_of_part[topo.faceComponent()[Topology::face(hs[0])]] == 1 && corners % 2 != 0 &&
          len > corners)
        addCornerInLongestGap(points, &corner);
      for (int q = 0; q < len; ++q) {
        const int h = hs[q];
        LinePoint vp;
        vp.position = mesh.positions[topo.from(h)];
        vp.face = Topology::face(h);
        if (corner[q]) {
          LineNode node;
          node.kind = NodeKind::Corner;
          node.position = vp.position;
          node.face = Topology::face(h);
          node.lines = {lid, -1};
          const int idx = static_cast<int>(line.nodes.size());
          node.around = {{lid, idx, +1}, {lid, idx, -1}};
          vp.node = static_cast<int>(graph.nodes.size());
          graph.nodes.push_back(node);
          line.nodes.push_back(vp.node);
          line.node_points.push_back(static_cast<int>(line.points.size()));
        }
        line.points.push_back(vp);
        const int e = topo.edge(h);
        std::vector<std::pair<double, int>> hits;
        for (int x = edge_begin[e]; x < edge_begin[e + 1]; ++x)
          if (cross[x].end_node[1] >= 0) hits.emplace_back(cross[x].t, x);
        std::sort(hits.begin(), hits.end());
        for (const auto& hit : hits) {
          const int id = cross[hit.second].end_node[1];
          LineNode& node = graph.nodes[id];
          const int idx = static_cast<int>(line.nodes.size());
          node.lines[1] = lid;
          const NodeDirection interior = node.around.front();
          node.around = {{lid, idx, +1}, interior, {lid, idx, -1}};
          LinePoint p;
          p.position = node.position;
          p.face = Topology::face(h);
          p.edge = e;
          p.node = id;
          line.nodes.push_back(id);
          line.node_points.push_back(static_cast<int>(line.points.size()));
          line.points.push_back(p);
        }
      }
    }
  }
  return graph;
}

namespace {

// The cuts of one line of `length`: arc-length positions, about piece_length
// apart (none for a line shorter than 1.5 pieces; a closed line at least two).
std::vector<double> cutPositions(const DenseLine& line, double length, double piece_length) {
  if (!(piece_length > 0) || length < 1.5 * piece_length) return {};
  const int pieces =
      std::max(line.closed ? 2 : 1, static_cast<int>(std::lround(length / piece_length)));
  std::vector<double> at;
  for (int k = line.closed ? 0 : 1; k < pieces; ++k)
    at.push_back((k + (line.closed ? 0.5 : 0.0)) * length / pieces);
  return at;
}

// Per point of the line, its arc length from the first point.
std::vector<double> arcLengths(const DenseLine& line) {
  std::vector<double> s(line.points.size(), 0.0);
  for (size_t i = 1; i < line.points.size(); ++i)
    s[i] = s[i - 1] + (line.points[i].position - line.points[i - 1].position).norm();
  return s;
}

// Where to cut one line: per cut, the point p such that the cut lies halfway
// along the segment from point p to point p + 1 (cyclically), the segment
// nearest the middle of the arc (between two nodes) nearest each position
// of cutPositions; one cut per arc at most, in order along the line.
std::vector<int> cutSegments(const DenseLine& line, double piece_length) {
  const std::vector<double> s = arcLengths(line);
  const int np = static_cast<int>(line.points.size()), nn = static_cast<int>(line.nodes.size());
  const double length = line.length();
  auto at = [&](int p) { return p < np ? s[p] : length; };  // p == np: a closed line's start again
  std::vector<int> cuts;
  int arc = 0;  // the arc from nodes[arc] to nodes[arc + 1] (closed: the last one wraps)
  for (double target : cutPositions(line, length, piece_length)) {
    while (arc + 1 < nn && at(line.node_points[arc + 1]) < target) ++arc;
    const int from = line.node_points[arc];
    const int to = arc + 1 < nn ? line.node_points[arc + 1] : (line.closed ? np : -1);
    if (to < 0 || to <= from) break;
    if (!cuts.empty() && cuts.back() >= from) continue;  // this arc is cut already
    const double mid = 0.5 * (at(from) + at(to));
    int best = from;
    auto distance = [&](int p) { return std::abs(0.5 * (at(p) + at(p + 1)) - mid); };
    for (int p = from + 1; p < to; ++p)
      if (distance(p) < distance(best)) best = p;
    cuts.push_back(best);
    ++arc;
  }
  return cuts;
}

}  // namespace

int cutLinesIntoPieces(LineGraph* graph, double piece_length) {
  LineGraph& g = *graph;
  int joints = 0;
  const int original = static_cast<int>(g.lines.size());
  for (int l = 0; l < original; ++l) {
    if (!g.lines[l].removable || g.lines[l].crease || g.lines[l].family < 0 ||
        g.lines[l].nodes.size() < 2)
      continue;
    const std::vector<int> cuts = cutSegments(g.lines[l], piece_length);
    const DenseLine whole = g.lines[l];  // g.lines grows below
    if (cuts.size() < (whole.closed ? 2u : 1u)) continue;
    const int np = static_cast<int>(whole.points.size());
    const int nc = static_cast<int>(cuts.size());
    std::vector<int> old_index(np, -1);  // per point: its index in whole.nodes
    for (size_t i = 0; i < whole.node_points.size(); ++i) old_index[whole.node_points[i]] = i;
    // The points in piece order: a closed line from just after its first cut.
    std::vector<int> order;
    const int first = whole.closed ? cuts[0] + 1 : 0;
    for (int q = 0; q < np; ++q) order.push_back((first + q) % np);
    // Cut c falls after position after[c] of `order`.
    std::vector<int> after;
    for (int c = 0; c < nc; ++c) after.push_back((cuts[c] - first + np) % np);
    if (whole.closed)
      std::rotate(after.begin(), after.begin() + 1, after.end());  // the first is last
    std::vector<int> joint_node;
    for (int c = 0; c < nc; ++c) {
      const LinePoint& a = whole.points[cuts[c]];
      const LinePoint& b = whole.points[(cuts[c] + 1) % np];
      LineNode node;
      node.kind = NodeKind::Joint;
      node.position = 0.5 * (a.position + b.position);
      node.face = a.face;
      joint_node.push_back(static_cast<int>(g.nodes.size()));
      g.nodes.push_back(node);
    }
    if (whole.closed) std::rotate(joint_node.begin(), joint_node.begin() + 1, joint_node.end());
    // Piece k holds order[begin_k .. after[k]]; a closed line's pieces each
    // start and end at a joint, an open one's first starts and its last ends
    // where the line did.
    const int pieces = whole.closed ? nc : nc + 1;
    std::vector<std::pair<int, int>> moved(whole.nodes.size(), {-1, -1});
    int begin = 0;
    for (int k = 0; k < pieces; ++k) {
      const int id = k == 0 ? l : static_cast<int>(g.lines.size());
      if (k > 0) g.lines.emplace_back();
      DenseLine piece;
      piece.family = whole.family;
      piece.first_piece = l;
      const int start_joint = whole.closed ? (k + nc - 1) % nc : k - 1;
      const int end_joint = k < nc ? k : -1;
      piece.begin = start_joint >= 0 ? LineEnd::Joint : whole.begin;
      piece.end = end_joint >= 0 ? LineEnd::Joint : whole.end;
      auto addJoint = [&](int j, int dir) {
        LineNode& node = g.nodes[j];
        piece.node_points.push_back(static_cast<int>(piece.points.size()));
        piece.points.push_back({node.position, node.face, -1, j});
        node.lines[dir > 0 ? 1 : 0] = id;
        node.around.push_back({id, static_cast<int>(piece.nodes.size()), dir});
        piece.nodes.push_back(j);
      };
      if (start_joint >= 0) addJoint(joint_node[start_joint], +1);
      const int end = end_joint >= 0 ? after[end_joint] : np - 1;
      for (int q = begin; q <= end; ++q) {
        const LinePoint& pt = whole.points[order[q]];
        if (pt.node >= 0) {
          moved[old_index[order[q]]] = {id, static_cast<int>(piece.nodes.size())};
          piece.node_points.push_back(static_cast<int>(piece.points.size()));
          piece.nodes.push_back(pt.node);
        }
        piece.points.push_back(pt);
      }
      if (end_joint >= 0) addJoint(joint_node[end_joint], -1);
      begin = end + 1;
      g.lines[id] = std::move(piece);
    }
    // The whole line's nodes now lie on its pieces: their directions and
    // lines follow (once per node: a line crossing itself has two entries).
    std::unordered_map<int, std::vector<int>> on_line;  // node: its old indices
    for (size_t i = 0; i < whole.nodes.size(); ++i)
      on_line[whole.nodes[i]].push_back(static_cast<int>(i));
    for (const auto& [n, indices] : on_line) {
      LineNode& node = g.nodes[n];
      for (NodeDirection& d : node.around)
        if (d.line == l && moved[d.index].first >= 0) {
          const std::pair<int, int> to = moved[d.index];
          d.line = to.first;
          d.index = to.second;
        }
      size_t k = 0;
      for (int& line : node.lines)
        if (line == l && k < indices.size()) line = moved[indices[k++]].first;
    }
    joints += nc;
  }
  return joints;
}

LineGraphCheck checkLineGraph(const LineGraph& g) {
  LineGraphCheck check;
  for (int n = 0; n < static_cast<int>(g.nodes.size()); ++n) {
    const LineNode& node = g.nodes[n];
    const size_t want = node.kind == NodeKind::Crossing   ? 4
                        : node.kind == NodeKind::Boundary ? 3
                        : node.kind == NodeKind::Corner   ? 2
                        : node.kind == NodeKind::Joint    ? 2
                        : node.kind == NodeKind::Singularity
                            ? node.around.size()  // any (0: left unused by a crease corner)
                            : 1;
    // A boundary hit whose boundary line was not added has degree 1.
    if (node.around.size() != want &&
        !(node.kind == NodeKind::Boundary && node.lines[1] < 0 && node.around.size() == 1))
      ++check.bad_degree;
    for (const NodeDirection& d : node.around) {
      if (d.line < 0 || d.line >= static_cast<int>(g.lines.size())) {
        ++check.bad_direction;
        continue;
      }
      const DenseLine& l = g.lines[d.line];
      const int sz = static_cast<int>(l.nodes.size());
      if (d.index < 0 || d.index >= sz || l.nodes[d.index] != n) {
        ++check.bad_direction;
        continue;
      }
      const int j = d.index + d.dir;
      if (!l.closed && (j < 0 || j >= sz)) ++check.bad_direction;
    }
  }
  // Same-family segments inside one face must not cross (meaningful where the
  // family labels are global, e.g. without odd singularities).
  std::map<int, std::vector<std::pair<int, std::pair<Vec3, Vec3>>>> by_face;
  for (const DenseLine& l : g.lines) {
    if (l.family < 0) continue;
    const int np = static_cast<int>(l.points.size());
    for (int i = 0; i + 1 < np; ++i)
      if (l.points[i].face >= 0)
        by_face[l.points[i].face].push_back(
            {l.family, {l.points[i].position, l.points[i + 1].position}});
  }
  for (const auto& kv : by_face) {
    const auto& v = kv.second;
    for (size_t a = 0; a < v.size(); ++a)
      for (size_t b = a + 1; b < v.size(); ++b) {
        if (v[a].first != v[b].first) continue;
        const Vec3 p = v[a].second.first, q = v[a].second.second;
        const Vec3 r = v[b].second.first, s = v[b].second.second;
        const Vec3 n = (q - p).cross(s - r);
        if (n.norm() < 1e-14) continue;
        auto side = [&](const Vec3& x, const Vec3& y, const Vec3& z) {
          return n.dot((y - x).cross(z - x));
        };
        const double d1 = side(p, q, r), d2 = side(p, q, s), d3 = side(r, s, p), d4 = side(r, s, q);
        const double tol = 1e-12 * (q - p).squaredNorm() * (s - r).squaredNorm();
        if (((d1 > tol && d2 < -tol) || (d1 < -tol && d2 > tol)) &&
            ((d3 > tol && d4 < -tol) || (d3 < -tol && d4 > tol)))
          ++check.same_family_crossings;
      }
  }
  return check;
}

DenseLineBuilder::DenseLineBuilder(const TriangleMesh& mesh, const Topology& topology,
                                   const CrossField& field, const DenseLinesOptions& options,
                                   const std::vector<int>* face_origin)
    : face_origin_(face_origin),
      mesh_(mesh),
      topology_(topology),
      field_(field),
      options_(options) {}

void DenseLineBuilder::addLevelZero() {
  if (!levels_.empty()) return;
  levels_.push_back(refineForSpacing(mesh_, topology_, field_, 1e300));  // level 0: matched field
  level_topology_.push_back(topology_);
}

double DenseLineBuilder::lineDensity() {
  const PgpOptions& po = options_.pgp;
  if (!po.curl_correction || mesh_.numVertices() == 0) return 1.0;
  addLevelZero();
  if (curl_cache_.empty()) curl_cache_.emplace_back();
  std::vector<double>& scales = curl_cache_[0];
  if (scales.empty()) scales = computeCurlScales(mesh_, topology_, levels_[0].field, po);
  std::vector<double> vertex_area(mesh_.numVertices(), 0.0);
  for (int f = 0; f < mesh_.numFaces(); ++f) {
    const double a = triangleArea(mesh_, f) / 3;
    for (int v : mesh_.triangles[f]) vertex_area[v] += a;
  }
  double area = 0, weighted = 0;
  for (int v = 0; v < mesh_.numVertices(); ++v) {
    area += vertex_area[v];
    weighted += vertex_area[v] * std::exp(scales[2 * v] + scales[2 * v + 1]);
  }
  return area > 0 && std::isfinite(weighted) ? weighted / area : 1.0;
}

DenseLines DenseLineBuilder::build(double spacing) {
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  if (!(spacing > 0) || !std::isfinite(spacing))
    throw InvalidInputError("dense lines: spacing must be positive");
  const auto t0 = Clock::now();
  addLevelZero();
  // Levels needed: mean edge length halves per level.
  const double len0 = meanEdgeLength(mesh_, topology_);
  auto multiplier = [&](int level) {
    return std::max(std::max(options_.min_multiplier, 1),
                    static_cast<int>(std::ceil(options_.min_edges_per_period * len0 /
                                               (std::pow(2.0, level) * spacing))));
  };
  auto fits = [&](int level, int budget) {
    return static_cast<double>(mesh_.numFaces()) * std::pow(4.0, level) <= budget;
  };
  int want = 0;
  if (options_.refine) {
    while (multiplier(want) > 1 && fits(want + 1, options_.max_faces)) ++want;
  } else {
    // Multiply the frequency, refining only while the multiplier would be large.
    while (multiplier(want) > options_.max_multiplier && fits(want + 1, options_.hybrid_max_faces))
      ++want;
  }
  while (static_cast<int>(levels_.size()) <= want) {
    const RefinedMesh& prev = levels_.back();
    RefinedMesh next =
        refineForSpacing(prev.mesh, level_topology_.back(), prev.field,
                         0.0 /* one level: see below */, 1.0, prev.mesh.numFaces() * 4);
    // refineForSpacing with spacing 0 subdivides while allowed: it stops at max_faces = 4×.
    next.levels = prev.levels + next.levels;
    level_topology_.emplace_back(next.mesh);
    levels_.push_back(std::move(next));
  }
  DenseLines out;
  const RefinedMesh& work = levels_[want];
  out.mesh = &work.mesh;
  out.topology = &level_topology_[want];
  out.refinement_levels = want;
  const int m = multiplier(want);
  PgpOptions po = options_.pgp;
  po.spacing = spacing * m;
  while (static_cast<int>(curl_cache_.size()) <= want) curl_cache_.emplace_back();
  if (!po.curl_cache) {
    // The curl correction is solved once, on the input mesh, and
    // interpolated to the refined levels (it is smooth; a fine-level solve
    // costs 4^levels as much).
    if (po.curl_correction && want > 0 && curl_cache_[want].empty()) {
      if (curl_cache_[0].empty())
        curl_cache_[0] = computeCurlScales(mesh_, topology_, levels_[0].field, po);
      for (int k = 1; k <= want; ++k)
        if (curl_cache_[k].empty())
          curl_cache_[k] =
              prolongCurlScales(curl_cache_[k - 1], level_topology_[k - 1], levels_[k - 1].field);
    }
    po.curl_cache = &curl_cache_[want];
  }
  // The given star index is the input topology's (level 0).
  if (want > 0) po.star_index = nullptr;
  // Level k's face f lies in level 0's face f / 4^k (refineForSpacing's order).
  out.input_face.resize(work.mesh.numFaces());
  for (int f = 0; f < work.mesh.numFaces(); ++f) {
    const int f0 = f >> (2 * want);
    out.input_face[f] = face_origin_ ? (*face_origin_)[f0] : f0;
  }
  std::vector<char> crease_edge;
  if (options_.crease_edges) {
    if (static_cast<int>(options_.crease_edges->size()) != topology_.numEdges())
      throw InvalidInputError("dense lines: crease edges do not belong to the mesh");
    if (want == 0) {
      crease_edge = *options_.crease_edges;
    } else {
      std::vector<int> level0_face(work.mesh.numFaces());
      for (int f = 0; f < work.mesh.numFaces(); ++f) level0_face[f] = f >> (2 * want);
      crease_edge =
          subdividedCreaseEdges(*out.topology, level0_face, topology_, *options_.crease_edges);
    }
    po.stiff_edges = &crease_edge;
  }
  out.param = multiplyFrequency(computeParameterization(work.mesh, *out.topology, work.field, po),
                                *out.topology, m);
  out.frequency_multiplier = m;
  // The creases on this level, computed once for the crease stages below
  // (after the solve, which reads only the edges; empty: no creases).
  CreaseNetwork creases;
  if (!crease_edge.empty()) {
    creases = creaseNetwork(work.mesh, *out.topology, std::move(crease_edge));
    snapCreasesToLevels(work.mesh, *out.topology, work.field, creases,
                        spacing * options_.crease_radius_factor, &out.param);
  }
  out.parameterization_ms = ms(t0);
  const auto t1 = Clock::now();
  out.graph = traceLines(work.mesh, *out.topology, out.param, options_.lines);
  if (!creases.edge.empty()) markCreaseLines(work.mesh, *out.topology, creases, &out.graph);
  out.tracing_ms = ms(t1);
  return out;
}

}  // namespace aq
