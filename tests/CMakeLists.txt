find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB_RECURSE UMBRA_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(umbra_tests ${UMBRA_TEST_SOURCES} test_support.cpp core/estimator/identity_check.cpp)
target_link_libraries(umbra_tests PRIVATE umbra_core umbra_coordinator umbra_worker GTest::gtest GTest::gtest_main OpenVDB::openvdb OpenEXR::OpenEXR
  PkgConfig::HTTPLIB  # httplib: the /metrics tests read the coordinator's --http port
  PkgConfig::OIIO)    # the texture tests write their images
target_compile_definitions(umbra_tests PRIVATE
  UMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  UMBRA_CLI="$<TARGET_FILE:umbra>"
  UMBRA_COORDINATOR="$<TARGET_FILE:umbra-coordinator>"
  UMBRA_WORKER="$<TARGET_FILE:umbra-worker>"
  UMBRA_VALIDATE="$<TARGET_FILE:umbra-validate>"
  UMBRA_ADDON_ZIP="${PROJECT_BINARY_DIR}/umbra_blender.zip")
add_dependencies(umbra_tests umbra umbra-coordinator umbra-validate umbra-worker scene_assets blender_addon)
gtest_discover_tests(umbra_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The dashboard in headless Chromium over WebDriver (Debian's chromium + chromium-driver).
add_test(NAME DashboardInBrowser
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/test_dashboard.py
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(DashboardInBrowser PROPERTIES TIMEOUT 300)
# The same beyond loopback: refused without the client token, works with it.
add_test(NAME DashboardNeedsTheToken
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/test_dashboard_auth.py
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(DashboardNeedsTheToken PROPERTIES TIMEOUT 300)
