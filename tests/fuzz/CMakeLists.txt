# libFuzzer targets (UMBRA_FUZZ=ON, clang): the two parsers that take bytes from outside.
foreach(target fuzz_scene_parser fuzz_tile_decoder)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE umbra_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
# Writes the tile decoder's seed corpus (committed under corpus/tile; rerun when the format
# changes: make_tile_seeds tests/fuzz/corpus/tile).
add_executable(make_tile_seeds make_tile_seeds.cpp)
target_link_libraries(make_tile_seeds PRIVATE umbra_core)
