// Curvature + cross-field time on subdivided tori and icospheres of about
// 10k, 100k and 1M triangles (goal: ≤ 0.3 s for 100k triangles natively).
#include <benchmark/benchmark.h>

#include <map>

#include "cross_field.h"
#include "curvature.h"
#include "shapes.h"
#include "topology.h"

namespace {

// Torus with nu × nv × 2 triangles, cached per size.
const aq::TriangleMesh& torusMesh(int triangles) {
  static std::map<int, aq::TriangleMesh> cache;
  auto it = cache.find(triangles);
  if (it == cache.end()) {
    const int nv = triangles >= 1000000 ? 500 : triangles >= 100000 ? 158 : 50;
    const int nu = triangles / (2 * nv);
    it = cache.emplace(triangles, aq::shapes::torus(2.0, 0.5, nu, nv)).first;
  }
  return it->second;
}

// Icosphere levels 5, 6 (4× subdivided: 82k), 8: 20k, 82k, 1.3M triangles.
const aq::TriangleMesh& sphereMesh(int level) {
  static std::map<int, aq::TriangleMesh> cache;
  auto it = cache.find(level);
  if (it == cache.end()) it = cache.emplace(level, aq::shapes::icosphere(level)).first;
  return it->second;
}

void run(benchmark::State& state, const aq::TriangleMesh& mesh, bool curvature, bool field) {
  const aq::Topology topology(mesh);
  const aq::PrincipalCurvature c = aq::computeCurvature(mesh, topology);
  size_t singularities = 0;
  for (auto _ : state) {
    if (curvature && field) {
      const aq::PrincipalCurvature k = aq::computeCurvature(mesh, topology);
      const aq::CrossField f = aq::computeCrossField(mesh, topology, k);
      singularities = f.singularities.size();
    } else if (curvature) {
      benchmark::DoNotOptimize(aq::computeCurvature(mesh, topology));
    } else {
      const aq::CrossField f = aq::computeCrossField(mesh, topology, c);
      singularities = f.singularities.size();
    }
  }
  state.counters["triangles"] = mesh.numFaces();
  if (field) state.counters["singularities"] = static_cast<double>(singularities);
}

void BM_TorusCurvatureAndField(benchmark::State& s) { run(s, torusMesh(s.range(0)), true, true); }
void BM_TorusCurvature(benchmark::State& s) { run(s, torusMesh(s.range(0)), true, false); }
void BM_TorusField(benchmark::State& s) { run(s, torusMesh(s.range(0)), false, true); }
void BM_SphereCurvatureAndField(benchmark::State& s) { run(s, sphereMesh(s.range(0)), true, true); }

}  // namespace

BENCHMARK(BM_TorusCurvatureAndField)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TorusCurvature)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TorusField)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SphereCurvatureAndField)->Arg(5)->Arg(6)->Arg(8)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
