// Parameterization, tracing and extraction times on tori of 10k / 100k / 1M
// triangles (spacing = 4 mean edges, so no refinement), and the whole uniform
// pipeline at a given spacing. Prints numbers; asserts nothing.
#include <benchmark/benchmark.h>

#include <cmath>

#include "cross_field.h"
#include "extract.h"
#include "lines.h"
#include "pgp.h"
#include "pipeline.h"
#include "shapes.h"

namespace {

struct Case {
  aq::TriangleMesh mesh;
  aq::Topology topo;
  aq::CrossField field;
  double spacing;
};

// Torus with triangles ≈ 2 nu nv, nu = 3 nv; field along the parallels.
Case makeCase(int triangles) {
  const int nv = std::max(8, static_cast<int>(std::sqrt(triangles / 6.0)));
  const int nu = 3 * nv;
  aq::TriangleMesh m = aq::shapes::torus(1.0, 0.35, nu, nv);
  aq::Topology topo(m);
  aq::CrossField f;
  f.normals.resize(m.numVertices());
  f.directions.resize(m.numVertices());
  for (int v = 0; v < m.numVertices(); ++v) {
    const aq::Vec3& p = m.positions[v];
    const aq::Vec3 c = aq::Vec3(p.x(), p.y(), 0).normalized();
    f.normals[v] = (p - c).normalized();
    f.directions[v] = aq::Vec3(-p.y(), p.x(), 0).normalized();
  }
  aq::computeMatchingsAndSingularities(m, topo, &f);
  const double spacing = 4.0 * aq::meanEdgeLength(m, topo);
  return Case{std::move(m), std::move(topo), std::move(f), spacing};
}

void BM_Parameterization(benchmark::State& state) {
  const Case c = makeCase(static_cast<int>(state.range(0)));
  aq::PgpOptions o;
  o.spacing = c.spacing;
  for (auto _ : state)
    benchmark::DoNotOptimize(aq::computeParameterization(c.mesh, c.topo, c.field, o));
  state.counters["triangles"] = c.mesh.numFaces();
}

void BM_TracingAndExtraction(benchmark::State& state) {
  const Case c = makeCase(static_cast<int>(state.range(0)));
  aq::PgpOptions o;
  o.spacing = c.spacing;
  const aq::Parameterization p = aq::computeParameterization(c.mesh, c.topo, c.field, o);
  int vertices = 0;
  for (auto _ : state) {
    const aq::LineGraph g = aq::traceLines(c.mesh, c.topo, p);
    const aq::Extraction e = aq::extractMesh(g);
    vertices = e.mesh.numVertices();
    benchmark::DoNotOptimize(vertices);
  }
  state.counters["triangles"] = c.mesh.numFaces();
  state.counters["out_vertices"] = vertices;
}

// Whole uniform pipeline (curvature, field, PGP, tracing, extraction) at a fixed spacing.
void BM_UniformPipeline(benchmark::State& state) {
  const Case c = makeCase(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    aq::Pipeline pipe;
    pipe.loadSoup(c.mesh, "torus");
    aq::RemeshOptions o;
    o.mode = aq::RemeshMode::Uniform;
    o.spacing =
        4.0 * aq::meanEdgeLength(pipe.normalizedMesh(), aq::Topology(pipe.normalizedMesh()));
    pipe.remesh(o);
    state.counters["out_vertices"] = pipe.statistics().output.vertices;
  }
  state.counters["triangles"] = c.mesh.numFaces();
}

}  // namespace

BENCHMARK(BM_Parameterization)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_TracingAndExtraction)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_UniformPipeline)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_MAIN();
