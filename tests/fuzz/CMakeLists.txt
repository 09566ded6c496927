# libFuzzer targets (UMBRA_FUZZ=ON, clang): every parser of bytes from outside — the scene
# parser, the tile decoder, and the asset readers (PLY, OBJ, OpenVDB, environment EXR, textures,
# instance lists and curves).
foreach(target fuzz_scene_parser fuzz_tile_decoder fuzz_ply_reader fuzz_obj_loader
               fuzz_vdb_loader fuzz_exr_environment fuzz_texture fuzz_instances_curves)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE umbra_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_vdb_loader PRIVATE OpenVDB::openvdb)
# Writes the VDB and EXR seed corpora (committed; rerun when the writers change).
add_executable(make_asset_seeds make_asset_seeds.cpp)
target_link_libraries(make_asset_seeds PRIVATE umbra_core OpenVDB::openvdb)
# Writes the tile decoder's seed corpus (committed under corpus/tile; rerun when the format
# changes: make_tile_seeds tests/fuzz/corpus/tile).
add_executable(make_tile_seeds make_tile_seeds.cpp)
target_link_libraries(make_tile_seeds PRIVATE umbra_core)
