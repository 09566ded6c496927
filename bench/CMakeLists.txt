add_executable(umbra_bench bench_render.cpp)
target_link_libraries(umbra_bench PRIVATE umbra_core embree OpenVDB::openvdb TBB::tbb)
target_compile_definitions(umbra_bench PRIVATE UMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(umbra_bench_efficiency bench_efficiency.cpp)
target_link_libraries(umbra_bench_efficiency PRIVATE umbra_core)
target_compile_definitions(umbra_bench_efficiency PRIVATE UMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(umbra_check_identity check_identity.cpp)
target_link_libraries(umbra_check_identity PRIVATE umbra_core)
