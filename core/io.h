// Mesh file input/output: OBJ, glTF 2.0 (.gltf with embedded, data-URI or
// external buffers), GLB, STL (binary and ASCII) and PLY (ASCII and binary)
// in; OBJ, glTF and GLB out. Readers work on bytes so the same code serves the
// command line and the browser; every failure is an InvalidInputError or
// IOError whose message names the file and the problem.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mesh.h"

namespace aq {

enum class MeshFormat { Obj, Gltf, Glb, Stl, Ply, Unknown };

/// Format from a file name's extension (case-insensitive).
MeshFormat formatFromName(const std::string& name);
/// Format from the first bytes (GLB magic, PLY magic, an STL's "solid" text or
/// binary size 84 + 50·n, '{' for glTF JSON, else OBJ text).
MeshFormat sniffFormat(const std::vector<uint8_t>& bytes);
/// The same, but Unknown where nothing identifies the format (no OBJ default).
MeshFormat detectFormat(const std::vector<uint8_t>& bytes);
/// Binary STL (size exactly 84 + 50·n for its header's n) or ASCII STL text.
bool looksLikeStl(const std::vector<uint8_t>& bytes);
/// Begins with the PLY magic line "ply".
bool looksLikePly(const std::vector<uint8_t>& bytes);

/// Supplies the bytes of a resource referenced by a .gltf (an external .bin):
/// returns false when it is not available.
using ResourceResolver = std::function<bool(const std::string& uri, std::vector<uint8_t>* bytes)>;

/// Bounds on what a file may make the readers do. Everything a file controls
/// (sizes, counts, nesting, shared nodes) is checked against these before the
/// work or allocation it would cause, so a hostile file gets a clear error.
struct LoadLimits {
  size_t max_bytes = size_t(2) << 30;  // refuse inputs (and all external buffers) over 2 GiB
  size_t max_triangles = 50'000'000;   // refuse more triangles than this
#ifdef __EMSCRIPTEN__
  size_t max_memory_mb = 3072;  // of the 4 GB wasm heap (the estimate is native, larger)
#else
  size_t max_memory_mb = 8192;  // refuse work estimated to need more memory (MB)
#endif
  // glTF JSON nesting: deeper documents are refused before any recursive
  // parser (tinygltf's extras, nlohmann's copies) sees them. Real files nest < 10.
  size_t max_json_depth = 64;
  // Memory the parsed glTF JSON and tinygltf's objects may take (estimated from
  // a pre-scan: "nodes":[{},{},...] costs ~1 KB per 3 bytes of text).
  size_t max_gltf_structure_mb = 1024;
  // Node and primitive instances a glTF scene may expand to (nodes shared by
  // several parents multiply; a strict tree has one instance per node).
  size_t max_scene_instances = 2'000'000;

  /// Vertices a reader may produce: 3 per allowed triangle, within the memory limit.
  size_t maxVertices() const;
};

/// What a reader saw besides the triangles (reported in statistics).
struct LoadInfo {
  int polygons_triangulated = 0;  // OBJ faces with more than 3 corners
  int primitives = 0;             // glTF triangle primitives merged
  int skipped_primitives = 0;     // glTF points/lines primitives ignored
  int skipped_faces = 0;          // PLY faces with fewer than 3 corners ignored
  // Edges the file marks as sharp (OBJ smoothing-group borders, normals split
  // along an edge in OBJ or glTF), as their two end positions: creases.h
  // takes them as creases whatever their angle.
  std::vector<std::array<Vec3, 2>> marked_edges;
};

/// The edges a file marks as sharp, for the readers. position_key: per soup
/// vertex, equal for the vertices at one position (OBJ: its v index).
/// normals and corner_normal (per triangle corner an index into normals, -1:
/// none; empty: the file has none); groups: per triangle its smoothing group
/// (empty: none; 0: off). An edge of exactly two triangles is marked where
/// their groups differ, or where their normals at one of its ends differ by
/// more than 1°. Flat shading (99 % of the corners carry their face's own
/// normal) says no more than the geometry, and normals split at more than half
/// of the edges say nothing: such normals mark nothing.
std::vector<std::array<Vec3, 2>> markedEdges(const TriangleMesh& soup,
                                             const std::vector<int>& position_key,
                                             const std::vector<Vec3>& normals,
                                             const std::vector<std::array<int, 3>>& corner_normal,
                                             const std::vector<int>& groups);

/// Parses bytes in the given format into a triangle soup. `name` is used in
/// error messages. Throws InvalidInputError / IOError.
TriangleMesh readMesh(const std::vector<uint8_t>& bytes, MeshFormat format, const std::string& name,
                      const ResourceResolver& resolver = {}, LoadInfo* info = nullptr,
                      const LoadLimits& limits = {});

TriangleMesh readObj(const std::vector<uint8_t>& bytes, const std::string& name,
                     LoadInfo* info = nullptr, const LoadLimits& limits = {});
TriangleMesh readGltf(const std::vector<uint8_t>& bytes, bool binary, const std::string& name,
                      const ResourceResolver& resolver, LoadInfo* info = nullptr,
                      const LoadLimits& limits = {});

/// STL, binary or ASCII (told apart by content); corners with equal
/// coordinates are welded. ASCII coordinates are rounded to float32, as binary
/// STL stores them, so both exports of one part give the same mesh.
TriangleMesh readStl(const std::vector<uint8_t>& bytes, const std::string& name,
                     LoadInfo* info = nullptr, const LoadLimits& limits = {});
/// PLY, ASCII or binary (either byte order): the vertex element's x, y, z and
/// the face element's index list; other properties and elements are skipped.
TriangleMesh readPly(const std::vector<uint8_t>& bytes, const std::string& name,
                     LoadInfo* info = nullptr, const LoadLimits& limits = {});

/// Reads a whole file (IOError when it cannot be read).
std::vector<uint8_t> readFileBytes(const std::string& path);
/// Reads a mesh file from disk; external glTF buffers are resolved next to it.
/// The extension picks the format; without a known one the content must
/// identify it (detectFormat).
TriangleMesh readMeshFile(const std::string& path, LoadInfo* info = nullptr,
                          const LoadLimits& limits = {});

/// Polygon OBJ (faces of any size kept).
std::vector<uint8_t> writeObj(const PolygonMesh& mesh);
/// glTF 2.0: a triangulated TRIANGLES primitive plus the polygon edges as a
/// LINES primitive. `binary` selects GLB, otherwise a self-contained .gltf
/// with the buffer as a data URI.
std::vector<uint8_t> writeGltf(const PolygonMesh& mesh, bool binary);
/// Writes by extension (.obj, .gltf, .glb).
std::vector<uint8_t> writeMesh(const PolygonMesh& mesh, MeshFormat format);

/// Polylines as OBJ `l` elements, grouped: groups[g] is a name and its polylines.
struct PolylineGroup {
  std::string name;
  std::vector<std::vector<Vec3>> polylines;
};
std::vector<uint8_t> writeObjPolylines(const std::vector<PolylineGroup>& groups);

/// Writes bytes to path atomically (temporary file then rename): a failure
/// never leaves a partial file behind.
void writeFileAtomic(const std::string& path, const std::vector<uint8_t>& bytes);
/// Throws IOError (naming the path) when writeFileAtomic could not write
/// `path` (a missing folder, no permission): checked before any work, so
/// that a typo in an output path costs no remesh. Leaves no file behind.
void checkWritable(const std::string& path);

}  // namespace aq
