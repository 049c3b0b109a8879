// Global anisotropic elimination of curvature lines, the paper's §III: every
// dense line L gets the error
//     E(L) = αn (1 − e^−En(L)) + αv (1 − e^−Ev(L)),
// and lines are removed greedily, cheapest first, from a priority queue whose
// entries are re-scored (lazily, by version) whenever a removal changes a
// line's neighbourhood.
//
// Our reading of the paper's formulas (its text garbles Ev), DESIGN.md §1:
// * For a node v2 of L, L′ is the other line through v2, v1 and v3 are the
//   neighbours of v2 along L′ and v6 is its neighbour along L — neighbours
//   among the nodes that are still vertices (both their lines kept).
// * En(v2) = the turning angle of L′ at v2: the angle between v1v2 and v2v3
//   (the paper's eq. 3 approximates the normal change across L by it);
//   En(L) is its mean over the crossing nodes of L (eq. 4).
// * Ev(v2) = the squared error of removing v2: L′ then runs along the chord
//   v1v3, so the surface moves by up to the height h of triangle (v1, v2, v3)
//   over a strip |v1v3| wide and |v2v6| long: h²·|v1v3|·|v2v6| (the prism of
//   eq. 5, weighted by its height, as the RMS error weighs it). Ev(L) is its
//   mean over the crossing nodes of L, in units of the mean arc length of the
//   dense graph (to the fourth power). Both terms are then dimensionless and
//   independent of the model's size and of the dense resolution; Ev grows
//   with the gaps around a line (∝ gap⁵·κ²) where En grows with the gap
//   only, so Ev keeps lines where the kept ones are already sparse. Measured
//   over the 21 real models at 500–4000 vertices (BENCHMARKS.md, "Elimination
//   metric"): the paper's sum of prisms in diagonal units is ~10⁻⁵ and
//   changed nothing; this Ev lowers the RMS by 16 % (geometric mean) and
//   αn = αv = 0.5 orders best (0.8 / 0.2 is 4 % worse).
// Boundary lines are never removed. Guards keep the result a valid mesh: a
// removal is skipped when it would stretch a face beyond `max_aspect` or
// leave a closed line with fewer than `min_closed_crossings` crossings, and,
// given the dense lines' cells (EliminationOptions::cells), when it would
// make a cell that is not a disk: the cells of the kept lines are unions of
// the dense cells, tracked by union-find as lines go, and a removal may only
// join two different cells across each of its arcs (a cell that met itself
// across a line would become an annulus or gain a handle). A bad cell
// (cell_repair.h: one to be repaired) joins only while the joined cell stays
// within max_bad_area; it is repaired as one. Every other cell of every
// prefix of the order then extracts into a disk, and the vertex counts of
// the lines' own mesh are exact.
//
// Lines that follow a crease (followsCrease) come last: one is removed only
// when no other line can be, so a prefix gives up a crease only where the
// budget needs it. Kept to the end, the x-end idler's crease lines (34
// diagonals of creases) alone held more than its targets of 1000 and 2000
// vertices (with creases at 35°).
//
// The greedy order does not depend on the target: the sequence runs until no
// line can be removed, and the result for any vertex budget is a prefix of it
// (DESIGN.md: "the elimination order is a byproduct worth keeping").
#pragma once

#include <functional>
#include <vector>

#include "extract.h"
#include "lines.h"

namespace aq {

struct EliminationOptions {
  double alpha_n = 0.5;  // weight of the normal-variation term En; default 0.5 (paper 0.8)
  double alpha_v = 0.5;  // weight of the volume term Ev; default 0.5 (paper 0.2)
  double max_aspect =
      16.0;  // a removal may not make a face longer across than this × its length along; default 16
  int min_closed_crossings = 3;  // a closed line keeps at least this many crossings; default 3
  // A removal may not open a gap (distance between the neighbouring lines
  // across it) wider than this, in normalized units; 0 = no bound (default).
  // The uniform mode bounds it by its target spacing, so that small parts
  // that must stay dense do not starve the rest of the budget.
  double max_gap = 0.0;
  // The dense lines' traced cells (an extraction of every line with
  // record_cells) and which of them are bad (CellDefects::bad): the cell
  // guard above. Default none (no guard; estimated vertex counts).
  const CellComplex* cells = nullptr;
  const std::vector<char>* bad_cells = nullptr;
  // A bad cell may join its neighbours while the joined cell's area stays
  // at most this (normalized units²; the repair replaces the whole joined
  // cell); 0: a bad cell never joins (default).
  double max_bad_area = 0.0;
  // With the cell guard: added to E(L) per mean dense arc length that the
  // cells its removal joins lie off a plane (the RMS distance of a joined
  // cell's dense corners from their best-fitting one). A flat face spanning
  // a tip or a tight bend cuts it off, which the RMS error hardly sees and
  // the Hausdorff distance does (spot at 1000 vertices: Hausdorff 0.0194 →
  // 0.0134). Over the 63 anisotropic rows of the real meshes (0, 0.1, 0.15,
  // 0.2, 0.3, 0.6): RMS 1, 0.971, 0.968, 0.971, 0.965, 0.969 ×, Hausdorff
  // 1, 0.941, 0.932, 0.921, 0.921, 0.892 ×, pairs whose Hausdorff is worse
  // than uniform's 8, 5, 5, 5, 6, 6. 0 = none (default); RemeshOptions'
  // default is 0.15.
  double bulge_cost = 0.0;
  // Added to E(L) of a piece of a cut line (cutLinesIntoPieces) per
  // T-junction its removal makes (a neighbouring piece stays), taken off per
  // one it undoes (a neighbouring piece went already): a line that began to
  // go goes on, and ties go to whole lines. Over the 63 anisotropic rows of
  // the real meshes (0, 0.01, 0.02, 0.035, 0.05): RMS 0.858, 0.855, 0.861,
  // 0.876, 0.897 × whole lines', irregular vertices 1.65, 1.44, 1.34, 1.24,
  // 1.19 ×, quads 93.4, 94.2, 94.5, 94.8, 95.1 % (whole lines 96.1 %).
  // Default 0.02.
  double t_junction_cost = 0.02;
};

struct EliminationSequence {
  std::vector<int> order;    // removed lines, in removal order
  std::vector<double> cost;  // E(L) of each line when it was removed
  // Output vertices after each prefix (size order.size() + 1): exact with
  // the cell guard, else estimated.
  std::vector<int> vertex_count;
  // T-junctions after each prefix (size order.size() + 1): where a piece of
  // a cut line went and its neighbour stayed.
  std::vector<int> t_junctions;
  int blocked = 0;  // removals refused by the guards (counted once per refusal)

  /// Keep mask (per line) after removing the first `prefix` lines of `order`.
  std::vector<char> keepMask(int prefix, int num_lines) const;
  /// The prefix whose estimated vertex count is closest to `target`.
  int prefixForTarget(int target) const;
};

/// A line runs along a crease for at least this share of its length: it is
/// removed after all the others. A crease line (DenseLine::crease) that only
/// touches a crease, or crosses one at a corner, is an ordinary line: on the
/// CAD models of ../shared/models with creases at 35°, anisotropically,
/// every crease line last gave RMS 1.008x (against each crease line never
/// removed), a share of 0.25 0.967x and 0.5 0.945x; creases kept 0.577,
/// 0.579 and 0.585 (BENCHMARKS.md, "Session 19").
constexpr double kCreaseLineShare = 0.5;
bool followsCrease(const DenseLine& line);

/// E(L) of every line in the full dense graph (no line removed), for inspection and tests.
std::vector<double> lineErrors(const LineGraph& graph, const EliminationOptions& options = {});

/// Runs the greedy elimination to exhaustion. `progress` (optional) gets a fraction in [0, 1].
EliminationSequence eliminateLines(const LineGraph& graph, const EliminationOptions& options = {},
                                   const std::function<void(double)>& progress = {});

}  // namespace aq
