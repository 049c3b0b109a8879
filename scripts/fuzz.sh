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
CXX=clang++-14 CC=clang-14 cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAQ_FUZZ=ON \
  -DAQ_BUILD_TESTS=OFF -DAQ_BUILD_BENCH=OFF >/dev/null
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
