add_executable(umbra_bench bench_render.cpp)
target_link_libraries(umbra_bench PRIVATE umbra_core embree)
