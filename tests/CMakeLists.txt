find_package(GTest REQUIRED)
file(GLOB unit_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
add_executable(tressel_tests ${unit_tests})
target_link_libraries(tressel_tests PRIVATE tressel_still tressel_render tressel_raster tressel_image tressel_scene GTest::gtest_main TBB::tbb)
target_compile_definitions(tressel_tests PRIVATE
  TRESSEL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  TRESSEL_BUILD_DIR="${CMAKE_BINARY_DIR}")
include(GoogleTest)
gtest_discover_tests(tressel_tests DISCOVERY_TIMEOUT 60)
target_link_libraries(tressel_tests PRIVATE nlohmann_json::nlohmann_json)
add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:tressel>)
add_test(NAME tiles COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tiles_test.sh $<TARGET_FILE:tressel>)
add_test(NAME fences COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fence_test.sh ${CMAKE_BINARY_DIR}/fences.txt ${CMAKE_SOURCE_DIR})
add_test(NAME fences_reject_bad_includes COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fence_selftest.sh ${CMAKE_BINARY_DIR}/fences.txt ${CMAKE_SOURCE_DIR})
