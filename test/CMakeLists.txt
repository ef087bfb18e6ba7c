find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(unit_tests
  unit/stl_reader_test.cpp
  unit/predicates_test.cpp
  unit/grid_test.cpp
  unit/mesher_test.cpp
)
target_include_directories(unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(unit_tests PRIVATE cutcell_lib GTest::gtest_main)
target_compile_definitions(unit_tests PRIVATE CUTCELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(unit_tests DISCOVERY_TIMEOUT 60)
