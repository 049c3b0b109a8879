// Quality-metrics stage at the sizes the pipeline sees: a 100k-triangle input
// and a 2k-vertex quad output (DESIGN.md §4). Goal: the whole stage well under
// 100 ms. Prints times only; asserts nothing.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "aabb_tree.h"
#include "metrics.h"
#include "shapes.h"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 1.0, kr = 0.3;

// 250 x 200 x 2 = 100k triangles.
const aq::TriangleMesh& input() {
  static const aq::TriangleMesh mesh = aq::shapes::torus(kR, kr, 250, 200);
  return mesh;
}

aq::Vec3 torusPoint(double u, double v) {
  return aq::Vec3((kR + kr * std::cos(v)) * std::cos(u), (kR + kr * std::cos(v)) * std::sin(u),
                  kr * std::sin(v));
}

// 50 x 40 = 2000 vertices, 2000 quads along the parameter lines.
const aq::PolygonMesh& output() {
  static const aq::PolygonMesh mesh = [] {
    aq::PolygonMesh m;
    const int nu = 50, nv = 40;
    for (int i = 0; i < nu; ++i)
      for (int j = 0; j < nv; ++j)
        m.positions.push_back(torusPoint(2 * kPi * i / nu, 2 * kPi * j / nv));
    auto id = [&](int i, int j) { return (i % nu) * nv + j % nv; };
    for (int i = 0; i < nu; ++i)
      for (int j = 0; j < nv; ++j)
        m.addFace({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    return m;
  }();
  return mesh;
}

struct Curvature {
  std::vector<aq::Vec3> d1;
  std::vector<double> k1, k2;
};

const Curvature& curvature() {
  static const Curvature c = [] {
    Curvature c;
    for (int i = 0; i < 250; ++i)
      for (int j = 0; j < 200; ++j) {
        const double u = 2 * kPi * i / 250, v = 2 * kPi * j / 200;
        c.d1.emplace_back(-std::sin(v) * std::cos(u), -std::sin(v) * std::sin(u), std::cos(v));
        c.k1.push_back(1 / kr);
        c.k2.push_back(std::cos(v) / (kR + kr * std::cos(v)));
      }
    return c;
  }();
  return c;
}

void BM_TreeBuild100k(benchmark::State& state) {
  for (auto _ : state) {
    aq::AabbTree tree(input());
    benchmark::DoNotOptimize(tree.numNodes());
  }
}
BENCHMARK(BM_TreeBuild100k)->Unit(benchmark::kMillisecond);

// Random points within 0.05 of the surface, incoherent (no hint) or coherent
// (sorted along the surface, previous face as hint).
void closestPointQueries(benchmark::State& state, bool coherent) {
  static const aq::AabbTree tree(input());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(0, 1);
  std::vector<aq::Vec3> pts;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const double u = coherent ? 2 * kPi * (k + uni(rng)) / n : 2 * kPi * uni(rng);
    const aq::Vec3 jitter(uni(rng) - 0.5, uni(rng) - 0.5, uni(rng) - 0.5);
    pts.push_back(torusPoint(u, 2 * kPi * uni(rng)) + 0.1 * jitter);
  }
  for (auto _ : state) {
    int hint = -1;
    double sum = 0;
    for (const aq::Vec3& p : pts) {
      const aq::ClosestPoint c = tree.closestPoint(p, coherent ? hint : -1);
      hint = c.face;
      sum += c.squared_distance;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * n);
}
void BM_Queries20kRandom(benchmark::State& state) { closestPointQueries(state, false); }
void BM_Queries20kCoherent(benchmark::State& state) { closestPointQueries(state, true); }
BENCHMARK(BM_Queries20kRandom)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Queries20kCoherent)->Unit(benchmark::kMillisecond);

// Distance only, input tree prebuilt; argument = samples per side.
void BM_DistancePrebuiltTree(benchmark::State& state) {
  static const aq::AabbTree tree(input());
  aq::DistanceOptions options;
  options.samples_per_side = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const aq::DistanceReport d = aq::measureDistance(input(), tree, output(), options);
    benchmark::DoNotOptimize(d.hausdorff);
  }
}
BENCHMARK(BM_DistancePrebuiltTree)
    ->Arg(10000)
    ->Arg(30000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);

void BM_MeshQuality2k(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(aq::measureMeshQuality(output()).quad_fraction);
}
BENCHMARK(BM_MeshQuality2k)->Unit(benchmark::kMillisecond);

// The whole metrics stage with default options: tree build, distance, mesh quality, alignment.
void BM_MetricsStage(benchmark::State& state) {
  const Curvature& c = curvature();
  for (auto _ : state) {
    const aq::QualityReport r = aq::measureQuality(input(), output(), c.d1, c.k1, c.k2);
    benchmark::DoNotOptimize(r.distance.hausdorff);
  }
  const aq::QualityReport r = aq::measureQuality(input(), output(), c.d1, c.k1, c.k2);
  state.counters["hausdorff"] = r.distance.hausdorff;
  state.counters["mean"] = r.distance.mean;
  state.counters["align_deg"] = r.alignment.mean_deg;
}
BENCHMARK(BM_MetricsStage)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
