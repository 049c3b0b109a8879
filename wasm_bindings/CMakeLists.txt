# aniso_quad.js + aniso_quad.wasm: the embind module used by the web worker
# and the node tests (DESIGN.md §2 "WASM API"). No geometry lives here.
add_executable(aniso_quad bindings.cpp)
target_link_libraries(aniso_quad PRIVATE aq_core)
# The core throws aq::Error on bad input: exceptions must be catchable in every
# translation unit, the core's included.
target_compile_options(aq_core PUBLIC -fexceptions)
target_compile_options(aniso_quad PRIVATE -Wall -Wextra)
set(AQ_WASM_OUTPUT_DIR "${CMAKE_SOURCE_DIR}/web/wasm" CACHE PATH "Where aniso_quad.js/.wasm are written")
set_target_properties(aniso_quad PROPERTIES
  SUFFIX ".js"
  RUNTIME_OUTPUT_DIRECTORY "${AQ_WASM_OUTPUT_DIR}")
target_link_options(aniso_quad PRIVATE
  --bind
  -O3
  -fexceptions
  -sMODULARIZE=1
  -sEXPORT_ES6=1
  -sEXPORT_NAME=createAnisoQuad
  -sALLOW_MEMORY_GROWTH=1
  -sMAXIMUM_MEMORY=4GB
  # malloc returns null at the heap's limit (growth implies it; explicit here):
  # operator new then throws std::bad_alloc, which the bindings catch and
  # report, and the module stays usable (tests/node/bad_alloc.test.mjs).
  -sABORTING_MALLOC=0
  -sENVIRONMENT=web,worker,node
  -sFILESYSTEM=0
  -sASSERTIONS=0)
