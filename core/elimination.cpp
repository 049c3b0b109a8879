#include "elimination.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <tuple>
#include <unordered_map>

namespace aq {
namespace {

// The mean distance between consecutive nodes along the lines of the dense
// graph: the length unit of Ev (1 when the graph has no arcs).
double meanArcLength(const LineGraph& graph) {
  double sum = 0;
  long long arcs = 0;
  for (const DenseLine& line : graph.lines) {
    const int n = static_cast<int>(line.nodes.size());
    for (int i = 0; i + 1 < n + (line.closed ? 1 : 0) && n > 1; ++i) {
      sum += (graph.nodes[line.nodes[(i + 1) % n]].position - graph.nodes[line.nodes[i]].position)
                 .norm();
      ++arcs;
    }
  }
  return arcs > 0 && sum > 0 ? sum / arcs : 1.0;
}

struct Occurrence {
  int line;
  int index;
};

// Per line, a doubly linked list over its node indices that are still
// vertices; per node, where it occurs on lines.
class LiveGraph {
 public:
  LiveGraph(const LineGraph& graph, const EliminationOptions& options)
      : g_(graph),
        options_(options),
        kept_(graph.lines.size(), 1),
        occurrences_(graph.nodes.size()) {
    const int nl = static_cast<int>(graph.lines.size());
    prev_.resize(nl);
    next_.resize(nl);
    alive_crossings_.assign(nl, 0);
    for (int l = 0; l < nl; ++l) {
      const DenseLine& line = graph.lines[l];
      const int n = static_cast<int>(line.nodes.size());
      prev_[l].resize(n);
      next_[l].resize(n);
      for (int i = 0; i < n; ++i) {
        prev_[l][i] = i > 0 ? i - 1 : (line.closed ? n - 1 : -1);
        next_[l][i] = i + 1 < n ? i + 1 : (line.closed ? 0 : -1);
        occurrences_[line.nodes[i]].push_back({l, i});
        if (graph.nodes[line.nodes[i]].kind == NodeKind::Crossing) ++alive_crossings_[l];
      }
    }
    node_alive_.assign(graph.nodes.size(), 1);
    unit_ = meanArcLength(graph);
    if (options.cells) {
      initGuard(*options.cells);
    } else {
      for (const LineNode& node : graph.nodes)
        if (node.kind == NodeKind::Crossing || node.kind == NodeKind::Boundary ||
            node.kind == NodeKind::Corner)
          ++vertex_count_;
    }
  }

  bool kept(int l) const { return kept_[l] != 0; }
  int vertexCount() const { return vertex_count_; }

  // The other occurrence of a crossing node seen from (line, index).
  Occurrence crossing(int node, int line, int index) const {
    for (const Occurrence& o : occurrences_[node])
      if (o.line != line || o.index != index) return o;
    return {-1, -1};
  }

  const Vec3& position(int line, int index) const {
    return g_.nodes[g_.lines[line].nodes[index]].position;
  }

  // The neighbours v1, v3 of (line, index) along its line that stay when l
  // is removed: nodes where that line crosses l itself vanish with it. A
  // line that winds around a neck crosses each of its other lines once per
  // turn; its own next turn is no neighbour (the whole neck at once was
  // priced as one turn's gap: the kitten at 1000 vertices lost its neck).
  std::pair<int, int> neighboursWithout(int line, int index, int l) const {
    auto step = [&](int j, const std::vector<int>& link) {
      for (int guard = 0; j >= 0 && j != index && guard < static_cast<int>(link.size()); ++guard) {
        const int node = g_.lines[line].nodes[j];
        if (g_.nodes[node].kind != NodeKind::Crossing || crossing(node, line, j).line != l)
          return j;
        j = link[j];
      }
      return -1;
    };
    return {step(prev_[line][index], prev_[line]), step(next_[line][index], next_[line])};
  }

  // E(L) (elimination.h). Both terms are dimensionless: En is an angle, Ev a
  // volume in units of the dense arc length (unit_), so neither depends on
  // the model's size or on the dense resolution.
  double error(int l) const {
    const DenseLine& line = g_.lines[l];
    double sum_en = 0, sum_ev = 0;
    int count = 0;
    const double unit4 = unit_ * unit_ * unit_ * unit_;
    forEachAlive(l, [&](int i) {
      const int node = line.nodes[i];
      if (g_.nodes[node].kind != NodeKind::Crossing) return;
      const Occurrence other = crossing(node, l, i);
      if (other.line < 0) return;
      const auto [p1, p3] = neighboursWithout(other.line, other.index, l);
      if (p1 < 0 || p3 < 0) return;
      const Vec3& v2 = g_.nodes[node].position;
      const Vec3 a = v2 - position(other.line, p1);
      const Vec3 b = position(other.line, p3) - v2;
      const double na = a.norm(), nb = b.norm();
      if (!(na > 0 && nb > 0)) return;
      sum_en += std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0));
      int i6 = next_[l][i];
      if (i6 < 0) i6 = prev_[l][i];
      const double along = i6 >= 0 && i6 != i ? (position(l, i6) - v2).norm() : 0.0;
      // Removing v2 replaces v1v2v3 by the chord v1v3: the surface there moves
      // by up to the triangle's height h, over a strip |v1v3| wide and |v2v6|
      // long. h²·|v1v3|·|v2v6| is the squared error it adds (up to a constant).
      const double chord = (a + b).norm();
      const double h = chord > 0 ? a.cross(b).norm() / chord : 0.0;
      sum_ev += h * h * chord * along / unit4;
      ++count;
    });
    if (count == 0) return 0.0;
    const double en = sum_en / count, ev = sum_ev / count;
    return options_.alpha_n * (1.0 - std::exp(-en)) + options_.alpha_v * (1.0 - std::exp(-ev)) +
           options_.t_junction_cost * tJunctionsMade(l);
  }

  // The T-junctions that removing piece l makes (a neighbour piece kept)
  // less those it undoes (a neighbour piece removed already).
  int tJunctionsMade(int l) const {
    const DenseLine& line = g_.lines[l];
    int made = 0;
    if (line.nodes.empty()) return 0;
    for (int end : {0, static_cast<int>(line.nodes.size()) - 1}) {
      const int node = line.nodes[end];
      if (g_.nodes[node].kind != NodeKind::Joint) continue;
      const Occurrence o = crossing(node, l, end);
      if (o.line >= 0 && o.line != l) made += kept_[o.line] ? 1 : -1;
    }
    return made;
  }

  // Whether removing l keeps faces within the aspect bound and closed lines crossed enough.
  bool removalAllowed(int l) const {
    const DenseLine& line = g_.lines[l];
    if (!line.removable) return false;
    bool ok = true;
    std::vector<std::pair<int, int>> lost;  // (line, crossings lost)
    forEachAlive(l, [&](int i) {
      if (!ok) return;
      const int node = line.nodes[i];
      if (g_.nodes[node].kind != NodeKind::Crossing) return;
      const Occurrence other = crossing(node, l, i);
      if (other.line < 0 || other.line == l) return;
      auto it = std::find_if(lost.begin(), lost.end(),
                             [&](const auto& p) { return p.first == other.line; });
      if (it == lost.end())
        lost.push_back({other.line, 1});
      else
        ++it->second;
      // The gap bound looks at the nearest nodes, a winding line's own next
      // turn included: such a line around a hole's wall may still go as a
      // whole (priced in full by error()); bounded by the gap it really opens,
      // the x-end idler with creases kept 4632 vertices for 4000.
      const int p1 = prev_[other.line][other.index], p3 = next_[other.line][other.index];
      if (p1 < 0 || p3 < 0) return;
      const double across = (position(other.line, p3) - position(other.line, p1)).norm();
      if (options_.max_gap > 0 && across > options_.max_gap) ok = false;
      if (options_.max_aspect <= 0) return;
      const Vec3& v2 = g_.nodes[node].position;
      double along = 0;
      int sides = 0;
      for (int j : {prev_[l][i], next_[l][i]})
        if (j >= 0 && j != i) {
          along += (position(l, j) - v2).norm();
          ++sides;
        }
      if (sides && across > options_.max_aspect * (along / sides)) ok = false;
    });
    if (!ok) return false;
    for (const auto& [m, count] : lost)
      if (g_.lines[m].closed && alive_crossings_[m] - count < options_.min_closed_crossings)
        return false;
    return !guarded() || cellsStayDisks(l);
  }

  // Removes l; returns the lines whose error may have changed.
  std::vector<int> remove(int l) {
    std::vector<int> touched;
    const DenseLine& line = g_.lines[l];
    if (guarded()) joinAcross(l);
    kept_[l] = 0;
    std::vector<Occurrence> unlinked;
    forEachAlive(l, [&](int i) {
      const int node = line.nodes[i];
      const NodeKind kind = g_.nodes[node].kind;
      if (!node_alive_[node]) return;  // a self-crossing seen a second time
      node_alive_[node] = 0;
      if (!guarded() && (kind == NodeKind::Crossing || kind == NodeKind::Boundary)) --vertex_count_;
      if (kind == NodeKind::Crossing || kind == NodeKind::Joint) {
        const Occurrence other = crossing(node, l, i);
        if (other.line >= 0 && other.line != l) unlinked.push_back(other);
      } else if (kind == NodeKind::Boundary) {
        for (const Occurrence& o : occurrences_[node])
          if (o.line != l) unlinked.push_back(o);
      }
    });
    for (const Occurrence& o : unlinked) {
      // Lines crossing the neighbours of the vanished node see new v1/v3.
      for (int j : {prev_[o.line][o.index], next_[o.line][o.index]}) {
        if (j < 0) continue;
        const int nb = g_.lines[o.line].nodes[j];
        const Occurrence c = crossing(nb, o.line, j);
        if (c.line >= 0 && kept_[c.line]) touched.push_back(c.line);
      }
      if (guarded()) mergeArcsAt(o.line, o.index);
      unlink(o.line, o.index);
      if (g_.nodes[g_.lines[o.line].nodes[o.index]].kind == NodeKind::Crossing)
        --alive_crossings_[o.line];
      touched.push_back(o.line);
    }
    if (guarded()) {
      forEachAlive(l, [&](int i) { updateVertex(line.nodes[i]); });
      prune();
    }
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    return touched;
  }

  // ---- the cell guard (EliminationOptions::cells) --------------------------------
  bool guarded() const { return cells_ != nullptr; }

  int findCell(int c) const {
    while (cell_parent_[c] != c) c = cell_parent_[c] = cell_parent_[cell_parent_[c]];
    return c;
  }
  // Joins two cells; the arcs between them are gone (the caller removed
  // them), their other neighbours' arc counts move to the joined cell.
  void joinCells(int a, int b) {
    a = findCell(a), b = findCell(b);
    if (a == b) return;
    if (adjacent_[a].size() < adjacent_[b].size()) std::swap(a, b);
    cell_parent_[b] = a;
    cell_bad_[a] = cell_bad_[a] || cell_bad_[b];
    cell_area_[a] += cell_area_[b];
    adjacent_[a].erase(b);
    for (const auto& [c, n] : adjacent_[b]) {
      if (c == a) continue;
      adjacent_[a][c] += n;
      auto& back = adjacent_[c];
      back.erase(b);
      back[a] += n;
    }
    adjacent_[b].clear();
    std::vector<int> merged;
    std::set_union(cell_nodes_[a].begin(), cell_nodes_[a].end(), cell_nodes_[b].begin(),
                   cell_nodes_[b].end(), std::back_inserter(merged));
    cell_nodes_[a] = std::move(merged);
    cell_nodes_[b] = {};
    cell_moments_[a].add(cell_moments_[b]);
  }
  // The cell of dense cycle c in a trial join on top of the current cells:
  // `scratch` maps a joined root to the root it went into.
  int scratchRoot(const std::unordered_map<int, int>& scratch, int c) const {
    c = findCell(c);
    for (auto it = scratch.find(c); it != scratch.end(); it = scratch.find(c)) c = it->second;
    return c;
  }
  // One arc between the cells of dense cycles x and y goes.
  void dropArc(int x, int y) {
    x = findCell(x), y = findCell(y);
    if (x == y) return;
    for (const auto& [u, v] : {std::pair<int, int>{x, y}, std::pair<int, int>{y, x}}) {
      auto it = adjacent_[u].find(v);
      if (it != adjacent_[u].end() && --it->second <= 0) adjacent_[u].erase(it);
    }
  }
  // The dense cells on the left and right of the current arc leaving index i of line l.
  std::pair<int, int> arcSides(int l, int i) const {
    const int a = dense_arc_at_[line_start_[l] + i];
    if (a < 0) return {-1, -1};
    return {cells_->half_arc_cycle[2 * a], cells_->half_arc_cycle[2 * a + 1]};
  }
  int nextIndex(int l, int i) const { return next_[l][i]; }

  void initGuard(const CellComplex& cells) {
    cells_ = &cells;
    const int nl = static_cast<int>(g_.lines.size());
    line_start_.assign(nl + 1, 0);
    for (int l = 0; l < nl; ++l)
      line_start_[l + 1] = line_start_[l] + static_cast<int>(g_.lines[l].nodes.size());
    dense_arc_at_.assign(line_start_[nl], -1);
    arc_alive_.assign(line_start_[nl], 0);
    degree_.assign(g_.nodes.size(), 0);
    for (const CellArc& arc : cells.arcs) {
      dense_arc_at_[line_start_[arc.line] + arc.from_index] =
          static_cast<int>(&arc - cells.arcs.data());
      if (!arc.alive) continue;
      arc_alive_[line_start_[arc.line] + arc.from_index] = 1;
      ++degree_[arc.from];
      ++degree_[arc.to];
    }
    const int nc = cells.numCycles();
    cell_parent_.resize(nc);
    for (int c = 0; c < nc; ++c) cell_parent_[c] = c;
    adjacent_.assign(nc, {});
    for (const CellArc& arc : cells.arcs) {
      if (!arc.alive) continue;
      const int a = static_cast<int>(&arc - cells.arcs.data());
      const int x = cells.half_arc_cycle[2 * a], y = cells.half_arc_cycle[2 * a + 1];
      if (x < 0 || y < 0 || x == y) continue;
      ++adjacent_[x][y];
      ++adjacent_[y][x];
    }
    // Each cell's area (vector area of its cycle through the nodes), for
    // the bound on joining bad cells.
    cell_area_.assign(nc, 0.0);
    for (int c = 0; c < nc; ++c) {
      Vec3 twice = Vec3::Zero();
      for (int k = cells.cycle_start[c]; k < cells.cycle_start[c + 1]; ++k) {
        const CellArc& arc = cells.arcs[cells.cycle_arcs[k] / 2];
        const bool forward = cells.cycle_arcs[k] % 2 == 0;
        const Vec3& p = g_.nodes[forward ? arc.from : arc.to].position;
        const Vec3& q = g_.nodes[forward ? arc.to : arc.from].position;
        twice += p.cross(q);
      }
      cell_area_[c] = 0.5 * twice.norm();
    }
    cell_nodes_.assign(nc, {});
    for (int c = 0; c < nc; ++c) {
      for (int k = cells.cycle_start[c]; k < cells.cycle_start[c + 1]; ++k) {
        const CellArc& arc = cells.arcs[cells.cycle_arcs[k] / 2];
        cell_nodes_[c].push_back(cells.cycle_arcs[k] % 2 == 0 ? arc.from : arc.to);
      }
      std::sort(cell_nodes_[c].begin(), cell_nodes_[c].end());
      cell_nodes_[c].erase(std::unique(cell_nodes_[c].begin(), cell_nodes_[c].end()),
                           cell_nodes_[c].end());
    }
    cell_moments_.assign(nc, {});
    for (int c = 0; c < nc; ++c)
      for (int u : cell_nodes_[c]) {
        const Vec3& p = g_.nodes[u].position;
        cell_moments_[c].n += 1;
        cell_moments_[c].sum += p;
        cell_moments_[c].outer += p * p.transpose();
      }
    cell_bad_.assign(nc, 0);
    if (options_.bad_cells)
      for (int c = 0; c < nc && c < static_cast<int>(options_.bad_cells->size()); ++c)
        cell_bad_[c] = (*options_.bad_cells)[c];
    is_vertex_.assign(g_.nodes.size(), 0);
    vertex_count_ = 0;
    for (int n = 0; n < static_cast<int>(g_.nodes.size()); ++n) updateVertex(n);
  }

  // Whether removing l keeps every cell a disk bounded by a simple cycle:
  // each of its live arcs joins two different good cells (in order), and no
  // other arc is left between cells it joins (a face would run along that
  // arc on both sides). The arcs of other lines that dangle once l is gone
  // (they ended just past l) go with it.
  bool cellsStayDisks(int l) const {
    // Dense cycles on the two sides of each arc that goes: l's, then the dangling ones.
    std::vector<std::pair<int, int>> removed, dangling;
    std::vector<int> dangling_arcs;  // line_start_[line] + index where each dangling arc starts
    bool ok = true;
    const DenseLine& line = g_.lines[l];
    forEachAlive(l, [&](int i) {
      if (!ok) return;
      if (nextIndex(l, i) >= 0 && arc_alive_[line_start_[l] + i]) {
        const auto sides = arcSides(l, i);
        if (sides.first < 0 || sides.second < 0) {
          ok = false;
          return;
        }
        removed.push_back(sides);
      }
      // A crossing line whose piece past this node was gone: the piece before
      // goes too (at a joint, the next piece's arc from it).
      const int node = line.nodes[i];
      if (g_.nodes[node].kind != NodeKind::Crossing && g_.nodes[node].kind != NodeKind::Joint)
        return;
      const Occurrence o = crossing(node, l, i);
      if (o.line < 0 || o.line == l) return;
      const int p = prev_[o.line][o.index], q = next_[o.line][o.index];
      const bool in = p >= 0 && p != o.index && arc_alive_[line_start_[o.line] + p];
      const bool out = q >= 0 && q != o.index && arc_alive_[line_start_[o.line] + o.index];
      auto dangles = [&](int at) {
        dangling.push_back(arcSides(o.line, at));
        dangling_arcs.push_back(line_start_[o.line] + at);
      };
      if (p < 0 || q < 0 || p == o.index) {  // an end of the crossing line: its arc goes
        if (in) dangles(p);
        if (out) dangles(o.index);
        return;
      }
      if (in && !out) dangles(p);
      if (out && !in) dangles(o.index);
      // Two live pieces become one arc: one count fewer between the cells it separates.
      if (in && out) dangling.push_back(arcSides(o.line, o.index));
    });
    if (!ok) return false;
    const size_t own_arcs = removed.size();
    removed.insert(removed.end(), dangling.begin(), dangling.end());
    // Join in order on a scratch union of the current cells.
    std::unordered_map<int, int> scratch;
    // Area and badness of the scratch groups (by root).
    std::unordered_map<int, std::pair<double, char>> scratch_cell;
    auto cellOf = [&](int r) {
      auto it = scratch_cell.find(r);
      return it != scratch_cell.end() ? it->second
                                      : std::pair<double, char>{cell_area_[r], cell_bad_[r]};
    };
    auto root = [&](int c) { return scratchRoot(scratch, c); };
    std::vector<int> touched;
    // l's arcs in order, and whether each continues the one before through a
    // node where only l passes (the two are one edge of the cells).
    std::vector<char> continues;
    int previous_end = -1;
    forEachAlive(l, [&](int i) {
      const int j = nextIndex(l, i);
      if (j < 0 || !arc_alive_[line_start_[l] + i]) {
        previous_end = -1;
        return;
      }
      const int node = line.nodes[i];
      continues.push_back(previous_end == node && degree_[node] == 2);
      previous_end = line.nodes[j];
    });
    const int own = static_cast<int>(continues.size());
    if (own != static_cast<int>(own_arcs)) return false;
    for (int k = 0; k < own && ok; ++k) {
      const int x = findCell(removed[k].first), y = findCell(removed[k].second);
      const int a = root(x), b = root(y);
      if (a == b && continues[k]) {
        // The rest of an edge whose first arc joined these cells already.
      } else if (a == b) {
        ok = false;
      } else {
        const auto [area_a, bad_a] = cellOf(a);
        const auto [area_b, bad_b] = cellOf(b);
        // A bad cell (to be repaired) may grow to about an output cell:
        // the lines beside a hole smaller than the spacing need not stay.
        if ((bad_a || bad_b) && !(area_a + area_b <= options_.max_bad_area)) {
          ok = false;
        } else {
          scratch[std::max(a, b)] = std::min(a, b);
          scratch_cell[std::min(a, b)] = {area_a + area_b, static_cast<char>(bad_a || bad_b)};
        }
      }
      touched.push_back(x);
      touched.push_back(y);
    }
    if (!ok) return false;
    // No arc may remain between two cells of one joined group.
    std::unordered_map<long long, int> gone;
    auto pairKey = [](int a, int b) {
      return (static_cast<long long>(std::min(a, b)) << 32) | std::max(a, b);
    };
    for (const auto& [x, y] : removed) {
      if (x < 0 || y < 0) continue;
      const int a = findCell(x), b = findCell(y);
      if (a != b) ++gone[pairKey(a, b)];
    }
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    std::unordered_map<int, int> group;
    for (int c : touched) group[c] = root(c);
    for (int c : touched)
      for (const auto& [d, n] : adjacent_[c]) {
        if (d < c) continue;
        auto it = group.find(d);
        if (it == group.end() || it->second != group[c]) continue;
        auto g = gone.find(pairKey(c, d));
        if (n - (g == gone.end() ? 0 : g->second) > 0) {
          return false;
        }
      }
    return !joinsAtAVertex(l, touched, group, dangling_arcs);
  }

  // Whether a cell that the removal of l joins would meet itself at a
  // vertex: two of the joined cells share a vertex (one that stays) at
  // corners that the removal leaves apart, and the joined cell's face would
  // pass through it twice (a cell joined around a hole or a handle, whose
  // ends meet at a vertex only). `group`: per cell (root) the removal
  // touches, its joined cell.
  bool joinsAtAVertex(int l, const std::vector<int>& cells,
                      const std::unordered_map<int, int>& group,
                      std::vector<int> dangling_arcs) const {
    std::sort(dangling_arcs.begin(), dangling_arcs.end());
    std::unordered_map<int, std::vector<int>> members;
    for (int c : cells) members[group.at(c)].push_back(c);
    auto joinedCell = [&](int dense) {
      const auto it = group.find(findCell(dense));
      return it != group.end() ? it->second : findCell(dense);
    };
    // The cells at the corners of u once l is gone: left of each arc that
    // stays, leaving u (counter-clockwise, the corner after it).
    auto meetsItself = [&](int u) {
      for (const Occurrence& o : occurrences_[u])
        if (o.line == l) return false;  // vanishes with l
      std::vector<int> corners;
      for (const NodeDirection& d : g_.nodes[u].around) {
        if (!kept_[d.line] || !isLinked(d.line, d.index)) continue;
        const int start = d.dir > 0 ? d.index : prev_[d.line][d.index];
        if (start < 0 || (d.dir > 0 ? next_[d.line][d.index] < 0 : start == d.index)) continue;
        const int key = line_start_[d.line] + start;
        if (!arc_alive_[key] || std::binary_search(dangling_arcs.begin(), dangling_arcs.end(), key))
          continue;
        const std::pair<int, int> sides = arcSides(d.line, start);
        const int cell = d.dir > 0 ? sides.first : sides.second;
        if (cell >= 0) corners.push_back(joinedCell(cell));
      }
      std::sort(corners.begin(), corners.end());
      return std::adjacent_find(corners.begin(), corners.end()) != corners.end();
    };
    for (const auto& entry : members) {
      const std::vector<int>& joined = entry.second;
      if (joined.size() < 2) continue;
      std::unordered_map<int, int> shared;
      for (int c : joined)
        for (int u : cell_nodes_[c]) ++shared[u];
      for (const auto& node : shared)
        if (node.second >= 2 && node_alive_[node.first] && meetsItself(node.first)) return true;
    }
    return false;
  }

  // How far from flat the cells that removing l joins would be: the
  // largest RMS distance of a joined cell's dense corners from their
  // best-fitting plane, in dense arc lengths (l's own arcs only).
  double joinedBulge(int l) const {
    std::unordered_map<int, int> parent;  // scratch union over the current cells
    auto root = [&](int c) { return scratchRoot(parent, c); };
    std::vector<int> members;
    forEachAlive(l, [&](int i) {
      if (nextIndex(l, i) < 0 || !arc_alive_[line_start_[l] + i]) return;
      const auto [left, right] = arcSides(l, i);
      if (left < 0 || right < 0) return;
      members.push_back(findCell(left));
      members.push_back(findCell(right));
      const int a = root(left), b = root(right);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    });
    std::sort(members.begin(), members.end());
    members.erase(std::unique(members.begin(), members.end()), members.end());
    std::unordered_map<int, Moments> joined;
    for (int c : members) joined[root(c)].add(cell_moments_[c]);
    double worst = 0;
    for (const auto& entry : joined) worst = std::max(worst, entry.second.planeDeviation());
    return worst / unit_;
  }

  // Joins the cells across l's live arcs and drops the arcs.
  void joinAcross(int l) {
    const DenseLine& line = g_.lines[l];
    forEachAlive(l, [&](int i) {
      const int j = nextIndex(l, i);
      if (j < 0 || !arc_alive_[line_start_[l] + i]) return;
      const auto [left, right] = arcSides(l, i);
      if (left >= 0 && right >= 0) {
        dropArc(left, right);
        joinCells(left, right);
      }
      arc_alive_[line_start_[l] + i] = 0;
      --degree_[line.nodes[i]];
      --degree_[line.nodes[j]];
    });
  }

  // Index i of line l stops being a node: its two arcs become one, live
  // only if both were (a piece that dangled past i makes the whole dangle).
  void mergeArcsAt(int l, int i) {
    const DenseLine& line = g_.lines[l];
    const int p = prev_[l][i], q = next_[l][i];
    const bool in = p >= 0 && p != i && arc_alive_[line_start_[l] + p];
    const bool out = q >= 0 && q != i && arc_alive_[line_start_[l] + i];
    arc_alive_[line_start_[l] + i] = 0;
    if (p < 0 || q < 0 || p == i) {
      // An end of an open line (or the last node of a closed one): its arc goes.
      for (const auto& [live, at, end] :
           {std::tuple<bool, int, int>{in, p, p}, std::tuple<bool, int, int>{out, i, q}}) {
        if (!live) continue;
        const auto [left, right] = arcSides(l, at);
        if (left >= 0 && right >= 0) dropArc(left, right);
        arc_alive_[line_start_[l] + at] = 0;
        --degree_[line.nodes[end]];
        prune_.push_back(line.nodes[end]);
      }
      return;
    }
    arc_alive_[line_start_[l] + p] = in && out;
    // The piece that dies, or (both live) the second piece, which is now
    // part of the first: one arc fewer between the cells.
    if (in || out) {
      const auto [left, right] = arcSides(l, in && !out ? p : i);
      if (left >= 0 && right >= 0) dropArc(left, right);
    }
    if (in && !out) {
      --degree_[line.nodes[p]];
      prune_.push_back(line.nodes[p]);
    }
    if (out && !in) {
      --degree_[line.nodes[q]];
      prune_.push_back(line.nodes[q]);
    }
  }

  // Dangling arcs (at nodes left with one) go, repeatedly; the cells on
  // their two sides were one already.
  void prune() {
    while (!prune_.empty()) {
      const int n = prune_.back();
      prune_.pop_back();
      updateVertex(n);
      if (!node_alive_[n] || degree_[n] != 1) continue;
      for (const Occurrence& o : occurrences_[n]) {
        if (!isLinked(o.line, o.index) || !kept_[o.line]) continue;
        const DenseLine& line = g_.lines[o.line];
        const int p = prev_[o.line][o.index], q = next_[o.line][o.index];
        int start = -1, other = -1;
        if (q >= 0 && arc_alive_[line_start_[o.line] + o.index]) {
          start = o.index;
          other = line.nodes[q];
        } else if (p >= 0 && arc_alive_[line_start_[o.line] + p]) {
          start = p;
          other = line.nodes[p];
        }
        if (start < 0) continue;
        const auto [left, right] = arcSides(o.line, start);
        if (left >= 0 && right >= 0) {
          dropArc(left, right);
          joinCells(left, right);
        }
        arc_alive_[line_start_[o.line] + start] = 0;
        --degree_[n];
        --degree_[other];
        prune_.push_back(other);
        break;
      }
      updateVertex(n);
    }
  }

  // Whether node n is an output vertex (as the extraction decides it).
  void updateVertex(int n) {
    bool vertex = false;
    if (node_alive_[n] && degree_[n] > 0) {
      const NodeKind kind = g_.nodes[n].kind;
      if (degree_[n] >= 3 || kind == NodeKind::Corner || kind == NodeKind::Singularity) {
        vertex = true;
      } else if (degree_[n] == 2 && kind != NodeKind::Joint) {
        int first = -1;
        bool differ = false;
        for (const Occurrence& o : occurrences_[n]) {
          if (!isLinked(o.line, o.index) || !kept_[o.line]) continue;
          const int p = prev_[o.line][o.index], q = next_[o.line][o.index];
          const int ends = (q >= 0 && arc_alive_[line_start_[o.line] + o.index]) +
                           (p >= 0 && arc_alive_[line_start_[o.line] + p]);
          if (ends == 0) continue;
          if (first < 0)
            first = o.line;
          else if (first != o.line)
            differ = true;
        }
        vertex = differ;
      }
    }
    if (vertex != (is_vertex_[n] != 0)) {
      vertex_count_ += vertex ? 1 : -1;
      is_vertex_[n] = vertex;
    }
  }

 private:
  template <class F>
  void forEachAlive(int l, F&& f) const {
    const DenseLine& line = g_.lines[l];
    const int n = static_cast<int>(line.nodes.size());
    if (n == 0) return;
    // Start from any live index: index 0 may have been unlinked.
    int start = -1;
    for (int i = 0; i < n && start < 0; ++i)
      if (isLinked(l, i)) start = i;
    if (start < 0) return;
    if (!line.closed)
      while (prev_[l][start] >= 0) start = prev_[l][start];
    int i = start;
    int guard = 0;
    do {
      f(i);
      i = next_[l][i];
    } while (i >= 0 && i != start && ++guard <= n);
  }
  bool isLinked(int l, int i) const { return !(prev_[l][i] == -2); }
  void unlink(int l, int i) {
    if (prev_[l][i] == -2) return;
    const int p = prev_[l][i], q = next_[l][i];
    if (p == i) {  // last node of a closed line
      prev_[l][i] = next_[l][i] = -2;
      return;
    }
    if (p >= 0) next_[l][p] = q;
    if (q >= 0) prev_[l][q] = p;
    prev_[l][i] = next_[l][i] = -2;
  }

  const LineGraph& g_;
  const EliminationOptions& options_;
  double unit_ = 1.0;  // Ev's length unit: meanArcLength of the dense graph
  std::vector<char> kept_;
  std::vector<std::vector<Occurrence>> occurrences_;
  std::vector<std::vector<int>> prev_, next_;  // -2 marks an unlinked index
  std::vector<int> alive_crossings_;
  std::vector<char> node_alive_;  // still a vertex of the result
  int vertex_count_ = 0;
  // The cell guard's state: per (line_start_[l] + index) the dense arc there
  // and whether the current arc leaving it is live; per node its live arcs
  // and whether it is a vertex; the dense cells' union-find.
  const CellComplex* cells_ = nullptr;
  std::vector<int> line_start_, dense_arc_at_;
  std::vector<char> arc_alive_;
  std::vector<int> degree_;
  std::vector<char> is_vertex_;
  mutable std::vector<int> cell_parent_;
  std::vector<char> cell_bad_;
  std::vector<double> cell_area_;
  std::vector<std::unordered_map<int, int>> adjacent_;  // per cell (root): arcs to each neighbour
  // Per cell (root): the nodes on its border, sorted (some may have
  // stopped being nodes since): where two cells that a removal joins meet.
  std::vector<std::vector<int>> cell_nodes_;
  // Per cell (root): the moments of its corner nodes (count, sum, sum of
  // outer products), for the flatness of joined cells.
  struct Moments {
    double n = 0;
    Vec3 sum = Vec3::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    void add(const Moments& o) {
      n += o.n;
      sum += o.sum;
      outer += o.outer;
    }
    // RMS distance of the points from their best-fitting plane.
    double planeDeviation() const {
      if (n < 3) return 0.0;
      const Vec3 mean = sum / n;
      const Eigen::Matrix3d cov = outer / n - mean * mean.transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov, Eigen::EigenvaluesOnly);
      return std::sqrt(std::max(eig.eigenvalues()[0], 0.0));
    }
  };
  std::vector<Moments> cell_moments_;
  std::vector<int> prune_;
};

}  // namespace

std::vector<char> EliminationSequence::keepMask(int prefix, int num_lines) const {
  std::vector<char> keep(num_lines, 1);
  prefix = std::clamp(prefix, 0, static_cast<int>(order.size()));
  for (int i = 0; i < prefix; ++i) keep[order[i]] = 0;
  return keep;
}

int EliminationSequence::prefixForTarget(int target) const {
  int best = 0;
  for (int p = 0; p < static_cast<int>(vertex_count.size()); ++p)
    if (std::abs(vertex_count[p] - target) < std::abs(vertex_count[best] - target)) best = p;
  return best;
}

std::vector<double> lineErrors(const LineGraph& graph, const EliminationOptions& options) {
  const LiveGraph live(graph, options);
  std::vector<double> errors(graph.lines.size());
  for (size_t l = 0; l < graph.lines.size(); ++l) errors[l] = live.error(static_cast<int>(l));
  return errors;
}

bool followsCrease(const DenseLine& line) {
  return line.crease && line.crease_length > 0 &&
         line.crease_length >= kCreaseLineShare * line.length();
}

EliminationSequence eliminateLines(const LineGraph& graph, const EliminationOptions& options,
                                   const std::function<void(double)>& progress) {
  LiveGraph live(graph, options);
  const int nl = static_cast<int>(graph.lines.size());
  struct Entry {
    bool crease;  // followsCrease
    double error;
    int line;
    int version;
    double bulge;  // the bulge cost in `error`
    // A min-heap on (crease, error), ties by line id (deterministic).
    bool operator<(const Entry& o) const {
      if (crease != o.crease) return crease;
      return error != o.error ? error > o.error : line > o.line;
    }
  };
  std::vector<int> version(nl, 0);
  std::vector<char> last_tier(nl, 0);
  for (int l = 0; l < nl; ++l) last_tier[l] = followsCrease(graph.lines[l]);
  std::priority_queue<Entry> queue;
  int removable = 0;
  for (int l = 0; l < nl; ++l)
    if (graph.lines[l].removable) {
      queue.push({last_tier[l] != 0, live.error(l), l, 0, 0.0});
      ++removable;
    }
  EliminationSequence seq;
  seq.vertex_count.push_back(live.vertexCount());
  seq.t_junctions.push_back(0);
  while (!queue.empty()) {
    const Entry top = queue.top();
    queue.pop();
    if (top.version != version[top.line] || !live.kept(top.line)) continue;
    // The bulge cost depends on cells that removals elsewhere keep joining:
    // it is priced when a line comes up, and a line whose cost grew since
    // goes back into the queue at its new price.
    if (options.bulge_cost > 0 && live.guarded() && !top.crease) {
      const double bulge = options.bulge_cost * live.joinedBulge(top.line);
      if (bulge > top.bulge + 1e-12) {
        queue.push({top.crease, top.error - top.bulge + bulge, top.line, top.version, bulge});
        continue;
      }
    }
    if (!live.removalAllowed(top.line)) {
      ++seq.blocked;
      continue;  // re-queued if its neighbourhood changes later
    }
    const int t_junctions = seq.t_junctions.back() + live.tJunctionsMade(top.line);
    const std::vector<int> touched = live.remove(top.line);
    seq.t_junctions.push_back(t_junctions);
    seq.order.push_back(top.line);
    seq.cost.push_back(top.error);
    seq.vertex_count.push_back(live.vertexCount());
    for (int m : touched) {
      if (!live.kept(m) || !graph.lines[m].removable) continue;
      queue.push({last_tier[m] != 0, live.error(m), m, ++version[m], 0.0});
    }
    if (progress && seq.order.size() % 64 == 0)
      progress(double(seq.order.size()) / std::max(removable, 1));
  }
  if (progress) progress(1.0);
  return seq;
}

}  // namespace aq
