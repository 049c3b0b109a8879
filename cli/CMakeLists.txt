add_executable(anisoquad anisoquad.cpp)
target_link_libraries(anisoquad PRIVATE aq_core)
target_compile_options(anisoquad PRIVATE -Wall -Wextra)

add_executable(aq_make_models make_models.cpp)
target_link_libraries(aq_make_models PRIVATE aq_core)
