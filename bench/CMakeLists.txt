add_executable(umbra_bench bench_render.cpp)
target_link_libraries(umbra_bench PRIVATE umbra_core embree OpenVDB::openvdb TBB::tbb)
target_compile_definitions(umbra_bench PRIVATE UMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(umbra_bench_efficiency bench_efficiency.cpp)
target_link_libraries(umbra_bench_efficiency PRIVATE umbra_core)
target_compile_definitions(umbra_bench_efficiency PRIVATE UMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(umbra_check_identity check_identity.cpp)
target_link_libraries(umbra_check_identity PRIVATE umbra_core)

# Farm load (issue 5): a real coordinator, 16 workers played by threads with a stand-in renderer.
# Also a ctest (FarmLoad): it exits non-zero if a task is lost, completed twice, or the
# coordinator's memory exceeds the bound.
add_executable(farm_load farm_load.cpp)
target_link_libraries(farm_load PRIVATE umbra_proto umbra_core Threads::Threads)
add_dependencies(farm_load umbra-coordinator)
add_test(NAME FarmLoad COMMAND farm_load $<TARGET_FILE:umbra-coordinator> --tasks 2000
         --workers 16 --max-rss-mb 400)
set_tests_properties(FarmLoad PROPERTIES TIMEOUT 600)

add_executable(umbra_bench_noise bench_noise.cpp)
target_link_libraries(umbra_bench_noise PRIVATE umbra_core)
