# The add-on as an installable zip (Edit > Preferences > Add-ons > Install…): build/umbra_blender.zip.
# Built with everything, so the Blender tests install exactly what an artist installs.
file(GLOB UMBRA_ADDON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/umbra_blender/*.py)
set(UMBRA_ADDON_FILES)
foreach(f ${UMBRA_ADDON_SOURCES})
  get_filename_component(n ${f} NAME)
  list(APPEND UMBRA_ADDON_FILES umbra_blender/${n})
endforeach()
set(UMBRA_ADDON_ZIP ${PROJECT_BINARY_DIR}/umbra_blender.zip)
add_custom_command(OUTPUT ${UMBRA_ADDON_ZIP}
                   COMMAND ${CMAKE_COMMAND} -E tar cf ${UMBRA_ADDON_ZIP} --format=zip ${UMBRA_ADDON_FILES}
                   WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                   DEPENDS ${UMBRA_ADDON_SOURCES}
                   COMMENT "Packing the Blender add-on")
add_custom_target(blender_addon ALL DEPENDS ${UMBRA_ADDON_ZIP})
