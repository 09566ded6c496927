add_executable(umbra_bench bench_render.cpp)
target_link_libraries(umbra_bench PRIVATE umbra_core embree OpenVDB::openvdb TBB::tbb)
target_compile_definitions(umbra_bench PRIVATE UMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
