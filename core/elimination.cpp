#include "elimination.h"

#include <algorithm>
#include <cmath>
#include <queue>

namespace aq {
namespace {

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
    for (const LineNode& node : graph.nodes)
      if (node.kind == NodeKind::Crossing || node.kind == NodeKind::Boundary ||
          node.kind == NodeKind::Corner)
        ++vertex_count_;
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

  double error(int l) const {
    const DenseLine& line = g_.lines[l];
    double sum_en = 0, sum_ev = 0, sum_gap = 0;
    int count = 0;
    const int n = static_cast<int>(line.nodes.size());
    forEachAlive(l, [&](int i) {
      const int node = line.nodes[i];
      if (g_.nodes[node].kind != NodeKind::Crossing) return;
      const Occurrence other = crossing(node, l, i);
      if (other.line < 0) return;
      const int p1 = prev_[other.line][other.index], p3 = next_[other.line][other.index];
      if (p1 < 0 || p3 < 0) return;
      const Vec3& v2 = g_.nodes[node].position;
      const Vec3 a = v2 - position(other.line, p1);
      const Vec3 b = position(other.line, p3) - v2;
      const double na = a.norm(), nb = b.norm();
      if (!(na > 0 && nb > 0)) return;
      const double en = std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0));
      int i6 = next_[l][i];
      if (i6 < 0) i6 = prev_[l][i];
      const double along = i6 >= 0 && i6 != i ? (position(l, i6) - v2).norm() : 0.0;
      sum_en += en;
      sum_ev += 0.5 * a.cross(b).norm() * along;
      sum_gap += na + nb;
      ++count;
    });
    (void)n;
    if (options_.uniform) return count ? sum_gap / count : 0.0;
    const double en = count ? sum_en / count : 0.0;
    return options_.alpha_n * (1.0 - std::exp(-en)) + options_.alpha_v * (1.0 - std::exp(-sum_ev));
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
    return true;
  }

  // Removes l; returns the lines whose error may have changed.
  std::vector<int> remove(int l) {
    std::vector<int> touched;
    const DenseLine& line = g_.lines[l];
    kept_[l] = 0;
    std::vector<Occurrence> unlinked;
    forEachAlive(l, [&](int i) {
      const int node = line.nodes[i];
      const NodeKind kind = g_.nodes[node].kind;
      if (!node_alive_[node]) return;  // a self-crossing seen a second time
      node_alive_[node] = 0;
      if (kind == NodeKind::Crossing || kind == NodeKind::Boundary) --vertex_count_;
      if (kind == NodeKind::Crossing) {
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
      unlink(o.line, o.index);
      if (g_.nodes[g_.lines[o.line].nodes[o.index]].kind == NodeKind::Crossing)
        --alive_crossings_[o.line];
      touched.push_back(o.line);
    }
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    return touched;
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
  std::vector<char> kept_;
  std::vector<std::vector<Occurrence>> occurrences_;
  std::vector<std::vector<int>> prev_, next_;  // -2 marks an unlinked index
  std::vector<int> alive_crossings_;
  std::vector<char> node_alive_;  // still a vertex of the result
  int vertex_count_ = 0;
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

EliminationSequence eliminateLines(const LineGraph& graph, const EliminationOptions& options,
                                   const std::function<void(double)>& progress) {
  LiveGraph live(graph, options);
  const int nl = static_cast<int>(graph.lines.size());
  struct Entry {
    double error;
    int line;
    int version;
    bool operator<(const Entry& o) const {  // min-heap on error, ties by line id (deterministic)
      return error != o.error ? error > o.error : line > o.line;
    }
  };
  std::vector<int> version(nl, 0);
  std::priority_queue<Entry> queue;
  int removable = 0;
  for (int l = 0; l < nl; ++l)
    if (graph.lines[l].removable) {
      queue.push({live.error(l), l, 0});
      ++removable;
    }
  EliminationSequence seq;
  seq.vertex_count.push_back(live.vertexCount());
  std::vector<char> keep(options.accept ? nl : 0, 1);  // mirror of the live mask for accept()
  while (!queue.empty()) {
    const Entry top = queue.top();
    queue.pop();
    if (top.version != version[top.line] || !live.kept(top.line)) continue;
    if (!live.removalAllowed(top.line)) {
      ++seq.blocked;
      continue;  // re-queued if its neighbourhood changes later
    }
    if (options.accept) {
      keep[top.line] = 0;
      if (!options.accept(keep)) {
        keep[top.line] = 1;
        ++seq.blocked;
        continue;
      }
    }
    const std::vector<int> touched = live.remove(top.line);
    seq.order.push_back(top.line);
    seq.cost.push_back(top.error);
    seq.vertex_count.push_back(live.vertexCount());
    for (int m : touched) {
      if (!live.kept(m) || !graph.lines[m].removable) continue;
      queue.push({live.error(m), m, ++version[m]});
    }
    if (progress && seq.order.size() % 64 == 0)
      progress(double(seq.order.size()) / std::max(removable, 1));
  }
  if (progress) progress(1.0);
  return seq;
}

}  // namespace aq
