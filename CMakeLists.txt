cmake_minimum_required(VERSION 3.22)
project(umbra VERSION 0.2.0 LANGUAGES CXX)
add_compile_definitions(UMBRA_VERSION="${PROJECT_VERSION}")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(UMBRA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# A separate build (clang) of only the core and the libFuzzer targets: `make fuzz`.
option(UMBRA_FUZZ "Build only the libFuzzer targets (needs clang)" OFF)
add_compile_options(-Wall -Wextra)
if(UMBRA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UMBRA_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage for libFuzzer in every library; ASan and UBSan make memory errors and undefined
  # behaviour findings instead of silent corruption.
  # Not the alignment check: oneTBB's concurrent_hash_map (instantiated in OpenVDB's tree code,
  # in our objects) downcasts tagged pointers, which it reports on every grid access.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-sanitize=alignment -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(UMBRA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# libopenvdb-dev ships only FindOpenVDB.cmake, in the multiarch cmake folder.
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")

find_package(embree 3 REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(OpenEXR 3 REQUIRED)
# OpenEXR's Core (C) library writes frames chunk by chunk (core/io/exr_writer.cpp). OpenVDB's
# FindOpenEXR module, which the line above picks up, defines no target for it.
find_library(OPENEXR_CORE_LIBRARY NAMES OpenEXRCore-3_1 OpenEXRCore REQUIRED)
find_package(TBB REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tinyobjloader REQUIRED)

find_package(Threads REQUIRED)
# The farm: gRPC's CMake config (needs protobuf-compiler-grpc), CMake's own FindProtobuf (Debian's
# protobuf has no config file), SQLite for the coordinator's store, OpenSSL for SHA-256.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
find_program(PROTOC_EXECUTABLE protoc REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib) # coordinator's --http endpoint
# Textures. Through pkg-config: Debian 12's CMake config of OpenImageIO names /usr/include/opencv4,
# which exists only with OpenCV installed, and Umbra needs none of OIIO's OpenCV parts.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

enable_testing()

if(UMBRA_FUZZ)
  add_subdirectory(core)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(core)
add_subdirectory(scenes)
add_subdirectory(proto)
add_subdirectory(coordinator)
add_subdirectory(worker)
add_subdirectory(cli)
add_subdirectory(blender)
add_subdirectory(tests)
add_subdirectory(bench)
add_subdirectory(examples)
