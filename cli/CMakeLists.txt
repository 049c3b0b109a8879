add_executable(anisoquad anisoquad.cpp)
target_link_libraries(anisoquad PRIVATE aq_core)
target_compile_options(anisoquad PRIVATE -Wall -Wextra)
