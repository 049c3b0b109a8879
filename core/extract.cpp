#include "extract.h"

#include <algorithm>
#include <limits>
#include <numeric>

#include "cell_repair.h"
#include "edge_collapse.h"
#include "errors.h"
#include "quad_pairing.h"
#include "quad_split.h"

namespace aq {

Extraction extractMesh(const LineGraph& g, const std::vector<char>& keep,
                       const ExtractOptions& options) {
  const int nl = static_cast<int>(g.lines.size());
  const int nn = static_cast<int>(g.nodes.size());
  if (!keep.empty() && static_cast<int>(keep.size()) != nl)
    throw InvalidInputError("extraction: line mask size does not match the lines");
  std::vector<char> line_on(nl);
  for (int l = 0; l < nl; ++l) line_on[l] = !g.lines[l].removable || keep.empty() || keep[l];
  auto nodeOn = [&](int n) {
    for (const NodeDirection& d : g.nodes[n].around)
      if (!line_on[d.line]) return false;
    return !g.nodes[n].around.empty();
  };
  std::vector<char> node_on(nn);
  for (int n = 0; n < nn; ++n) node_on[n] = nodeOn(n);

  // Arcs between consecutive active nodes of every active line. Half-arc 2a
  // runs along the line (+1), 2a + 1 against it. Flat arrays throughout: the
  // checked eliminations extract once per removal.
  using Arc = CellArc;
  std::vector<Arc> arcs;
  // Per line and node position (at line_start[l] + index): arc leaving
  // towards +1 and towards -1.
  std::vector<int> line_start(nl + 1, 0);
  for (int l = 0; l < nl; ++l)
    line_start[l + 1] = line_start[l] + static_cast<int>(g.lines[l].nodes.size());
  std::vector<int> plus_arc(line_start[nl], -1), minus_arc(line_start[nl], -1);
  std::vector<int> pos;
  for (int l = 0; l < nl; ++l) {
    if (!line_on[l]) continue;
    const DenseLine& line = g.lines[l];
    const int sz = static_cast<int>(line.nodes.size());
    pos.clear();
    for (int i = 0; i < sz; ++i)
      if (node_on[line.nodes[i]]) pos.push_back(i);
    const int k = static_cast<int>(pos.size());
    const int count = line.closed ? k : k - 1;
    for (int q = 0; q < count; ++q) {
      const int i = pos[q], j = pos[(q + 1) % k];
      const int a = static_cast<int>(arcs.size());
      arcs.push_back({l, i, j, line.nodes[i], line.nodes[j], true});
      plus_arc[line_start[l] + i] = 2 * a;
      minus_arc[line_start[l] + j] = 2 * a + 1;
    }
  }
  auto origin = [&](int ha) { return ha % 2 == 0 ? arcs[ha / 2].from : arcs[ha / 2].to; };

  // Outgoing half-arcs per node in counter-clockwise order: node n's are
  // out[out_start[n] .. out_start[n] + out_size[n]).
  std::vector<int> out_start(nn + 1, 0), out_size(nn, 0);
  for (int n = 0; n < nn; ++n)
    out_start[n + 1] = out_start[n] + static_cast<int>(g.nodes[n].around.size());
  std::vector<int> out(out_start[nn]);
  for (int n = 0; n < nn; ++n) {
    if (!node_on[n]) continue;
    for (const NodeDirection& d : g.nodes[n].around) {
      const int at = line_start[d.line] + d.index;
      const int ha = d.dir > 0 ? plus_arc[at] : minus_arc[at];
      if (ha >= 0) out[out_start[n] + out_size[n]++] = ha;
    }
  }
  auto outOf = [&](int n, int s) { return out[out_start[n] + s]; };

  Extraction result;
  // Prune dangling arcs (degree-1 nodes), repeatedly.
  std::vector<int> degree(out_size);
  std::vector<int> stack;
  for (int n = 0; n < nn; ++n)
    if (degree[n] == 1) stack.push_back(n);
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (degree[n] != 1) continue;
    for (int s = 0; s < out_size[n]; ++s) {
      Arc& a = arcs[outOf(n, s) / 2];
      if (!a.alive) continue;
      a.alive = false;
      ++result.pruned_arcs;
      const int other = a.from == n ? a.to : a.from;
      --degree[n];
      if (other != n) {
        --degree[other];
        if (degree[other] == 1) stack.push_back(other);
      }
    }
  }
  for (int n = 0; n < nn; ++n) {
    int kept = 0;
    for (int s = 0; s < out_size[n]; ++s)
      if (arcs[outOf(n, s) / 2].alive) out[out_start[n] + kept++] = outOf(n, s);
    out_size[n] = kept;
  }
  // Position of each half-arc in its origin's list.
  std::vector<int> slot(2 * arcs.size(), -1);
  for (int n = 0; n < nn; ++n)
    for (int s = 0; s < out_size[n]; ++s) slot[outOf(n, s)] = s;

  // Which nodes become vertices: straight pass-through nodes (two arcs of one
  // line) are dropped, except on boundaries when asked.
  std::vector<char> is_vertex(nn, 0), on_boundary(nn, 0);
  for (int n = 0; n < nn; ++n) {
    if (out_size[n] == 0) continue;
    bool boundary = false;
    for (int s = 0; s < out_size[n]; ++s)
      boundary = boundary || g.lines[arcs[outOf(n, s) / 2].line].family < 0;
    on_boundary[n] = boundary;
    if (out_size[n] >= 3 || g.nodes[n].kind == NodeKind::Corner ||
        g.nodes[n].kind == NodeKind::Singularity) {
      is_vertex[n] = 1;
    } else if (out_size[n] == 2) {
      // A joint passes one line on from one of its pieces to the next.
      const bool same = arcs[outOf(n, 0) / 2].line == arcs[outOf(n, 1) / 2].line ||
                        g.nodes[n].kind == NodeKind::Joint;
      is_vertex[n] = !same || (boundary && options.keep_boundary_nodes);
    }
  }

  // Trace the cycles: arriving at v through u→v, leave by the arc before v→u
  // in v's counter-clockwise order (keeps the face on the left).
  std::vector<char> used(2 * arcs.size(), 0);
  std::vector<int> vertex_of(nn, -1);
  std::vector<int> face, polygon;
  std::vector<int> cycle;
  CellComplex& cells = result.cells;
  const bool record = options.record_cells;
  if (record) cells.half_arc_cycle.assign(2 * arcs.size(), -1);
  // Records the traced cycle with its output face (-1 exterior, -2 collapsed).
  auto recordCycle = [&](int face_id) {
    if (!record) return;
    const int c = cells.numCycles();
    for (int h : cycle) {
      cells.cycle_arcs.push_back(h);
      cells.half_arc_cycle[h] = c;
    }
    cells.cycle_start.push_back(static_cast<int>(cells.cycle_arcs.size()));
    cells.cycle_face.push_back(face_id);
  };
  for (int start = 0; start < static_cast<int>(2 * arcs.size()); ++start) {
    if (used[start] || !arcs[start / 2].alive) continue;
    cycle.clear();
    bool exterior = true;
    int ha = start;
    while (!used[ha]) {
      used[ha] = 1;
      cycle.push_back(ha);
      const Arc& a = arcs[ha / 2];
      if (!(g.lines[a.line].family < 0 && ha % 2 == 1)) exterior = false;
      const int v = ha % 2 == 0 ? a.to : a.from;
      const int back = ha ^ 1;
      const int deg = out_size[v];
      const int s = slot[back];
      ha = outOf(v, (s - 1 + deg) % deg);
    }
    if (exterior) {
      ++result.boundary_cycles;
      recordCycle(-1);
      continue;
    }
    // Node sequence, pass-through nodes dropped.
    face.clear();
    for (int h : cycle) {
      const int n = origin(h);
      if (is_vertex[n]) face.push_back(n);
    }
    // Consecutive repeats (collapsed 1-gons) and spurs A B A (the edge left
    // by a collapsed 2-gon, seen from the enclosing face) disappear: both keep
    // the Euler characteristic.
    auto dedupe = [](std::vector<int>& f) {
      // Most faces have neither: nothing to rebuild.
      const int n = static_cast<int>(f.size());
      bool clean = n >= 3;
      for (int i = 0; i < n && clean; ++i)
        clean = f[i] != f[(i + 1) % n] && f[(i + n - 1) % n] != f[(i + 1) % n];
      if (clean) return;
      bool changed = true;
      while (changed) {
        changed = false;
        std::vector<int> r;
        for (int n : f)
          if (r.empty() || r.back() != n) r.push_back(n);
        while (r.size() > 1 && r.front() == r.back()) r.pop_back();
        const int k = static_cast<int>(r.size());
        if (k >= 3) {
          for (int i = 0; i < k; ++i) {
            if (r[(i + k - 1) % k] == r[(i + 1) % k]) {
              // Remove r[i] and r[i + 1] (cyclically).
              const int a = i, b = (i + 1) % k;
              std::vector<int> t;
              for (int q = 0; q < k; ++q)
                if (q != a && q != b) t.push_back(r[q]);
              r.swap(t);
              changed = true;
              break;
            }
          }
        } else if (k == 2 && r[0] == r[1]) {
          r.pop_back();
        }
        f.swap(r);
      }
    };
    dedupe(face);
    if (face.size() < 3) {
      // Boundary pass-through nodes belong to this face only: use them when needed.
      std::vector<int> with;
      for (int h : cycle) {
        const int n = origin(h);
        if (is_vertex[n] || on_boundary[n]) with.push_back(n);
      }
      dedupe(with);
      if (with.size() >= 3 && with.size() > face.size()) {
        for (int n : with) is_vertex[n] = 1;
        face.swap(with);
      }
    }
    if (face.size() < 3) {
      ++result.collapsed_faces;
      recordCycle(-2);
      continue;
    }
    recordCycle(result.mesh.numFaces());
    polygon.clear();
    for (int n : face) {
      if (vertex_of[n] < 0) {
        vertex_of[n] = static_cast<int>(result.mesh.positions.size());
        result.mesh.positions.push_back(g.nodes[n].position);
        result.vertex_node.push_back(n);
      }
      polygon.push_back(vertex_of[n]);
    }
    result.mesh.addFace(polygon);
  }
  if (record) {
    cells.line_start = line_start;
    cells.arc_cover.assign(line_start[nl], -1);
    for (int a = 0; a < static_cast<int>(arcs.size()); ++a) {
      const DenseLine& line = g.lines[arcs[a].line];
      const int n = static_cast<int>(line.nodes.size());
      int i = arcs[a].from_index;
      do {
        cells.arc_cover[line_start[arcs[a].line] + i] = a;
        i = line.closed ? (i + 1) % n : i + 1;
      } while (i != arcs[a].to_index && i < n);
    }
    cells.arcs = std::move(arcs);
    cells.node_is_vertex = std::move(is_vertex);
    cells.node_vertex = std::move(vertex_of);
  }
  return result;
}

namespace {

// Component of the input under every face of an extraction: of its first
// vertex on a graph node; faces with no such vertex (the inside of a repaired
// patch) take the component of the output piece they are joined to, since
// different input components share no output vertex. -1 where unknown.
std::vector<int> faceComponents(const Topology& topo, const LineGraph& graph,
                                const std::vector<int>& input_face, const Extraction& ex) {
  const std::vector<int>& comp = topo.faceComponent();
  const PolygonMesh& out = ex.mesh;
  std::vector<int> face_comp(out.numFaces(), -1);
  for (int f = 0; f < out.numFaces(); ++f) {
    for (int i = 0; i < out.faceSize(f) && face_comp[f] < 0; ++i) {
      const int node = ex.vertex_node[out.face(f)[i]];
      const int tri = node >= 0 ? graph.nodes[node].face : -1;
      const int input_tri =
          tri >= 0 && tri < static_cast<int>(input_face.size()) ? input_face[tri] : -1;
      if (input_tri >= 0 && input_tri < topo.numFaces()) face_comp[f] = comp[input_tri];
    }
  }
  // Output pieces (vertices joined by faces), iteratively with path halving.
  std::vector<int> root(out.numVertices());
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int v) {
    while (root[v] != v) v = root[v] = root[root[v]];
    return v;
  };
  for (int f = 0; f < out.numFaces(); ++f)
    for (int i = 1; i < out.faceSize(f); ++i) root[find(out.face(f)[i])] = find(out.face(f)[0]);
  std::vector<int> piece_comp(out.numVertices(), -1);
  for (int f = 0; f < out.numFaces(); ++f)
    if (face_comp[f] >= 0 && out.faceSize(f) > 0) piece_comp[find(out.face(f)[0])] = face_comp[f];
  for (int f = 0; f < out.numFaces(); ++f)
    if (face_comp[f] < 0 && out.faceSize(f) > 0) face_comp[f] = piece_comp[find(out.face(f)[0])];
  return face_comp;
}

// A part's replacement: its triangles coarsened towards the edge and paired
// into quads; a part that spans more than a few cells is coarsened further
// and split into quads (the split halves the edges: V + E + F vertices,
// about as many as at the edge length itself).
PolygonMesh replacementPart(const TriangleMesh& mesh, const std::vector<int>& triangles,
                            double coarsen_edge) {
  const TriangleMesh own = subMesh(mesh, triangles);
  auto paired = [&](const std::vector<std::array<int, 3>>& tris) {
    PolygonMesh part;
    std::vector<int> used(own.numVertices(), -1);
    for (const auto& face : pairTrianglesIntoQuads(own.positions, tris)) {
      std::vector<int> ids;
      for (int v : face) {
        if (used[v] < 0) {
          used[v] = part.numVertices();
          part.positions.push_back(own.positions[v]);
        }
        ids.push_back(used[v]);
      }
      part.addFace(ids);
    }
    return part;
  };
  // Coarsening stops once every edge reaches its length, so the edges end
  // about 1.6 times longer on average: it aims at 0.6 of the spacing. A part
  // of less than kTinyCells cells' area goes as far as its shape and its
  // topology let it (a closed one to a few triangles): at 0.6 of the spacing
  // it kept more vertices than the budget gives it (the truck's bolts and
  // clips at 1000: 1150 → 1103 vertices).
  constexpr double kTinyCells = 4;
  const double share = coarsen_edge > 0 ? surfaceArea(own) / (coarsen_edge * coarsen_edge) : 0.0;
  CollapsibleMesh coarse(own.positions, own.triangles);
  coarse.coarsen(coarsen_edge > 0 && share < kTinyCells ? std::numeric_limits<double>::infinity()
                                                        : 0.6 * coarsen_edge,
                 {});
  PolygonMesh part = paired(coarse.triangles());
  constexpr int kFewCells = 24;  // vertices below which a part stays as it is
  if (!(coarsen_edge > 0) || part.numVertices() < kFewCells) return part;
  // A split mesh of triangles has about 6 times their vertices (V + E + F),
  // of paired quads about 4 times: coarsened by about √6 more first.
  coarse.coarsen(1.47 * coarsen_edge, {});
  QuadSplitOptions split_options;
  split_options.surface = &own;
  PolygonMesh split = splitIntoQuads(paired(coarse.triangles()), split_options);
  // A part whose topology stops the coarsening (a wheel rim's dozen holes
  // keep three vertices each) would hold twice its vertices once split: the
  // split is kept only where it stays near the part's share of the budget
  // (a quad mesh of edge e has about area / e² vertices) or below the
  // unsplit mesh. The truck's four rims held 85-94 vertices each at 1000
  // and 2000, for a share of 2-4.
  if (split.numVertices() > 1.5 * std::max(share, static_cast<double>(kFewCells)) &&
      split.numVertices() > part.numVertices())
    return part;
  return split;
}

}  // namespace

int replaceFailedComponents(const TriangleMesh& mesh, const Topology& topo, const LineGraph& graph,
                            const std::vector<int>& input_face, Extraction* ex, double coarsen_edge,
                            PartReplacements* replacements) {
  const int nc = topo.numComponents();
  if (nc == 0) return 0;
  const std::vector<int>& comp = topo.faceComponent();
  // Every component must have its input triangles' topology (checked on
  // each part's own faces: a thousand parts cost no more than one).
  const std::vector<PartTopology> want = partTopologies(mesh, topo);
  const std::vector<int> face_comp = faceComponents(topo, graph, input_face, *ex);
  const PolygonMesh& out = ex->mesh;
  std::vector<std::vector<int>> part_faces(nc);
  for (int f = 0; f < out.numFaces(); ++f)
    if (face_comp[f] >= 0) part_faces[face_comp[f]].push_back(f);
  std::vector<char> ok(nc, 0);
  for (int c = 0; c < nc; ++c) ok[c] = partValid(out, part_faces[c], want[c]);
  const int replaced = static_cast<int>(std::count(ok.begin(), ok.end(), 0));
  if (replaced == 0) return 0;
  Extraction res;
  std::vector<int> vmap(out.numVertices(), -1);
  const bool flags = !ex->repaired.empty();
  for (int f = 0; f < out.numFaces(); ++f) {
    if (face_comp[f] < 0 || !ok[face_comp[f]]) continue;
    std::vector<int> face;
    for (int i = 0; i < out.faceSize(f); ++i) {
      const int v = out.face(f)[i];
      if (vmap[v] < 0) {
        vmap[v] = static_cast<int>(res.mesh.positions.size());
        res.mesh.positions.push_back(out.positions[v]);
        res.vertex_node.push_back(ex->vertex_node[v]);
      }
      face.push_back(vmap[v]);
    }
    res.mesh.addFace(face);
    res.repaired.push_back(flags ? ex->repaired[f] : 0);
  }
  PartReplacements local_cache;
  PartReplacements::Parts& cache =
      (replacements ? *replacements : local_cache).by_edge[coarsen_edge];
  if (static_cast<int>(cache.parts.size()) != nc) {
    cache.parts.assign(nc, PolygonMesh());
    cache.made.assign(nc, 0);
  }
  std::vector<std::vector<int>> part_triangles;
  for (int c = 0; c < nc; ++c)
    if (!ok[c] && !cache.made[c]) part_triangles.resize(nc);
  for (int t = 0; t < mesh.numFaces() && !part_triangles.empty(); ++t)
    if (!ok[comp[t]] && !cache.made[comp[t]]) part_triangles[comp[t]].push_back(t);
  for (int c = 0; c < nc; ++c) {
    if (ok[c]) continue;
    if (!cache.made[c]) {
      cache.parts[c] = replacementPart(mesh, part_triangles[c], coarsen_edge);
      cache.made[c] = 1;
    }
    const PolygonMesh& part = cache.parts[c];
    const int offset = res.mesh.numVertices();
    res.mesh.positions.insert(res.mesh.positions.end(), part.positions.begin(),
                              part.positions.end());
    res.vertex_node.resize(res.mesh.positions.size(), -1);
    for (int f = 0; f < part.numFaces(); ++f) {
      std::vector<int> face(part.face(f), part.face(f) + part.faceSize(f));
      for (int& v : face) v += offset;
      res.mesh.addFace(face);
      res.repaired.push_back(1);
    }
  }
  res.pruned_arcs = ex->pruned_arcs;
  res.collapsed_faces = ex->collapsed_faces;
  res.boundary_cycles = ex->boundary_cycles;
  *ex = std::move(res);
  return replaced;
}

}  // namespace aq
