# umbra-coordinator: the library (tested in-process) and the program.
add_library(umbra_coordinator STATIC
  rpc_metrics.cpp sqlite_db.cpp job_store.cpp job_paths.cpp frame_merger.cpp coordinator.cpp
  job_service.cpp worker_service.cpp asset_service.cpp)
target_link_libraries(umbra_coordinator PUBLIC umbra_proto umbra_core SQLite::SQLite3
  PRIVATE PkgConfig::HTTPLIB Threads::Threads)
add_executable(umbra-coordinator main.cpp)
target_link_libraries(umbra-coordinator PRIVATE umbra_coordinator CLI11::CLI11)
