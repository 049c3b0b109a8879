// Writes the analytic shapes AnisoQuad ships in models/ (regenerate with
// `build/cli/aq_make_models models`).
#include <cstdio>
#include <string>

#include "io.h"
#include "shapes.h"

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "models";
  struct Shape {
    const char* name;
    aq::TriangleMesh mesh;
  };
  const Shape shapes[] = {
      {"torus.obj", aq::shapes::torus(2.0, 0.5, 96, 32)},
      {"ellipsoid.obj", aq::shapes::ellipsoid(1.0, 0.7, 0.4, 4)},
      {"sphere.obj", aq::shapes::icosphere(4)},
      {"cylinder.obj", aq::shapes::cylinder(0.5, 2.0, 64, 48)},
      {"puck.obj", aq::shapes::cappedCylinder(0.5, 0.6, 64, 12, 10)},
      {"cube.obj", aq::shapes::cube(16)},
  };
  for (const Shape& s : shapes) {
    aq::writeFileAtomic(dir + "/" + s.name, aq::writeObj(aq::toPolygonMesh(s.mesh)));
    std::printf("%s/%s: %d vertices, %d triangles\n", dir.c_str(), s.name, s.mesh.numVertices(), s.mesh.numFaces());
  }
  return 0;
}
