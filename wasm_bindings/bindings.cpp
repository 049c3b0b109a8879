// Embind module over aq::Pipeline (DESIGN.md §2 "WASM API"): the web worker
// and the node tests drive the remesher stage by stage through the Remesher
// class below. No geometry here: every method forwards to core/ and copies
// results out of the wasm heap into fresh typed arrays (one bulk copy each,
// no per-element JS calls), so callers may transfer them to another thread.
//
// Errors: methods that can fail return a JSON string; on failure it is
// {"exception": {"name": "InvalidInputError", "message": "..."}} with the same
// message the command-line tool prints. The JS wrapper (web/src/remesher.js)
// turns that into a thrown Error whose name is the C++ class name.
#include <emscripten/bind.h>
#include <emscripten/heap.h>
#include <emscripten/val.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cross_field.h"
#include "errors.h"
#include "io.h"
#include "mesh.h"
#include "pipeline.h"

using emscripten::val;
using nlohmann::json;

namespace {

// Copies a contiguous range into a new JS typed array (the heap may grow and
// detach views later, so views never escape).
template <typename T>
val copyOut(const char* type, const T* data, size_t n) {
  val array = val::global(type).new_(n);
  if (n > 0) array.call<void>("set", val(emscripten::typed_memory_view(n, data)));
  return array;
}

val floats(const std::vector<float>& v) { return copyOut("Float32Array", v.data(), v.size()); }
// Positions go out in double precision: a part 10⁻³ wide placed 1000 units
// from the origin keeps 10⁻¹³ of its size, where floats kept 6 % (the viewer
// draws them relative to the input's centre).
val doubles(const std::vector<double>& v) { return copyOut("Float64Array", v.data(), v.size()); }
val ints(const std::vector<int32_t>& v) { return copyOut("Int32Array", v.data(), v.size()); }
val bytes(const std::vector<uint8_t>& v) { return copyOut("Uint8Array", v.data(), v.size()); }

std::vector<uint8_t> bytesFromJs(const val& array) {
  // Accept Uint8Array, ArrayBuffer or any array-like of bytes.
  val view = array;
  if (array.instanceof (val::global("ArrayBuffer"))) view = val::global("Uint8Array").new_(array);
  const size_t n = view["length"].as<size_t>();
  std::vector<uint8_t> out(n);
  if (n > 0) val(emscripten::typed_memory_view(n, out.data())).call<void>("set", view);
  return out;
}

std::vector<double> flatten(const std::vector<aq::Vec3>& points) {
  std::vector<double> out;
  out.reserve(points.size() * 3);
  for (const aq::Vec3& p : points)
    for (int k = 0; k < 3; ++k) out.push_back(p[k]);
  return out;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string errorJson(const std::string& name, const std::string& message) {
  return json{{"exception", {{"name", name}, {"message", message}}}}.dump();
}

// Runs `body` and maps every exception to the error JSON (names as in errors.h).
template <typename F>
std::string guarded(const std::string& what, F&& body) {
  try {
    return body();
  } catch (const aq::CancelledError& e) {
    return errorJson("CancelledError", e.what());
  } catch (const aq::InvalidInputError& e) {
    return errorJson("InvalidInputError", e.what());
  } catch (const aq::ResourceLimitError& e) {
    return errorJson("ResourceLimitError", e.what());
  } catch (const aq::IOError& e) {
    return errorJson("IOError", e.what());
  } catch (const aq::Error& e) {
    return errorJson("Error", e.what());
  } catch (const std::bad_alloc&) {
    // The heap cannot grow further (MAXIMUM_MEMORY, ABORTING_MALLOC=0): every
    // allocation of the failed stage is unwound and freed, the module stays usable.
    return errorJson("ResourceLimitError",
                     what + ": out of memory (the WebAssembly heap is limited to " +
                         std::to_string((uint64_t{emscripten_get_heap_max()} + (1u << 20) - 1) >> 20) +
                         " MB); try a smaller model or a lower target");
  } catch (const json::exception& e) {
    return errorJson("UsageError", std::string("bad options: ") + e.what());
  } catch (const std::exception& e) {
    return errorJson("InternalError", "internal error on " + what + ": " + e.what());
  }
}

// Family (0/1) and kept flag from a line group's name. The core names groups
// e.g. "family0_kept" / "family1_removed" (see Pipeline::linePolylines()).
void classifyGroup(const std::string& name, int index, int* family, bool* kept) {
  const std::string n = lower(name);
  *kept = n.find("removed") == std::string::npos && n.find("eliminated") == std::string::npos;
  *family = index % 2;
  for (size_t i = 0; i < n.size(); ++i) {
    if (std::isdigit(static_cast<unsigned char>(n[i]))) {
      *family = n[i] - '0';
      return;
    }
  }
  if (n.find('v') != std::string::npos && n.find('u') == std::string::npos) *family = 1;
}

// Flattened polyline groups: positions (x,y,z per point), offsets into the
// point list per line (lines+1 entries), family and kept flag per line.
struct FlatLines {
  std::vector<double> positions;
  std::vector<int32_t> offsets{0};
  std::vector<int32_t> family;
  std::vector<int32_t> kept;
  std::vector<int32_t> group;  // index into groups per line
  std::vector<std::string> groups;

  explicit FlatLines(const std::vector<aq::PolylineGroup>& in) {
    // Group names carry the family as a 0- or 1-based digit ("family0",
    // "field_d1"...): shift so the smallest family seen is 0.
    std::vector<int> fam(in.size());
    std::vector<bool> keep(in.size());
    int lowest = 1 << 30;
    for (size_t g = 0; g < in.size(); ++g) {
      bool k = true;
      classifyGroup(in[g].name, static_cast<int>(g), &fam[g], &k);
      keep[g] = k;
      lowest = std::min(lowest, fam[g]);
    }
    for (size_t g = 0; g < in.size(); ++g) {
      groups.push_back(in[g].name);
      for (const auto& line : in[g].polylines) {
        for (const aq::Vec3& p : line)
          for (int c = 0; c < 3; ++c) positions.push_back(p[c]);
        offsets.push_back(static_cast<int32_t>(positions.size() / 3));
        family.push_back(fam[g] - lowest);
        kept.push_back(keep[g] ? 1 : 0);
        group.push_back(static_cast<int32_t>(g));
      }
    }
  }

  val toJs() const {
    val out = val::object();
    out.set("positions", doubles(positions));
    out.set("offsets", ints(offsets));
    out.set("family", ints(family));
    out.set("kept", ints(kept));
    out.set("group", ints(group));
    val names = val::array();
    for (const auto& n : groups) names.call<void>("push", n);
    out.set("groups", names);
    return out;
  }
};

aq::RemeshOptions parseOptions(const std::string& text, const aq::RemeshOptions& base) {
  aq::RemeshOptions o = base;
  if (text.empty()) return o;
  const json j = json::parse(text);
  if (!j.is_object()) throw aq::InvalidInputError("options must be a JSON object");
  auto number = [&](const char* a, const char* b) -> const json* {
    for (const char* key : {a, b})
      if (key && j.contains(key) && !j[key].is_null()) {
        if (!j[key].is_number())
          throw aq::InvalidInputError(std::string(key) + " must be a number");
        return &j[key];
      }
    return nullptr;
  };
  if (const json* v = number("targetVertices", "target_vertices")) {
    const double n = v->get<double>();
    if (n < 4 || n > 1e8)
      throw aq::InvalidInputError("target vertices must be from 4 to 100000000");
    o.target_vertices = static_cast<int>(n);
  }
  if (const json* v = number("spacing", nullptr)) {
    const double s = v->get<double>();
    if (!(s >= 0 && s < 1))
      throw aq::InvalidInputError(
          "spacing must be a fraction of the diagonal in (0, 1), or 0 = auto");
    o.spacing = s;
  }
  if (const json* v = number("alphaN", "alpha_n")) {
    if (v->get<double>() < 0) throw aq::InvalidInputError("alpha_n must be >= 0");
    o.alpha_n = v->get<double>();
  }
  if (const json* v = number("alphaV", "alpha_v")) {
    if (v->get<double>() < 0) throw aq::InvalidInputError("alpha_v must be >= 0");
    o.alpha_v = v->get<double>();
  }
  if (const json* v = number("creaseAngle", "crease_angle")) {
    const double deg = v->get<double>();
    if (!(deg >= 0 && deg < 180))
      throw aq::InvalidInputError("crease angle must be in degrees from 0 (off) to 180");
    o.creases.angle = deg * 3.14159265358979323846 / 180.0;
  }
  for (const char* key : {"quadsOnly", "quads_only"})
    if (j.contains(key) && !j[key].is_null()) {
      if (!j[key].is_boolean())
        throw aq::InvalidInputError(std::string(key) + " must be true or false");
      o.quads_only = j[key].get<bool>();
    }
  if (j.contains("mode") && !j["mode"].is_null()) {
    const std::string m = j["mode"].get<std::string>();
    if (m == "anisotropic")
      o.mode = aq::RemeshMode::Anisotropic;
    else if (m == "uniform")
      o.mode = aq::RemeshMode::Uniform;
    else
      throw aq::InvalidInputError("mode must be anisotropic or uniform, got '" + m + "'");
  }
  if (const json* v = number("maxTriangles", "max_triangles"))
    o.limits.max_triangles = static_cast<size_t>(v->get<double>());
  // The memory guard's limit (MB, estimated need): raising it past the 4 GB
  // heap lets a run reach a real allocation failure (std::bad_alloc), which
  // guarded() reports as ResourceLimitError.
  if (const json* v = number("maxMemoryMb", "max_memory_mb")) {
    if (!(v->get<double>() >= 1)) throw aq::InvalidInputError("max_memory_mb must be at least 1");
    o.limits.max_memory_mb = static_cast<size_t>(std::min(v->get<double>(), 1e15));
  }
  return o;
}

aq::MeshFormat parseFormat(const std::string& format, const std::string& name,
                           const std::vector<uint8_t>& data) {
  const std::string f = lower(format);
  if (f == "obj") return aq::MeshFormat::Obj;
  if (f == "gltf") return aq::MeshFormat::Gltf;
  if (f == "glb") return aq::MeshFormat::Glb;
  if (f == "stl") return aq::MeshFormat::Stl;
  if (f == "ply") return aq::MeshFormat::Ply;
  if (!f.empty() && f != "auto")
    throw aq::InvalidInputError(name + ": unknown format '" + format + "'");
  const aq::MeshFormat byName = aq::formatFromName(name);
  return byName != aq::MeshFormat::Unknown ? byName : aq::sniffFormat(data);
}

}  // namespace

/// The stage-by-stage remesher exposed to JavaScript.
class Remesher {
 public:
  Remesher() : pipeline_(newPipeline()) {}

  /// fn(stage, fraction) -> false cancels; undefined/null removes it.
  void setProgressCallback(val fn) { progress_ = fn; }

  /// Extra files for a .gltf's external buffers (matched by URI or base name).
  void addResource(const std::string& uri, val data) { resources_[uri] = bytesFromJs(data); }
  void clearResources() { resources_.clear(); }

  /// Parses, repairs and normalizes a mesh file. Returns a summary JSON. On
  /// failure the previously loaded mesh and result are kept.
  std::string load(val data, const std::string& name, const std::string& format) {
    return guarded(name, [&] {
      const std::vector<uint8_t> in = bytesFromJs(data);
      const aq::MeshFormat fmt = parseFormat(format, name, in);
      auto resolver = [this](const std::string& uri, std::vector<uint8_t>* out) {
        auto it = resources_.find(uri);
        if (it == resources_.end()) {
          const size_t slash = uri.find_last_of("/\\");
          if (slash != std::string::npos) it = resources_.find(uri.substr(slash + 1));
        }
        if (it == resources_.end()) return false;
        *out = it->second;
        return true;
      };
      // Load into a fresh pipeline so that a bad file leaves the current one intact.
      auto fresh = newPipeline();
      fresh->load(in, fmt, name, resolver, options_.limits, options_.clean);
      pipeline_ = std::move(fresh);
      name_ = name;
      remeshed_ = false;
      return summary().dump();
    });
  }

  /// Runs every stage after load. optionsJson: {targetVertices, spacing,
  /// alphaN, alphaV, mode, quadsOnly, creaseAngle (degrees, 0 = off), maxTriangles,
  /// maxMemoryMb}; missing fields keep
  /// their previous values.
  std::string remesh(const std::string& optionsJson) {
    return guarded(name_, [&] {
      if (!pipeline_->loaded()) throw aq::InvalidInputError("no mesh loaded");
      const aq::RemeshOptions o = parseOptions(optionsJson, options_);
      remeshed_ = false;
      pipeline_->remesh(o);
      options_ = o;
      remeshed_ = true;
      return pipeline_->statistics().toJson(-1);
    });
  }

  /// A new vertex target: re-extracts from the kept elimination sequence
  /// (milliseconds); a uniform run, or a target in another dense bucket, is
  /// remeshed again (retargetRemeshed() then says so: new field and lines).
  std::string retarget(int targetVertices) { return retargetImpl(targetVertices, true); }
  /// The slider's path: the same without the metrics stage (distance and
  /// alignment read 0, stats.metrics_pending is true until measure()).
  std::string retargetFast(int targetVertices) { return retargetImpl(targetVertices, false); }
  /// Runs the metrics stage on the current result.
  std::string measure() {
    return guarded(name_, [&] {
      if (!pipeline_->loaded() || !remeshed_) throw aq::InvalidInputError("no remeshed model");
      pipeline_->measure();
      return pipeline_->statistics().toJson(-1);
    });
  }

  std::string retargetImpl(int targetVertices, bool withMetrics) {
    return guarded(name_, [&] {
      if (!pipeline_->loaded()) throw aq::InvalidInputError("no mesh loaded");
      if (targetVertices < 4) throw aq::InvalidInputError("target vertices must be at least 4");
      if (!remeshed_) {
        aq::RemeshOptions o = options_;
        o.target_vertices = targetVertices;
        pipeline_->remesh(o);
        options_ = o;
        remeshed_ = true;
        retarget_remeshed_ = true;
      } else {
        retarget_remeshed_ = pipeline_->retarget(targetVertices, withMetrics);
        options_.target_vertices = targetVertices;
      }
      return pipeline_->statistics().toJson(-1);
    });
  }

  std::string statsJson() const { return pipeline_->statistics().toJson(-1); }
  std::string summaryJson() const { return summary().dump(); }
  bool loaded() const { return pipeline_->loaded(); }
  bool remeshed() const { return remeshed_; }
  bool retargetRemeshed() const { return retarget_remeshed_; }

  // ---- the repaired input (original units) ----
  val inputPositions() const { return doubles(flatten(pipeline_->inputMesh().positions)); }
  val inputTriangles() const {
    const auto& t = pipeline_->inputMesh().triangles;
    return copyOut("Int32Array", t.empty() ? nullptr : t[0].data(), t.size() * 3);
  }

  // ---- the polygon result (original units) ----
  val resultPositions() const { return doubles(flatten(pipeline_->result().positions)); }
  val resultFaceOffsets() const { return ints(pipeline_->result().offsets); }
  val resultFaceIndices() const { return ints(pipeline_->result().indices); }
  /// The result's triangles (aq::triangulate: faceSize − 2 per face, in face
  /// order, inside non-convex faces too), 3 indices each into resultPositions.
  val resultTriangles() const {
    const aq::TriangleMesh tris = aq::triangulate(pipeline_->result());
    return copyOut("Int32Array", tris.triangles.empty() ? nullptr : tris.triangles[0].data(),
                   tris.triangles.size() * 3);
  }
  /// Face size of each triangle of resultTriangles() (to highlight non-quads).
  val resultTriangleFaceSizes() const {
    const aq::PolygonMesh& m = pipeline_->result();
    std::vector<int32_t> sizes;
    for (int f = 0; f < m.numFaces(); ++f)
      for (int k = 1; k + 1 < m.faceSize(f); ++k) sizes.push_back(m.faceSize(f));
    return ints(sizes);
  }
  /// Per triangle of resultTriangles(): 1 where its face came from a repair
  /// (a cell's own triangles stitched to its corners), else 0.
  val resultTriangleRepaired() const {
    const aq::PolygonMesh& m = pipeline_->result();
    const std::vector<char>& repaired = pipeline_->repairedFaces();
    std::vector<uint8_t> flags;
    for (int f = 0; f < m.numFaces(); ++f)
      for (int k = 1; k + 1 < m.faceSize(f); ++k)
        flags.push_back(f < static_cast<int>(repaired.size()) && repaired[f] ? 1 : 0);
    return bytes(flags);
  }
  /// Each polygon edge once, as index pairs (crisp quad edges, no diagonals).
  val resultEdges() const {
    const aq::PolygonMesh& m = pipeline_->result();
    std::vector<int32_t> edges;
    edges.reserve(m.indices.size() * 2);
    for (int f = 0; f < m.numFaces(); ++f) {
      const int* c = m.face(f);
      const int n = m.faceSize(f);
      for (int k = 0; k < n; ++k) {
        const int a = c[k], b = c[(k + 1) % n];
        // An interior edge is seen from both sides: keep the a<b copy, and a
        // boundary edge (seen once) whichever way it runs.
        edges.push_back(a);
        edges.push_back(b);
      }
    }
    // Deduplicate unordered pairs.
    std::vector<std::pair<int, int>> pairs;
    pairs.reserve(edges.size() / 2);
    for (size_t i = 0; i < edges.size(); i += 2)
      pairs.emplace_back(std::min(edges[i], edges[i + 1]), std::max(edges[i], edges[i + 1]));
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    std::vector<int32_t> out;
    out.reserve(pairs.size() * 2);
    for (const auto& [a, b] : pairs) out.insert(out.end(), {a, b});
    return ints(out);
  }

  // ---- inspection layers ----
  /// {positions, offsets, family, kept, groups} of the dense curvature lines.
  val lines() const { return FlatLines(pipeline_->linePolylines()).toJs(); }
  /// {positions, offsets, ...} of the cross field segments.
  val field() const { return FlatLines(pipeline_->fieldPolylines()).toJs(); }
  /// {positions, offsets, ...} of the detected crease curves (empty with creases off).
  val creases() const { return FlatLines(pipeline_->creasePolylines()).toJs(); }
  /// {positions: Float64Array (x,y,z per singularity), indices: Float32Array}.
  val singularities() const {
    // At the centroid of the working-mesh triangle that holds each one, in input units.
    val out = val::object();
    std::vector<double> pos;
    std::vector<float> index;
    for (const auto& [position, singularity_index] : pipeline_->singularityPositions()) {
      for (int k = 0; k < 3; ++k) pos.push_back(position[k]);
      index.push_back(static_cast<float>(singularity_index));
    }
    out.set("positions", doubles(pos));
    out.set("indices", floats(index));
    return out;
  }

  // ---- export ----
  /// The result as file bytes: "obj" (polygons), "gltf" or "glb".
  val exportMesh(const std::string& format) const {
    const std::string f = lower(format);
    aq::MeshFormat fmt = f == "glb"    ? aq::MeshFormat::Glb
                         : f == "gltf" ? aq::MeshFormat::Gltf
                                       : aq::MeshFormat::Obj;
    try {
      return bytes(aq::writeMesh(pipeline_->result(), fmt));
    } catch (const std::exception&) {
      return val::null();
    }
  }
  /// The dense lines as OBJ polylines (as `anisoquad --lines`).
  val exportLines() const { return bytes(aq::writeObjPolylines(pipeline_->linePolylines())); }
  /// The cross field as OBJ segments (as `anisoquad --field`).
  val exportField() const { return bytes(aq::writeObjPolylines(pipeline_->fieldPolylines())); }

 private:
  std::unique_ptr<aq::Pipeline> newPipeline() {
    return std::make_unique<aq::Pipeline>([this](const std::string& stage, double fraction) {
      return reportProgress(stage, fraction);
    });
  }

  bool reportProgress(const std::string& stage, double fraction) {
    if (progress_.isUndefined() || progress_.isNull()) return true;
    const val r = progress_(stage, fraction);
    return !(r.isFalse());
  }

  json summary() const {
    const aq::TriangleMesh& m = pipeline_->inputMesh();
    const aq::BoundingBox box = aq::boundingBox(m.positions);
    json j = json::parse(pipeline_->statistics().toJson(-1));
    return json{{"name", name_},
                {"vertices", m.numVertices()},
                {"faces", m.numFaces()},
                {"bbox",
                 {{"min", {box.min.x(), box.min.y(), box.min.z()}},
                  {"max", {box.max.x(), box.max.y(), box.max.z()}},
                  {"diagonal", box.diagonal()}}},
                {"input", j["input"]},
                {"timings_ms", j["timings_ms"]}};
  }

  val progress_ = val::undefined();
  std::unique_ptr<aq::Pipeline> pipeline_;
  aq::RemeshOptions options_;
  std::map<std::string, std::vector<uint8_t>> resources_;
  std::string name_;
  bool remeshed_ = false;
  bool retarget_remeshed_ = false;
};

EMSCRIPTEN_BINDINGS(aniso_quad) {
  emscripten::class_<Remesher>("Remesher")
      .constructor<>()
      .function("setProgressCallback", &Remesher::setProgressCallback)
      .function("addResource", &Remesher::addResource)
      .function("clearResources", &Remesher::clearResources)
      .function("load", &Remesher::load)
      .function("remesh", &Remesher::remesh)
      .function("retarget", &Remesher::retarget)
      .function("retargetFast", &Remesher::retargetFast)
      .function("retargetRemeshed", &Remesher::retargetRemeshed)
      .function("measure", &Remesher::measure)
      .function("statsJson", &Remesher::statsJson)
      .function("summaryJson", &Remesher::summaryJson)
      .function("loaded", &Remesher::loaded)
      .function("remeshed", &Remesher::remeshed)
      .function("inputPositions", &Remesher::inputPositions)
      .function("inputTriangles", &Remesher::inputTriangles)
      .function("resultPositions", &Remesher::resultPositions)
      .function("resultFaceOffsets", &Remesher::resultFaceOffsets)
      .function("resultFaceIndices", &Remesher::resultFaceIndices)
      .function("resultTriangles", &Remesher::resultTriangles)
      .function("resultTriangleFaceSizes", &Remesher::resultTriangleFaceSizes)
      .function("resultTriangleRepaired", &Remesher::resultTriangleRepaired)
      .function("resultEdges", &Remesher::resultEdges)
      .function("lines", &Remesher::lines)
      .function("field", &Remesher::field)
      .function("creases", &Remesher::creases)
      .function("singularities", &Remesher::singularities)
      .function("exportMesh", &Remesher::exportMesh)
      .function("exportLines", &Remesher::exportLines)
      .function("exportField", &Remesher::exportField);
}
