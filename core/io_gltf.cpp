// glTF 2.0 / GLB reader (tinygltf parses the container; accessors are decoded
// and bounds-checked here) and writer (written directly, no images).
//
// Hostile files: everything the file controls is bounded before tinygltf or
// the decoder acts on it (LoadLimits): the GLB chunk layout, the JSON nesting
// depth and the memory its objects will take (one SAX pre-scan, iterative),
// the asset version, the external buffers' bytes, every accessor against its
// bytes, the vertex and triangle totals before decoding, and the node and
// primitive instances of the scene, which is walked without recursion.
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <unordered_map>

#include "errors.h"
#include "io.h"
#include "pipeline.h"  // the memory estimate that bounds instanced geometry

namespace aq {
namespace {

using Matrix4 = Eigen::Matrix4d;

// Filesystem callbacks that route every file access through the resolver, so
// the browser (no filesystem) and the CLI (disk) share one code path. tinygltf
// asks whether a file exists and then reads it: the bytes are read once and
// kept for the read. All resources together may hold at most `budget` bytes.
// An aq::Error thrown by the resolver is kept and rethrown once tinygltf has
// returned (no exception crosses tinygltf's frames).
struct ResolverContext {
  ResolverContext(const ResourceResolver* r, const std::string* n, size_t b)
      : resolver(r), name(n), budget(b) {}
  const ResourceResolver* resolver;
  const std::string* name;
  size_t budget;
  size_t used = 0;
  std::string cached_path;
  std::vector<uint8_t> cached;
  std::exception_ptr error;

  bool fetch(const std::string& path) {
    if (error) return false;
    if (path == cached_path) return true;
    if (!resolver || !*resolver) return false;
    std::vector<uint8_t> bytes;
    try {
      if (!(*resolver)(path, &bytes)) return false;
    } catch (const Error&) {
      error = std::current_exception();
      return false;
    }
    if (bytes.size() > budget - used) {
      error = std::make_exception_ptr(
          ResourceLimitError(*name + ": external buffers hold more than the limit of " +
                             std::to_string(budget >> 20) + " MiB (at '" + path + "')"));
      return false;
    }
    used += bytes.size();
    cached_path = path;
    cached = std::move(bytes);
    return true;
  }
};

bool resolverFileExists(const std::string& path, void* user) {
  return static_cast<ResolverContext*>(user)->fetch(path);
}
std::string resolverExpand(const std::string& path, void*) { return path; }
bool resolverRead(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                  void* user) {
  auto* ctx = static_cast<ResolverContext*>(user);
  if (ctx->fetch(path)) {
    *out = std::move(ctx->cached);
    ctx->cached_path.clear();
    ctx->cached.clear();
    return true;
  }
  if (err) *err += "missing file '" + path + "'";
  return false;
}
bool resolverWrite(std::string*, const std::string&, const std::vector<unsigned char>&, void*) {
  return false;
}
// Images are irrelevant for geometry: accept them without decoding.
bool ignoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                 const unsigned char*, int, void*) {
  return true;
}

uint32_t readU32(const std::vector<uint8_t>& bytes, size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, bytes.data() + at, 4);
  return v;
}

struct GlbLayout {
  size_t json_offset = 20, json_size = 0;
  size_t length = 0;  // the container's declared length (trailing bytes ignored)
};

// Checks the GLB header and chunk table completely before tinygltf reads it
// (tinygltf 2.7 lets the BIN chunk run 8 bytes past the declared length).
GlbLayout checkGlbContainer(const std::vector<uint8_t>& bytes, const std::string& name) {
  if (bytes.size() < 20 || std::memcmp(bytes.data(), "glTF", 4) != 0)
    throw InvalidInputError(name + ": not a GLB file (bad header)");
  const uint32_t version = readU32(bytes, 4);
  if (version != 2)
    throw InvalidInputError(name + ": GLB container version " + std::to_string(version) +
                            " is not supported (this reader reads version 2)");
  GlbLayout layout;
  layout.length = readU32(bytes, 8);
  if (layout.length > bytes.size())
    throw InvalidInputError(name + ": truncated GLB (header says " + std::to_string(layout.length) +
                            " bytes, file has " + std::to_string(bytes.size()) + ")");
  layout.json_size = readU32(bytes, 12);
  if (readU32(bytes, 16) != 0x4E4F534A)  // "JSON"
    throw InvalidInputError(name + ": GLB's first chunk is not JSON");
  const uint64_t json_end = 20 + uint64_t(layout.json_size);
  if (layout.json_size == 0 || json_end > layout.length)
    throw InvalidInputError(name + ": GLB's JSON chunk (" + std::to_string(layout.json_size) +
                            " bytes) runs past the end of the file");
  if (json_end < layout.length) {
    if (json_end + 8 > layout.length)
      throw InvalidInputError(name + ": GLB ends inside a chunk header");
    const uint64_t bin_size = readU32(bytes, json_end);
    if (json_end + 8 + bin_size > layout.length)
      throw InvalidInputError(name + ": GLB's BIN chunk (" + std::to_string(bin_size) +
                              " bytes) runs past the end of the file");
  }
  return layout;
}

// Parses "MAJOR.MINOR" (glTF's version pattern); false when it is not one.
// Parts saturate at 10^9: any such version is unsupported anyway.
bool parseVersion(const std::string& text, unsigned long long* major, unsigned long long* minor) {
  const size_t dot = text.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == text.size()) return false;
  unsigned long long parts[2] = {0, 0};
  for (size_t i = 0; i < text.size(); ++i) {
    if (i == dot) continue;
    if (!(text[i] >= '0' && text[i] <= '9')) return false;
    unsigned long long& part = parts[i > dot];
    part = std::min(part * 10 + static_cast<unsigned>(text[i] - '0'), 1'000'000'000ull);
  }
  *major = parts[0];
  *minor = parts[1];
  return true;
}

// One pass of nlohmann's SAX parser (iterative) over the glTF JSON before any
// recursive parser sees it: bounds the nesting depth, estimates the memory the
// DOM and tinygltf's objects will take (and stops as soon as it exceeds the
// budget, so a huge document is not scanned to its end), and collects the
// asset version and which buffers have a uri.
class GltfJsonScan {
 public:
  using json = nlohmann::json;

  GltfJsonScan(const std::string& name, const LoadLimits& limits)
      : name_(name),
        max_depth_(limits.max_json_depth),
        budget_(static_cast<double>(std::min(limits.max_gltf_structure_mb, limits.max_memory_mb)) *
                (1 << 20)) {}

  /// Throws the first problem found; afterwards the collected facts are valid.
  void run(const char* begin, const char* end) {
    if (!json::sax_parse(begin, end, this) && error_.empty()) error_ = "cannot parse glTF JSON";
    if (!error_.empty()) {
      if (resource_error_) throw ResourceLimitError(name_ + ": " + error_);
      throw InvalidInputError(name_ + ": " + error_);
    }
  }

  bool has_version = false, has_min_version = false;
  std::string version, min_version;
  std::vector<char> buffer_has_uri;  // per entry of "buffers"

  // ---- nlohmann::json_sax interface ----
  bool null() { return scalar(); }
  bool boolean(bool) { return scalar(); }
  bool number_integer(json::number_integer_t) { return scalar(); }
  bool number_unsigned(json::number_unsigned_t value) {
    // Sizes and offsets beyond 32 bits cannot describe bytes of any accepted
    // file; tinygltf would keep them in a size_t, which wasm truncates.
    const bool member = !stack_.empty() && !stack_.back().array;
    if (value > 0xFFFFFFFFull && member && stack_.back().role != Role::Extras &&
        (key_ == "count" || key_ == "byteLength" || key_ == "byteOffset" || key_ == "byteStride"))
      return failWith(key_ + " " + std::to_string(value) + " is larger than any buffer");
    return scalar();
  }
  bool number_float(json::number_float_t, const json::string_t&) { return scalar(); }
  bool string(json::string_t& value) {
    if (!stack_.empty()) {
      const Role parent = stack_.back().role;
      if (parent == Role::Asset && key_ == "version") {
        has_version = true;
        version = value;
      } else if (parent == Role::Asset && key_ == "minVersion") {
        has_min_version = true;
        min_version = value;
      } else if (parent == Role::Buffer && key_ == "uri") {
        buffer_has_uri.back() = 1;
      }
    }
    return scalar();
  }
  bool binary(json::binary_t&) { return scalar(); }
  bool start_object(std::size_t) { return open(false); }
  bool key(json::string_t& value) {
    key_ = value;
    cost_ += kMemberBytes;
    return true;
  }
  bool end_object() { return close(); }
  bool start_array(std::size_t) { return open(true); }
  bool end_array() { return close(); }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) {
    error_ = e.what();
    return false;
  }

 private:
  // What a container is, as far as the estimate and the collected facts care.
  enum class Role { Root, TopArray, TopElement, Asset, Buffer, ElementArray, Extras, Other };
  struct Level {
    bool array;
    Role role;
    std::string key;       // for arrays: the key they are stored under
    double element_bytes;  // what tinygltf allocates per object element of this array
    size_t elements = 0;
  };

  // DOM: a json value is 16 bytes (twice that in a growing array); objects and
  // arrays add their container, members a map node with the key.
  static constexpr double kValueBytes = 16, kObjectBytes = 64, kArrayBytes = 40, kMemberBytes = 96;
  // tinygltf::Value for extras / extensions (a map or vector entry).
  static constexpr double kExtrasValueBytes = sizeof(tinygltf::Value) + 64;

  // tinygltf's object per element of a top-level array (twice: its vector grows
  // by doubling), 0 for arrays it does not turn into objects.
  static double topElementBytes(const std::string& key) {
    const double growth = 2.0;
    if (key == "accessors") return growth * sizeof(tinygltf::Accessor);
    if (key == "animations") return growth * sizeof(tinygltf::Animation);
    if (key == "buffers") return growth * sizeof(tinygltf::Buffer);
    if (key == "bufferViews") return growth * sizeof(tinygltf::BufferView);
    if (key == "cameras") return growth * sizeof(tinygltf::Camera);
    if (key == "images") return growth * sizeof(tinygltf::Image);
    if (key == "materials") return growth * sizeof(tinygltf::Material);
    if (key == "meshes") return growth * sizeof(tinygltf::Mesh);
    if (key == "nodes") return growth * sizeof(tinygltf::Node);
    if (key == "samplers") return growth * sizeof(tinygltf::Sampler);
    if (key == "scenes") return growth * sizeof(tinygltf::Scene);
    if (key == "skins") return growth * sizeof(tinygltf::Skin);
    if (key == "textures") return growth * sizeof(tinygltf::Texture);
    return 0;
  }
  // Object arrays inside elements (and KHR_lights_punctual's lights).
  static double nestedElementBytes(const std::string& key) {
    const double growth = 2.0;
    if (key == "primitives") return growth * sizeof(tinygltf::Primitive);
    if (key == "channels") return growth * sizeof(tinygltf::AnimationChannel);
    if (key == "samplers") return growth * sizeof(tinygltf::AnimationSampler);
    if (key == "targets") return growth * 64;  // a std::map<std::string, int> each
    if (key == "lights") return growth * sizeof(tinygltf::Light);
    return 0;
  }

  // Accounts one value (scalar or container) in the current container.
  bool value(bool object) {
    cost_ += kValueBytes;
    if (!stack_.empty()) {
      Level& parent = stack_.back();
      if (parent.array) cost_ += kValueBytes;
      if (object && parent.array) cost_ += parent.element_bytes;
      if (parent.role == Role::Extras) cost_ += kExtrasValueBytes;
      if (parent.role == Role::TopArray && ++parent.elements > largest_count_) {
        largest_count_ = parent.elements;
        largest_key_ = parent.key;
      }
    }
    if (cost_ > budget_) {
      resource_error_ = true;
      return failWith("the glTF JSON holds too many objects to parse within the limit of " +
                      std::to_string(static_cast<size_t>(budget_) >> 20) + " MB" +
                      (largest_key_.empty() ? std::string()
                                            : " (at least " + std::to_string(largest_count_) + " " +
                                                  largest_key_ + ")"));
    }
    return true;
  }
  bool scalar() { return value(false); }

  bool open(bool array) {
    if (stack_.size() >= max_depth_)
      return failWith("JSON nested more than " + std::to_string(max_depth_) + " levels deep");
    if (!value(!array)) return false;
    cost_ += array ? kArrayBytes : kObjectBytes;
    Role role = Role::Other;
    double element_bytes = 0;
    if (stack_.empty()) {
      role = Role::Root;
    } else {
      const Level& parent = stack_.back();
      const bool keyed = !parent.array;
      if (parent.role == Role::Extras || (keyed && (key_ == "extras" || key_ == "extensions"))) {
        role = Role::Extras;
        if (array && keyed) element_bytes = nestedElementBytes(key_);  // KHR_lights_punctual
      } else if (parent.role == Role::Root && array) {
        role = Role::TopArray;
        element_bytes = topElementBytes(key_);
        if (key_ == "buffers") buffer_has_uri.clear();  // a repeated key replaces the array
      } else if (parent.role == Role::Root && !array && key_ == "asset") {
        role = Role::Asset;
      } else if (parent.role == Role::TopArray && !array) {
        role = parent.key == "buffers" ? Role::Buffer : Role::TopElement;
        if (role == Role::Buffer) buffer_has_uri.push_back(0);
      } else if (array && keyed) {
        role = Role::ElementArray;
        element_bytes = nestedElementBytes(key_);
      }
    }
    stack_.push_back({array, role, array ? key_ : std::string(), element_bytes, 0});
    return true;
  }

  bool close() {
    stack_.pop_back();
    // The key that named this container is done; the parent's next key follows.
    key_.clear();
    return true;
  }

  bool failWith(const std::string& message) {
    if (error_.empty()) error_ = message;
    return false;
  }

  const std::string& name_;
  size_t max_depth_;
  double budget_;
  double cost_ = 0;
  std::vector<Level> stack_;
  std::string key_;
  std::string error_;
  bool resource_error_ = false;
  std::string largest_key_;  // the top-level array with the most elements so far
  size_t largest_count_ = 0;
};

// The most triangles whose remesh fits the memory limit (the pipeline's
// monotonic estimate): a scene that instances a mesh many times stops there,
// not at max_triangles after gigabytes of copies.
size_t trianglesWithinMemory(const LoadLimits& limits) {
  const double budget = static_cast<double>(limits.max_memory_mb);
  size_t lo = 0, hi = limits.max_triangles;
  if (estimatePeakMemoryMb(hi) <= budget) return hi;
  while (lo + 1 < hi) {
    const size_t mid = lo + (hi - lo) / 2;
    (estimatePeakMemoryMb(mid) <= budget ? lo : hi) = mid;
  }
  return lo;
}

// The asset's version: glTF 2.0 loaders must refuse another major version and
// a minVersion above what they read.
void checkAssetVersion(const GltfJsonScan& scan, const std::string& name) {
  if (!scan.has_version) throw InvalidInputError(name + ": no asset.version (not a glTF 2.0 file)");
  unsigned long long major = 0, minor = 0;
  if (!parseVersion(scan.version, &major, &minor))
    throw InvalidInputError(name + ": asset.version '" + scan.version +
                            "' is not a glTF version (MAJOR.MINOR)");
  if (major != 2)
    throw InvalidInputError(name + ": glTF version " + scan.version +
                            " is not supported (this reader reads glTF 2.x)");
  if (scan.has_min_version) {
    if (!parseVersion(scan.min_version, &major, &minor))
      throw InvalidInputError(name + ": asset.minVersion '" + scan.min_version +
                              "' is not a glTF version (MAJOR.MINOR)");
    if (major != 2 || minor > 0)
      throw InvalidInputError(name + ": requires glTF " + scan.min_version +
                              " (asset.minVersion); this reader reads glTF 2.0");
  }
}

size_t componentSize(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    case TINYGLTF_COMPONENT_TYPE_DOUBLE:
      return 8;
    default:
      return 0;
  }
}

double readComponent(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
      int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
  }
  return 0.0;
}

bool isUnsignedIndexType(int type) {
  return type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
         type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
         type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
}

// Validates accessors against the bytes that back them and decodes them.
// validate() does every check without allocating, so callers can bound the
// totals before a decode whose size the file chose.
class AccessorReader {
 public:
  // `max_elements` bounds any accessor's count; it matters for accessors
  // without a buffer view (zeros plus a sparse override), whose count is not
  // backed by any bytes of the file.
  AccessorReader(const tinygltf::Model& model, const std::string& name, size_t max_elements)
      : model_(model), name_(name), max_elements_(max_elements) {}

  // Checks accessor `index` completely; returns its element count.
  size_t validate(int index, int expected_components, const char* what) const {
    if (index < 0 || index >= static_cast<int>(model_.accessors.size()))
      fail(std::string(what) + " accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& acc = model_.accessors[index];
    const int components = tinygltf::GetNumComponentsInType(acc.type);
    if (components != expected_components)
      fail(std::string(what) + " accessor " + std::to_string(index) + " has " +
           std::to_string(components) + " components, expected " +
           std::to_string(expected_components));
    if (componentSize(acc.componentType) == 0)
      fail(std::string(what) + " accessor has an invalid component type");
    const size_t count = acc.count;
    if (count > (size_t(1) << 31)) fail(std::string(what) + " accessor count is absurd");
    if (acc.bufferView >= 0) {
      validateView(acc.bufferView, acc.byteOffset, count, components, acc.componentType, what);
    } else if (!acc.sparse.isSparse) {
      fail(std::string(what) + " accessor has no buffer view");
    }
    if (count > max_elements_)
      throw ResourceLimitError(name_ + ": " + what + " accessor claims " + std::to_string(count) +
                               " elements, more than the limits allow");
    if (acc.sparse.isSparse) {
      const auto& sp = acc.sparse;
      if (sp.count < 0 || static_cast<size_t>(sp.count) > count)
        fail(std::string(what) + " sparse accessor count out of range");
      if (!isUnsignedIndexType(sp.indices.componentType))
        fail(std::string(what) + " sparse indices must be unsigned bytes, shorts or ints");
      validateView(sp.indices.bufferView, sp.indices.byteOffset, sp.count, 1,
                   sp.indices.componentType, "sparse indices");
      validateView(sp.values.bufferView, sp.values.byteOffset, sp.count, components,
                   acc.componentType, "sparse values");
    }
    return count;
  }

  // Decodes accessor `index` into count x components doubles (row-major).
  std::vector<double> read(int index, int expected_components, const char* what) const {
    const size_t count = validate(index, expected_components, what);
    const tinygltf::Accessor& acc = model_.accessors[index];
    const size_t components = static_cast<size_t>(expected_components);
    std::vector<double> values;
    if (acc.bufferView >= 0) {
      values = decodeView(acc.bufferView, acc.byteOffset, count, expected_components,
                          acc.componentType, acc.normalized);
    } else {
      values.assign(count * components, 0.0);  // zeros under a sparse override
    }
    if (acc.sparse.isSparse) {
      const auto& sp = acc.sparse;
      const size_t n = static_cast<size_t>(sp.count);
      const std::vector<double> indices = decodeView(sp.indices.bufferView, sp.indices.byteOffset,
                                                     n, 1, sp.indices.componentType, false);
      const std::vector<double> sparse_values =
          decodeView(sp.values.bufferView, sp.values.byteOffset, n, expected_components,
                     acc.componentType, acc.normalized);
      for (size_t i = 0; i < n; ++i) {
        const double target = indices[i];
        if (!(target >= 0 && target < static_cast<double>(count)))
          fail(std::string(what) + " sparse index " +
               std::to_string(static_cast<unsigned long long>(target)) + " out of range (" +
               std::to_string(count) + " elements)");
        for (size_t c = 0; c < components; ++c)
          values[static_cast<size_t>(target) * components + c] = sparse_values[i * components + c];
      }
    }
    return values;
  }

  [[noreturn]] void fail(const std::string& message) const {
    throw InvalidInputError(name_ + ": " + message);
  }

 private:
  // The count elements lie inside the view and the view inside its buffer
  // (64-bit arithmetic: wasm's size_t is 32 bits).
  void validateView(int view_index, size_t byte_offset, size_t count, int components,
                    int component_type, const char* what) const {
    if (view_index < 0 || view_index >= static_cast<int>(model_.bufferViews.size()))
      fail(std::string(what) + ": buffer view " + std::to_string(view_index) + " does not exist");
    const tinygltf::BufferView& view = model_.bufferViews[view_index];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model_.buffers.size()))
      fail(std::string(what) + ": buffer " + std::to_string(view.buffer) + " does not exist");
    const uint64_t data_size = model_.buffers[view.buffer].data.size();
    const uint64_t csize = componentSize(component_type);
    if (csize == 0) fail(std::string(what) + ": invalid component type");
    const uint64_t element = csize * static_cast<uint64_t>(components);
    const uint64_t stride = view.byteStride ? view.byteStride : element;
    if (stride < element) fail(std::string(what) + ": byte stride smaller than an element");
    const uint64_t view_offset = view.byteOffset, view_length = view.byteLength;
    if (view_offset > data_size || view_length > data_size - view_offset)
      fail(std::string(what) + ": buffer view lies outside its buffer (missing or truncated data)");
    if (count > 0) {
      const uint64_t needed = uint64_t(byte_offset) + stride * (uint64_t(count) - 1) + element;
      if (byte_offset > view_length || needed > view_length)
        fail(std::string(what) + ": accessor reads past the end of its buffer view (" +
             std::to_string(count) + " elements claimed)");
    }
  }

  // Decodes a validated range.
  std::vector<double> decodeView(int view_index, size_t byte_offset, size_t count, int components,
                                 int component_type, bool normalized) const {
    const tinygltf::BufferView& view = model_.bufferViews[view_index];
    const std::vector<unsigned char>& data = model_.buffers[view.buffer].data;
    const size_t csize = componentSize(component_type);
    const size_t element = csize * components;
    const size_t stride = view.byteStride ? view.byteStride : element;
    std::vector<double> values(count * components);
    const unsigned char* base = data.data() + view.byteOffset + byte_offset;
    for (size_t i = 0; i < count; ++i)
      for (int c = 0; c < components; ++c)
        values[i * components + c] =
            readComponent(base + i * stride + c * csize, component_type, normalized);
    return values;
  }

  const tinygltf::Model& model_;
  const std::string& name_;
  size_t max_elements_;
};

Matrix4 nodeMatrix(const tinygltf::Node& node) {
  Matrix4 m = Matrix4::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[c * 4 + r];  // column-major
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3)
    t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4) {
    Eigen::Quaterniond q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
    if (q.norm() > 0) t.rotate(q.normalized());
  }
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t.matrix();
}

}  // namespace

TriangleMesh readGltf(const std::vector<uint8_t>& bytes, bool binary, const std::string& name,
                      const ResourceResolver& resolver, LoadInfo* info, const LoadLimits& limits) {
  if (bytes.empty()) throw InvalidInputError(name + ": empty file");
  if (bytes.size() > limits.max_bytes)
    throw ResourceLimitError(name + ": file is larger than the limit of " +
                             std::to_string(limits.max_bytes >> 20) + " MiB");
  const char* json_begin = reinterpret_cast<const char*>(bytes.data());
  size_t json_size = bytes.size(), container_size = bytes.size();
  if (binary) {
    const GlbLayout layout = checkGlbContainer(bytes, name);
    json_begin += layout.json_offset;
    json_size = layout.json_size;
    container_size = layout.length;
  }
  GltfJsonScan scan(name, limits);
  scan.run(json_begin, json_begin + json_size);
  checkAssetVersion(scan, name);
  if (binary) {
    // tinygltf gives every buffer without a uri its own copy of the BIN chunk:
    // only buffer 0 may refer to it (glTF 2.0, GLB-stored buffer).
    for (size_t b = 1; b < scan.buffer_has_uri.size(); ++b)
      if (!scan.buffer_has_uri[b])
        throw InvalidInputError(name + ": buffer " + std::to_string(b) +
                                " has no uri (only buffer 0 may refer to the GLB's BIN chunk)");
  }

  tinygltf::TinyGLTF loader;
  ResolverContext ctx(&resolver, &name, limits.max_bytes);
  loader.SetFsCallbacks({&resolverFileExists, &resolverExpand, &resolverRead, &resolverWrite, &ctx});
  loader.SetImageLoader(&ignoreImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  bool ok;
  if (binary) {
    ok = loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                     static_cast<unsigned int>(container_size), "");
  } else {
    ok = loader.LoadASCIIFromString(&model, &err, &warn, json_begin,
                                    static_cast<unsigned int>(json_size), "");
  }
  if (ctx.error) std::rethrow_exception(ctx.error);
  if (!ok) {
    // Compressed primitives often have accessors without buffer views, which
    // tinygltf rejects first: name the real reason.
    const std::string text(bytes.begin(), bytes.begin() + std::min<size_t>(bytes.size(), 1 << 20));
    if (text.find("KHR_draco_mesh_compression") != std::string::npos)
      throw InvalidInputError(name + ": uses Draco mesh compression (KHR_draco_mesh_compression), "
                              "which this reader cannot decode");
    std::string message = err.empty() ? "cannot parse glTF" : err;
    while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
    for (char& c : message)
      if (c == '\n') c = ';';
    throw InvalidInputError(name + ": " + message);
  }
  for (const std::string& ext : model.extensionsRequired) {
    if (ext == "KHR_draco_mesh_compression")
      throw InvalidInputError(name + ": uses Draco mesh compression (KHR_draco_mesh_compression), "
                              "which this reader cannot decode");
    if (ext == "EXT_meshopt_compression")
      throw InvalidInputError(name + ": uses meshopt compression (EXT_meshopt_compression), "
                              "which this reader cannot decode");
  }

  // Instanced geometry is not backed by the file's bytes: the totals stop at
  // what the pipeline could remesh (its memory estimate), and a soup keeps at
  // most 3 vertices per such triangle.
  const size_t triangle_cap = trianglesWithinMemory(limits);
  const size_t max_vertices = std::min(limits.maxVertices(), 3 * std::max<size_t>(triangle_cap, 1));
  AccessorReader reader(model, name, max_vertices);
  TriangleMesh mesh;
  LoadInfo local;
  // Per soup vertex its NORMAL (zero where its primitive has none): normals
  // split along an edge mark it sharp (markedEdges).
  std::vector<Vec3> normals;
  bool any_normal = false;
  // Every node and primitive visited counts: shared nodes multiply instances.
  size_t instances = 0;
  auto countInstance = [&] {
    if (++instances > limits.max_scene_instances)
      throw ResourceLimitError(name + ": the scene expands to more than " +
                               std::to_string(limits.max_scene_instances) +
                               " node and primitive instances (nodes or meshes shared many times)");
  };
  auto trianglesOf = [](int mode, size_t corners) -> size_t {
    if (mode == TINYGLTF_MODE_TRIANGLES) return corners / 3;
    return corners >= 3 ? corners - 2 : 0;  // strip, fan
  };
  auto appendMesh = [&](int mesh_index, const Matrix4& transform) {
    if (mesh_index < 0 || mesh_index >= static_cast<int>(model.meshes.size()))
      reader.fail("node refers to mesh " + std::to_string(mesh_index) + ", which does not exist");
    for (const tinygltf::Primitive& prim : model.meshes[mesh_index].primitives) {
      countInstance();
      const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
          mode != TINYGLTF_MODE_TRIANGLE_FAN) {
        ++local.skipped_primitives;
        continue;
      }
      auto it = prim.attributes.find("POSITION");
      if (it == prim.attributes.end()) reader.fail("triangle primitive without POSITION");
      // Totals first: a mesh instanced many times must not be decoded many times
      // beyond the limits.
      const size_t nv = reader.validate(it->second, 3, "POSITION");
      size_t corners = nv;
      if (prim.indices >= 0) {
        if (prim.indices < static_cast<int>(model.accessors.size()) &&
            !isUnsignedIndexType(model.accessors[prim.indices].componentType))
          reader.fail("index accessor must hold unsigned bytes, shorts or ints");
        corners = reader.validate(prim.indices, 1, "index");
      }
      if (trianglesOf(mode, corners) > limits.max_triangles - mesh.triangles.size())
        throw ResourceLimitError(name + ": more than " + std::to_string(limits.max_triangles) +
                                 " triangles (the limit)");
      const size_t triangles = mesh.triangles.size() + trianglesOf(mode, corners);
      if (triangles > triangle_cap) checkMemoryLimit(triangles, 0, limits, name);
      if (nv > max_vertices - mesh.positions.size())
        throw ResourceLimitError(name + ": more than " + std::to_string(max_vertices) +
                                 " vertices (the limit)");
      const std::vector<double> pos = reader.read(it->second, 3, "POSITION");
      std::vector<uint32_t> idx;
      if (prim.indices >= 0) {
        const std::vector<double> raw = reader.read(prim.indices, 1, "index");
        idx.reserve(raw.size());
        for (double v : raw) {
          if (!(v >= 0 && v < static_cast<double>(nv)))
            reader.fail("index " + std::to_string(static_cast<unsigned long long>(v)) +
                        " out of range (" + std::to_string(nv) + " vertices)");
          idx.push_back(static_cast<uint32_t>(v));
        }
      } else {
        idx.resize(nv);
        for (size_t i = 0; i < nv; ++i) idx[i] = static_cast<uint32_t>(i);
      }
      const int base = mesh.numVertices();
      const Eigen::Matrix3d linear = transform.topLeftCorner<3, 3>();
      const Eigen::Vector3d offset = transform.topRightCorner<3, 1>();
      for (size_t i = 0; i < nv; ++i) {
        const Eigen::Vector3d p =
            linear * Eigen::Vector3d(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]) + offset;
        if (!p.allFinite()) reader.fail("vertex coordinate is not finite");
        mesh.positions.push_back(p);
      }
      // Normals only mark sharp edges: an unusable NORMAL accessor is no normal.
      normals.resize(mesh.positions.size(), Vec3::Zero());
      auto normal = prim.attributes.find("NORMAL");
      if (normal != prim.attributes.end()) {
        std::vector<double> n;
        try {
          if (reader.validate(normal->second, 3, "NORMAL") == nv)
            n = reader.read(normal->second, 3, "NORMAL");
        } catch (const InvalidInputError&) {
          n.clear();
        }
        const Eigen::Matrix3d to_world = linear.inverse().transpose();
        for (size_t i = 0; 3 * i + 2 < n.size(); ++i) {
          const Vec3 v = to_world * Eigen::Vector3d(n[3 * i], n[3 * i + 1], n[3 * i + 2]);
          if (v.allFinite()) normals[base + i] = v;
          any_normal = true;
        }
      }
      const bool mirrored = linear.determinant() < 0;  // keep outward orientation
      auto addTriangle = [&](uint32_t a, uint32_t b, uint32_t c) {
        if (mirrored) std::swap(b, c);
        mesh.triangles.push_back({base + int(a), base + int(b), base + int(c)});
      };
      if (mode == TINYGLTF_MODE_TRIANGLES) {
        for (size_t i = 0; i + 2 < idx.size(); i += 3) addTriangle(idx[i], idx[i + 1], idx[i + 2]);
      } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        for (size_t i = 0; i + 2 < idx.size(); ++i) {
          if (i % 2 == 0) addTriangle(idx[i], idx[i + 1], idx[i + 2]);
          else addTriangle(idx[i + 1], idx[i], idx[i + 2]);
        }
      } else {
        for (size_t i = 1; i + 1 < idx.size(); ++i) addTriangle(idx[0], idx[i], idx[i + 1]);
      }
      ++local.primitives;
    }
  };

  // Walk the scene graph (default scene, else every scene), applying transforms.
  const int node_count = static_cast<int>(model.nodes.size());
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const int scene = model.defaultScene >= 0 && model.defaultScene < int(model.scenes.size())
                          ? model.defaultScene
                          : 0;
    roots = model.scenes[scene].nodes;
  }
  if (roots.empty() && model.scenes.empty()) {
    if (model.nodes.empty()) {
      for (int m = 0; m < static_cast<int>(model.meshes.size()); ++m) {
        countInstance();
        appendMesh(m, Matrix4::Identity());
      }
    } else {
      // No scene: use every node that is nobody's child.
      std::vector<char> is_child(model.nodes.size(), 0);
      for (const auto& n : model.nodes)
        for (int c : n.children)
          if (c >= 0 && c < node_count) is_child[c] = 1;
      for (int i = 0; i < node_count; ++i)
        if (!is_child[i]) roots.push_back(i);
    }
  }
  // Depth-first with an explicit stack: the file chooses the depth (a chain of
  // 100 000 nodes overflowed the call stack, natively and in wasm).
  struct Frame {
    int node;
    size_t next_child;
    Matrix4 world;
  };
  std::vector<Frame> path;  // the nodes from the root to the current one
  std::vector<char> on_path(model.nodes.size(), 0);
  auto enter = [&](int node_index, const Matrix4& parent_world, int parent) {
    if (node_index < 0 || node_index >= node_count)
      reader.fail((parent < 0 ? std::string("scene") : "node " + std::to_string(parent)) +
                  " refers to node " + std::to_string(node_index) + ", which does not exist");
    if (on_path[node_index])
      reader.fail("node hierarchy contains a cycle (node " + std::to_string(node_index) +
                  " is its own ancestor)");
    countInstance();
    on_path[node_index] = 1;
    const tinygltf::Node& node = model.nodes[node_index];
    const Matrix4 world = parent_world * nodeMatrix(node);
    if (node.mesh >= 0) appendMesh(node.mesh, world);
    path.push_back({node_index, 0, world});
  };
  for (int r : roots) {
    enter(r, Matrix4::Identity(), -1);
    while (!path.empty()) {
      Frame& top = path.back();
      const std::vector<int>& children = model.nodes[top.node].children;
      if (top.next_child < children.size()) {
        const int child = children[top.next_child++];
        const Matrix4 world = top.world;  // `top` moves when the path grows
        enter(child, world, top.node);
      } else {
        on_path[top.node] = 0;
        path.pop_back();
      }
    }
  }

  if (mesh.triangles.empty()) {
    throw InvalidInputError(name + (local.skipped_primitives
                                        ? ": no triangles (only points or lines primitives)"
                                        : ": no triangles"));
  }
  if (info) {
    if (any_normal) {
      // Vertices at one position share a key (primitives duplicate them where
      // the normals split).
      std::vector<int> key(mesh.positions.size());
      std::unordered_map<std::string, int> at;
      for (size_t v = 0; v < key.size(); ++v) {
        const std::string bits(reinterpret_cast<const char*>(mesh.positions[v].data()),
                               sizeof(double) * 3);
        key[v] = at.emplace(bits, static_cast<int>(at.size())).first->second;
      }
      std::vector<std::array<int, 3>> corner_normal(mesh.triangles.begin(), mesh.triangles.end());
      local.marked_edges = markedEdges(mesh, key, normals, corner_normal, {});
    }
    *info = std::move(local);
  }
  return mesh;
}

std::vector<uint8_t> writeGltf(const PolygonMesh& mesh, bool binary) {
  const TriangleMesh tris = triangulate(mesh);
  // Unique polygon edges for the LINES primitive.
  std::vector<uint32_t> line_indices;
  {
    std::vector<std::pair<uint64_t, int>> keys;
    for (int f = 0; f < mesh.numFaces(); ++f) {
      const int n = mesh.faceSize(f);
      for (int i = 0; i < n; ++i) {
        const uint64_t a = static_cast<uint32_t>(mesh.face(f)[i]);
        const uint64_t b = static_cast<uint32_t>(mesh.face(f)[(i + 1) % n]);
        keys.push_back({std::min(a, b) << 32 | std::max(a, b), 0});
      }
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    for (const auto& k : keys) {
      line_indices.push_back(static_cast<uint32_t>(k.first >> 32));
      line_indices.push_back(static_cast<uint32_t>(k.first & 0xffffffffu));
    }
  }
  std::vector<uint8_t> bin;
  auto append = [&bin](const void* data, size_t size) {
    const auto* p = static_cast<const uint8_t*>(data);
    bin.insert(bin.end(), p, p + size);
    while (bin.size() % 4) bin.push_back(0);
  };
  std::vector<float> positions;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(0), hi = Eigen::Vector3f::Constant(0);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3f p = mesh.positions[i].cast<float>();
    if (i == 0) lo = hi = p;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    positions.insert(positions.end(), {p.x(), p.y(), p.z()});
  }
  std::vector<uint32_t> tri_indices;
  for (const auto& t : tris.triangles) tri_indices.insert(tri_indices.end(), {uint32_t(t[0]), uint32_t(t[1]), uint32_t(t[2])});
  const size_t pos_offset = 0;
  append(positions.data(), positions.size() * 4);
  const size_t tri_offset = bin.size();
  append(tri_indices.data(), tri_indices.size() * 4);
  const size_t line_offset = bin.size();
  append(line_indices.data(), line_indices.size() * 4);

  using nlohmann::json;
  json doc;
  doc["asset"] = {{"version", "2.0"}, {"generator", "AnisoQuad"}};
  doc["scene"] = 0;
  // Valid glTF 2.0 for any mesh (checked with the Khronos validator): no
  // empty views, accessors or primitive lists; a mesh without faces is an
  // empty scene.
  if (tri_indices.empty() && line_indices.empty()) {
    doc["scenes"] = json::array({json::object()});
    bin.clear();
  } else {
    doc["scenes"] = json::array({{{"nodes", {0}}}});
    doc["nodes"] = json::array({{{"mesh", 0}, {"name", "anisoquad"}}});
    doc["bufferViews"] = json::array();
    doc["accessors"] = json::array();
    doc["bufferViews"].push_back({{"buffer", 0},
                                  {"byteOffset", pos_offset},
                                  {"byteLength", positions.size() * 4},
                                  {"target", 34962}});
    doc["accessors"].push_back({{"bufferView", 0},
                                {"componentType", 5126},
                                {"count", mesh.positions.size()},
                                {"type", "VEC3"},
                                {"min", {lo.x(), lo.y(), lo.z()}},
                                {"max", {hi.x(), hi.y(), hi.z()}}});
    json primitives = json::array();
    auto addIndexed = [&](size_t offset, size_t count, int mode) {
      const int view = static_cast<int>(doc["bufferViews"].size());
      doc["bufferViews"].push_back(
          {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", count * 4}, {"target", 34963}});
      doc["accessors"].push_back(
          {{"bufferView", view}, {"componentType", 5125}, {"count", count}, {"type", "SCALAR"}});
      primitives.push_back({{"attributes", {{"POSITION", 0}}}, {"indices", view}, {"mode", mode}});
    };
    if (!tri_indices.empty()) addIndexed(tri_offset, tri_indices.size(), 4);     // TRIANGLES
    if (!line_indices.empty()) addIndexed(line_offset, line_indices.size(), 1);  // LINES
    doc["meshes"] = json::array({{{"primitives", primitives}, {"name", "quad-dominant"}}});
  }
  json buffer = {{"byteLength", bin.size()}};
  if (!binary) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string b64;
    b64.reserve((bin.size() + 2) / 3 * 4);
    for (size_t i = 0; i < bin.size(); i += 3) {
      const uint32_t n = (uint32_t(bin[i]) << 16) | (i + 1 < bin.size() ? uint32_t(bin[i + 1]) << 8 : 0) |
                         (i + 2 < bin.size() ? uint32_t(bin[i + 2]) : 0);
      b64 += table[(n >> 18) & 63];
      b64 += table[(n >> 12) & 63];
      b64 += i + 1 < bin.size() ? table[(n >> 6) & 63] : '=';
      b64 += i + 2 < bin.size() ? table[n & 63] : '=';
    }
    buffer["uri"] = "data:application/octet-stream;base64," + b64;
  }
  if (!bin.empty()) doc["buffers"] = json::array({buffer});
  std::string text = doc.dump();
  if (!binary) return std::vector<uint8_t>(text.begin(), text.end());
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> out;
  auto put32 = [&out](uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  const uint32_t bin_chunk = bin.empty() ? 0 : 8 + static_cast<uint32_t>(bin.size());
  const uint32_t total = 12 + 8 + static_cast<uint32_t>(text.size()) + bin_chunk;
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  put32(2);
  put32(total);
  put32(static_cast<uint32_t>(text.size()));
  put32(0x4E4F534A);  // JSON
  out.insert(out.end(), text.begin(), text.end());
  if (!bin.empty()) {  // an empty BIN chunk is omitted (glTF 2.0, GLB)
    put32(static_cast<uint32_t>(bin.size()));
    put32(0x004E4942);  // BIN
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

}  // namespace aq
