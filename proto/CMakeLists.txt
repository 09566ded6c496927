# umbra_proto: the generated wire contract (proto/umbra/v1) plus the small helpers every farm
# program shares (hashing, channels, chunked streams). Kept apart from umbra_core, which knows
# nothing of networks.
set(PROTO_FILES common jobs workers assets validation)
set(PROTO_SRCS)
foreach(name ${PROTO_FILES})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/umbra/v1/${name}.proto)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/umbra/v1/${name})
  add_custom_command(
    OUTPUT ${out}.pb.cc ${out}.pb.h ${out}.grpc.pb.cc ${out}.grpc.pb.h
    COMMAND ${PROTOC_EXECUTABLE} -I ${CMAKE_CURRENT_SOURCE_DIR}
            --cpp_out=${CMAKE_CURRENT_BINARY_DIR} --grpc_out=${CMAKE_CURRENT_BINARY_DIR}
            --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${src}
    DEPENDS ${src}
    COMMENT "Generating C++ from umbra/v1/${name}.proto")
  list(APPEND PROTO_SRCS ${out}.pb.cc ${out}.grpc.pb.cc)
endforeach()

add_library(umbra_proto STATIC ${PROTO_SRCS} wire/sha256.cpp wire/channel.cpp wire/security.cpp wire/spec_convert.cpp
  wire/verified_file.cpp)
# Generated code is not ours to fix; its warnings would drown ours.
set_source_files_properties(${PROTO_SRCS} PROPERTIES COMPILE_OPTIONS "-w")
target_include_directories(umbra_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
target_link_libraries(umbra_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf umbra_core
  PRIVATE OpenSSL::Crypto)
