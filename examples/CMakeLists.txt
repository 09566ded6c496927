# Python stubs of the wire contract for examples/python (Debian: protoc, grpc_python_plugin from
# protobuf-compiler-grpc, python3-grpcio at run time), and the example's test.
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
set(PY_OUT ${CMAKE_CURRENT_BINARY_DIR}/python)
set(PY_STUBS)
foreach(name common jobs workers assets)
  list(APPEND PY_STUBS ${PY_OUT}/umbra/v1/${name}_pb2.py ${PY_OUT}/umbra/v1/${name}_pb2_grpc.py)
endforeach()
add_custom_command(
  OUTPUT ${PY_STUBS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PY_OUT}
  COMMAND ${PROTOC_EXECUTABLE} -I ${PROJECT_SOURCE_DIR}/proto --python_out=${PY_OUT}
          --grpc_out=${PY_OUT} --plugin=protoc-gen-grpc=${GRPC_PYTHON_PLUGIN}
          umbra/v1/common.proto umbra/v1/jobs.proto umbra/v1/workers.proto umbra/v1/assets.proto
  DEPENDS ${PROJECT_SOURCE_DIR}/proto/umbra/v1/common.proto
          ${PROJECT_SOURCE_DIR}/proto/umbra/v1/jobs.proto
          ${PROJECT_SOURCE_DIR}/proto/umbra/v1/workers.proto
          ${PROJECT_SOURCE_DIR}/proto/umbra/v1/assets.proto
  COMMENT "Generating Python stubs of umbra.v1")
add_custom_target(python_stubs ALL DEPENDS ${PY_STUBS})

add_test(NAME PythonClientExample
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/test_example.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(PythonClientExample PROPERTIES TIMEOUT 300)
