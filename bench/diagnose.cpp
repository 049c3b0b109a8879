// Developer diagnosis of the stages on real models: working mesh, field,
// dense lines and their extraction at several budgets. Prints one line per
// model and budget.
//   diagnose [--budgets 2000] [MODEL ...]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "clean.h"
#include "cross_field.h"
#include "curvature.h"
#include "errors.h"
#include "extract.h"
#include "io.h"
#include "lines.h"
#include "memory.h"
#include "pipeline.h"
#include "working_mesh.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  aq::retainFreedMemory();
  std::vector<int> budgets = {2000};
  double scale_factor = 1.0, lambda = 1.0;
  std::string dump;
  std::vector<std::string> models;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--budgets" && i + 1 < argc) {
      budgets.clear();
      std::stringstream list(argv[++i]);
      for (std::string item; std::getline(list, item, ',');) budgets.push_back(std::stoi(item));
    } else if (a == "--dump" && i + 1 < argc) {
      dump = argv[++i];
    } else if (a == "--lambda" && i + 1 < argc) {
      lambda = std::stod(argv[++i]);
    } else if (a == "--scale" && i + 1 < argc) {
      scale_factor = std::stod(argv[++i]);
    } else {
      models.push_back(a);
    }
  }
  if (models.empty())
    for (const auto& e : fs::directory_iterator(AQ_SHARED_MODELS))
      if (e.path().extension() == ".obj") models.push_back(e.path().string());
  std::sort(models.begin(), models.end());
  for (const std::string& path : models) {
    aq::Pipeline p;
    try {
      p.loadFile(path);
    } catch (const aq::Error& e) {
      std::printf("%s\n", e.what());
      continue;
    }
    const aq::TriangleMesh& m = p.normalizedMesh();
    const aq::Topology topo(m);
    double area = 0, maxe = 0, sume = 0;
    for (const auto& t : m.triangles) {
      area += 0.5 * (m.positions[t[1]] - m.positions[t[0]])
                        .cross(m.positions[t[2]] - m.positions[t[0]])
                        .norm();
      for (int k = 0; k < 3; ++k) {
        const double l = (m.positions[t[(k + 1) % 3]] - m.positions[t[k]]).norm();
        maxe = std::max(maxe, l);
        sume += l;
      }
    }
    for (int b : budgets) {
      const double s = std::sqrt(area / (4.0 * aq::denseBucket(b)));
      std::printf("%-26s F=%6d", fs::path(path).stem().c_str(), m.numFaces());
      for (int mult : {2}) {
        auto t0 = std::chrono::steady_clock::now();
        aq::WorkingMeshOptions o;
        o.max_edge = mult * s / 2.0;
        const aq::WorkingMesh w = aq::refineLongEdges(m, topo, o);
        const double ms_w = aq::elapsedMs(t0);
        int bad1 = 0, bad5 = 0, in1 = 0;
        for (const auto& t : w.mesh.triangles) {
          double mn = 1e9;
          for (int k = 0; k < 3; ++k) {
            const aq::Vec3 u = w.mesh.positions[t[(k + 1) % 3]] - w.mesh.positions[t[k]],
                           v = w.mesh.positions[t[(k + 2) % 3]] - w.mesh.positions[t[k]];
            mn = std::min(mn, std::atan2(u.cross(v).norm(), u.dot(v)) * 57.3);
          }
          bad1 += mn < 1;
          bad5 += mn < 5;
        }
        for (const auto& t : m.triangles) {
          double mn = 1e9;
          for (int k = 0; k < 3; ++k) {
            const aq::Vec3 u = m.positions[t[(k + 1) % 3]] - m.positions[t[k]],
                           v = m.positions[t[(k + 2) % 3]] - m.positions[t[k]];
            mn = std::min(mn, std::atan2(u.cross(v).norm(), u.dot(v)) * 57.3);
          }
          in1 += mn < 1;
        }
        std::printf(" in<1deg=%d W<1deg=%d <5deg=%d", in1, bad1, bad5);
        t0 = std::chrono::steady_clock::now();
        const aq::Topology wt(w.mesh);
        const aq::PrincipalCurvature curv = aq::computeCurvature(w.mesh, wt);
        aq::CrossFieldOptions fo;
        fo.scale = scale_factor * s;
        fo.alignment_weight = lambda;
        const double ms_c = aq::elapsedMs(t0);
        const aq::CrossField field = aq::computeCrossField(w.mesh, wt, curv, fo);
        const double ms_f = aq::elapsedMs(t0) - ms_c;
        if (!dump.empty()) {
          const std::string stem = dump + "/" + fs::path(path).stem().string();
          FILE* f = std::fopen((stem + "-W.obj").c_str(), "w");
          for (const auto& q : w.mesh.positions) std::fprintf(f, "v %g %g %g\n", q[0], q[1], q[2]);
          for (const auto& t : w.mesh.triangles)
            std::fprintf(f, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
          std::fclose(f);
          f = std::fopen((stem + "-sing.obj").c_str(), "w");
          for (const auto& sg : field.singularities) {
            const auto& t = w.mesh.triangles[sg.face];
            const aq::Vec3 c =
                (w.mesh.positions[t[0]] + w.mesh.positions[t[1]] + w.mesh.positions[t[2]]) / 3.0;
            std::fprintf(f, "v %g %g %g %s\n", c[0], c[1], c[2],
                         sg.index_quarters > 0 ? "1 0 0" : "0 0 1");
          }
          std::fclose(f);
          // The field's first direction as short segments at a subset of vertices.
          f = std::fopen((stem + "-field.obj").c_str(), "w");
          int nseg = 0;
          for (int v = 0; v < w.mesh.numVertices();
               v += std::max(1, w.mesh.numVertices() / 20000)) {
            const aq::Vec3 p0 = w.mesh.positions[v], d = 0.3 * s * field.directions[v],
                           e = 0.3 * s * field.normals[v].cross(field.directions[v]);
            std::fprintf(f, "v %g %g %g\nv %g %g %g\nv %g %g %g\nv %g %g %g\nl %d %d\nl %d %d\n",
                         (p0 - d)[0], (p0 - d)[1], (p0 - d)[2], (p0 + d)[0], (p0 + d)[1],
                         (p0 + d)[2], (p0 - e)[0], (p0 - e)[1], (p0 - e)[2], (p0 + e)[0],
                         (p0 + e)[1], (p0 + e)[2], 4 * nseg + 1, 4 * nseg + 2, 4 * nseg + 3,
                         4 * nseg + 4);
            ++nseg;
          }
          std::fclose(f);
        }
        int pos = 0, neg = 0, other = 0;
        for (const auto& sg : field.singularities)
          (sg.index_quarters == 1 ? pos : sg.index_quarters == -1 ? neg : other)++;
        t0 = std::chrono::steady_clock::now();
        aq::DenseLineBuilder builder(w.mesh, wt, field);
        aq::DenseLines dense = builder.build(s);
        const double ms_d = aq::elapsedMs(t0);
        aq::Extraction ex = aq::extractMesh(dense.graph);
        const aq::PolygonMeshCheck c = aq::checkPolygonMesh(ex.mesh);
        const int bad = aq::replaceFailedComponents(w.mesh, wt, dense.graph, dense.input_face, &ex);
        std::printf(
            " | W=%d (%.0f ms) curv %.0f ms sing=%zu (+%d -%d o%d sum%+d) field %.0f ms | dense "
            "m=%d lev=%d V=%d chi=%d/%d valid=%d badcomp=%d singfaces=%d (%.0f ms)",
            w.mesh.numFaces(), ms_w, ms_c, field.singularities.size(), pos, neg, other,
            aq::singularityIndexSumQuarters(field) - 4 * p.statistics().input.euler_characteristic,
            ms_f, dense.frequency_multiplier, dense.refinement_levels, c.referenced_vertices,
            c.euler_characteristic, p.statistics().input.euler_characteristic, c.valid(), bad,
            dense.param.numSingularFaces(), ms_d);
      }
      std::printf("\n");
    }
  }
}
