// The single translation unit that compiles tinygltf's implementation (image
// decoding and writing are off, see CMakeLists.txt: only geometry is needed).
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
