#!/usr/bin/env bash
# Bounded libFuzzer run of every fuzz target (default 60 s each), seeded with
# the shipped models and Debian's assimp-testmodels corpus. A crash leaves its
# input in build-fuzz/crashes/ and fails the run.
#   scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
if ! command -v clang++-14 >/dev/null; then
  echo "fuzz: clang++-14 missing (apt-get install clang-14 libclang-rt-14-dev)" >&2
  exit 1
fi
# AQ_FUZZ_BUILD_TESTS=ON keeps the tests in this build (./test runs them here too).
CXX=clang++-14 CC=clang-14 cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAQ_FUZZ=ON \
  -DAQ_BUILD_TESTS="${AQ_FUZZ_BUILD_TESTS:-OFF}" -DAQ_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_obj fuzz_gltf fuzz_stl fuzz_ply fuzz_pipeline >/dev/null

work=build-fuzz/run
rm -rf "$work"
mkdir -p "$work/obj" "$work/gltf" "$work/stl" "$work/ply" "$work/pipeline" build-fuzz/crashes
small() { find "$@" -type f -size -64k 2>/dev/null; }
for f in $(small models -name '*.obj'; small /usr/share/assimp/models/OBJ -name '*.obj'); do
  cp "$f" "$work/obj/$(echo "$f" | md5sum | cut -c1-12)"
done
for f in $(small /usr/share/assimp/models/glTF2 -name '*.gltf'); do
  { printf '\0'; cat "$f"; } >"$work/gltf/$(echo "$f" | md5sum | cut -c1-12)"
done
for f in $(small /usr/share/assimp/models/glTF2 -name '*.glb'); do
  { printf '\1'; cat "$f"; } >"$work/gltf/$(echo "$f" | md5sum | cut -c1-12)"
done
# Hostile seeds (issue 17), generated here (the deep ones are megabytes): node
# chains of 10, 10 000 and 100 000 levels as .gltf and .glb, a wide and deep
# forest, nodes shared 2^30 times, JSON nested 100 000 deep, refused versions;
# an OBJ face of 10 000 corners. Each holds a tetrahedron.
tetra_b64=AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAACAAEAAAABAAMAAAADAAIAAQACAAMA
tetra_objects='"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":24}],"accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,1]},{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}]'
# gltf_doc VERSION EXTRA NODES-JSON: a .gltf document (buffer as a data URI).
gltf_doc() {
  printf '{"asset":{"version":"%s"%s},"scene":0,"scenes":[{"nodes":[0]}],"nodes":%s,%s,"buffers":[{"byteLength":72,"uri":"data:application/octet-stream;base64,%s"}]}' \
    "$1" "$2" "$3" "$tetra_objects" "$tetra_b64"
}
# chain N: N nodes, each the parent of the next, the last holding the mesh.
chain() { awk -v n="$1" 'BEGIN { printf "["; for (i = 1; i < n; ++i) printf "{\"children\":[%d]},", i; printf "{\"mesh\":0}]" }'; }
# forest W D: node 0 has W chains of D nodes as children, each ending in the mesh.
forest() {
  awk -v w="$1" -v d="$2" 'BEGIN { printf "[{\"children\":["; for (r = 0; r < w; ++r) printf "%s%d", r ? "," : "", 1 + r * d;
    printf "]}"; for (r = 0; r < w; ++r) for (i = 0; i < d; ++i) { k = 1 + r * d + i;
      if (i + 1 < d) printf ",{\"children\":[%d]}", k + 1; else printf ",{\"mesh\":0,\"translation\":[%d,0,0]}", r }
    printf "]" }'
}
# shared N: node i has node i + 1 as its child twice.
shared() { awk -v n="$1" 'BEGIN { printf "["; for (i = 0; i < n; ++i) printf "{\"children\":[%d,%d]},", i + 1, i + 1; printf "{\"mesh\":0}]" }'; }
# le32 N: N as 4 little-endian bytes, written as printf escapes.
le32() { printf '\\x%02x\\x%02x\\x%02x\\x%02x' $(($1 & 255)) $(($1 >> 8 & 255)) $(($1 >> 16 & 255)) $(($1 >> 24 & 255)); }
# glb_of JSON-FILE: a GLB of that document with its buffer 0 in the BIN chunk.
glb_of() {
  local json pad
  json=$(sed 's/"uri":"data:[^"]*"//; s/,}/}/' "$1")
  pad=$(( (4 - ${#json} % 4) % 4 ))
  json="$json$(printf '%*s' "$pad" '')"
  printf 'glTF'; printf "$(le32 2)$(le32 $((12 + 8 + ${#json} + 8 + 72)))$(le32 ${#json})JSON"
  printf '%s' "$json"; printf "$(le32 72)BIN\\x00"
  printf '%s' "$tetra_b64" | base64 -d
}
for n in 10 10000 100000; do
  gltf_doc 2.0 "" "$(chain $n)" >"$work/chain$n.json"
  { printf '\0'; cat "$work/chain$n.json"; } >"$work/gltf/chain-$n"
  { printf '\1'; glb_of "$work/chain$n.json"; } >"$work/gltf/chain-$n-glb"
done
{ printf '\0'; gltf_doc 2.0 "" "$(forest 100 1000)"; } >"$work/gltf/forest-100x1000"
{ printf '\0'; gltf_doc 2.0 "" "$(shared 30)"; } >"$work/gltf/shared-2e30"
{ printf '\0'; gltf_doc 2.0 ",\"extras\":$(printf '%*s' 100000 '' | tr ' ' '[')$(printf '%*s' 100000 '' | tr ' ' ']')" "$(chain 1)"; } >"$work/gltf/nested-100000"
{ printf '\0'; gltf_doc 7.0 "" "$(chain 1)"; } >"$work/gltf/version-7"
{ printf '\0'; gltf_doc 2.0 ',"minVersion":"2.1"' "$(chain 1)"; } >"$work/gltf/min-version-2.1"
{ printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf'; for i in $(seq 5000); do printf ' 1 2'; done; printf ' 3\n'; } >"$work/obj/face-10000-corners"
for f in $(small fuzz/seeds/stl /usr/share/assimp/models/STL); do
  cp "$f" "$work/stl/$(echo "$f" | md5sum | cut -c1-12)"
done
for f in $(small fuzz/seeds/ply /usr/share/assimp/models/PLY /usr/share/assimp/models/invalid -iname '*.ply'); do
  cp "$f" "$work/ply/$(echo "$f" | md5sum | cut -c1-12)"
done
# Pipeline seeds (layout in fuzz/fuzz_mesh_bytes.h): flags, vertex count - 3
# (+ spacing bits), lattice coordinates (16 = 1.0), triangles. A tetrahedron,
# a square, an octahedron.
printf '\x10\x41\x00\x00\x00\x10\x00\x00\x00\x10\x00\x00\x00\x10\x00\x02\x01\x00\x01\x03\x00\x03\x02\x01\x02\x03' >"$work/pipeline/tetra"
printf '\x21\x81\x00\x00\x00\x10\x00\x00\x10\x10\x00\x00\x10\x00\x00\x01\x02\x00\x02\x03' >"$work/pipeline/square"
printf '\x30\x83\x10\x00\x00\xf0\x00\x00\x00\x10\x00\x00\xf0\x00\x00\x00\x10\x00\x00\xf0\x00\x02\x04\x02\x01\x04\x01\x03\x04\x03\x00\x04\x02\x00\x05\x01\x02\x05\x03\x01\x05\x00\x03\x05' >"$work/pipeline/octa"
status=0
for target in obj gltf stl ply pipeline; do
  max_len=65536 timeout=10
  # The 100 000-level seed is 2.2 MB; the reader takes about a second for it under ASan.
  [ "$target" = gltf ] && max_len=4194304 timeout=30
  # Whole-pipeline runs take up to seconds each under the sanitizers.
  [ "$target" = pipeline ] && max_len=1024 timeout=120  # a whole remesh under ASan: seconds, not a hang
  echo "== fuzz_$target for ${seconds}s ($(ls "$work/$target" | wc -l) seeds)" >&2
  if ! ASAN_OPTIONS=detect_leaks=1 build-fuzz/fuzz/fuzz_$target "$work/$target" -max_total_time="$seconds" \
      -max_len=$max_len -rss_limit_mb=2048 -timeout=$timeout -artifact_prefix=build-fuzz/crashes/ \
      -print_final_stats=1 2>"$work/$target.log"; then
    tail -40 "$work/$target.log" >&2
    status=1
  fi
  grep -E "stat::number_of_executed_units|Done" "$work/$target.log" | tail -2 >&2 || true
done
exit $status
