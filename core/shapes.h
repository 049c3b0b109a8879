// Analytic test shapes (known curvature, topology) used by tests, benchmarks
// and the shipped models in models/.
#pragma once

#include "mesh.h"

namespace aq::shapes {

/// Unit icosphere: 20 * 4^level triangles, vertices on the unit sphere.
TriangleMesh icosphere(int level);
/// Torus with major radius R, minor radius r: a regular nu x nv quad grid split into triangles.
/// Vertex (i, j) has u = 2π i / nu around the axis (z), v = 2π j / nv around the tube.
TriangleMesh torus(double R, double r, int nu, int nv);
/// Open cylinder of radius r along z from 0 to height, nu around, nv along.
TriangleMesh cylinder(double r, double height, int nu, int nv);
/// Closed cylinder: the open one with a disk on each end, `rings` concentric
/// rings per disk (nu around, nv along). Its two rims are 90° creases.
TriangleMesh cappedCylinder(double r, double height, int nu, int nv, int rings);
/// Unit cube [0, 1]³, each face an n × n grid of squares split into two
/// triangles, vertices shared: 12 creases, 8 corners.
TriangleMesh cube(int n);
/// Ellipsoid with semi-axes a, b, c (a scaled icosphere).
TriangleMesh ellipsoid(double a, double b, double c, int level);
/// Flat n x n grid of the unit square in the z = 0 plane.
TriangleMesh grid(int n);
/// Loop-free midpoint subdivision (each triangle into four), positions kept on the faces.
TriangleMesh subdivide(const TriangleMesh& mesh);

}  // namespace aq::shapes
