add_library(umbra_worker STATIC asset_cache.cpp upload_queue.cpp worker.cpp)
target_link_libraries(umbra_worker PUBLIC umbra_proto umbra_core PRIVATE Threads::Threads)
add_executable(umbra-worker main.cpp)
target_link_libraries(umbra-worker PRIVATE umbra_worker CLI11::CLI11)
