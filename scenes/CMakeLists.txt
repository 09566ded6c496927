# Programs that generate scene assets, and the rules that run them. Generated assets are written
# beside the scene files (git-ignored) because scene paths resolve relative to the scene file.
add_executable(make_smoke tools/make_smoke.cpp)
target_link_libraries(make_smoke PRIVATE OpenVDB::openvdb)

set(CORNELL_SMOKE_VDB ${CMAKE_CURRENT_SOURCE_DIR}/cornell-smoke/smoke.vdb)
add_custom_command(
  OUTPUT ${CORNELL_SMOKE_VDB}
  COMMAND make_smoke --out ${CORNELL_SMOKE_VDB} --kind plume --res 96 --seed 7
  DEPENDS make_smoke
  COMMENT "Generating the Cornell smoke plume (OpenVDB)")
add_custom_target(scene_assets ALL DEPENDS ${CORNELL_SMOKE_VDB})
