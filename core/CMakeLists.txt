# The BSDFs' energy tables, integrated at build time (a few seconds; no process pays it at start).
add_executable(make_energy_tables materials/tools/make_energy_tables.cpp materials/microfacet.cpp)
target_include_directories(make_energy_tables PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(make_energy_tables PRIVATE TBB::tbb)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/energy_tables_data.inc
  COMMAND make_energy_tables ${CMAKE_CURRENT_BINARY_DIR}/energy_tables_data.inc
  DEPENDS make_energy_tables
  COMMENT "Integrating the GGX and rough-dielectric albedo tables")

# umbra_core: the renderer library. No networking, no database.
add_library(umbra_core STATIC
  math/motion.cpp
  math/transform.cpp
  sampling/sampler.cpp
  sampling/distribution.cpp
  sampling/spherical_triangle.cpp
  geometry/mesh.cpp
  geometry/curves.cpp
  geometry/ply_reader.cpp
  geometry/accel.cpp
  materials/bsdf.cpp
  materials/microfacet.cpp
  materials/energy_tables.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/energy_tables_data.inc
  materials/lobes.cpp
  materials/principled.cpp
  lights/light.cpp
  lights/light_sampler.cpp
  camera/camera.cpp
  media/homogeneous_medium.cpp
  media/vdb_medium.cpp
  media/empty_space.cpp
  media/tracking.cpp
  media/blackbody.cpp
  scene/json_node.cpp
  scene/scene.cpp
  scene/scene_loader.cpp
  scene/sequence.cpp
  scene/scene_assets.cpp
  scene/instance_file.cpp
  scene/surface_coverage.cpp
  film/filter.cpp
  film/frame_buffer.cpp
  film/resolved_frame.cpp
  film/tile_codec.cpp
  film/layer_layout.cpp
  integrator/next_event.cpp
  integrator/path_tracer.cpp
  scene/shading_point.cpp
  textures/texture_cache.cpp
  textures/material_textures.cpp
  render/render_tile.cpp
  render/render_frame.cpp
  render/bootstrap.cpp
  util/log.cpp
  util/bounded_text.cpp
  io/image_length_check.cpp
  io/exr_io.cpp
  io/exr_writer.cpp
  io/png_io.cpp
  render/frame_output.cpp
  io/mapped_file.cpp
  io/number_lines.cpp
  io/exr_diff.cpp
  job/job_spec.cpp
  job/frame_assembly.cpp
  job/local_job.cpp
)
target_include_directories(umbra_core PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(umbra_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_features(make_energy_tables PRIVATE cxx_std_20)
target_compile_features(umbra_core PUBLIC cxx_std_20)
target_link_libraries(umbra_core
  PUBLIC nlohmann_json::nlohmann_json TBB::tbb
  PRIVATE embree OpenVDB::openvdb OpenEXR::OpenEXR ${OPENEXR_CORE_LIBRARY} PNG::PNG tinyobjloader::tinyobjloader
          PkgConfig::OIIO)
