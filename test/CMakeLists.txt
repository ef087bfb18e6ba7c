find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(unit_tests
  unit/stl_reader_test.cpp
  unit/predicates_test.cpp
  unit/grid_test.cpp
  unit/clip_test.cpp
  unit/mesher_test.cpp
  unit/post_test.cpp
  unit/exact_test.cpp
  unit/atomic_file_test.cpp
  unit/box_grid_test.cpp
  unit/once_test.cpp
  ${PROJECT_SOURCE_DIR}/src/cli/once.cpp
)
target_include_directories(unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(unit_tests PRIVATE cutcell_lib GTest::gtest_main)
target_compile_definitions(unit_tests PRIVATE CUTCELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(unit_tests DISCOVERY_TIMEOUT 60 DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit)

# Real meshes from Debian's libcgal-demo (installed by scripts/setup), unpacked at configure time.
set(CGAL_DATA_ARCHIVE /usr/share/doc/libcgal-dev/data.tar.gz)
set(CGAL_DATA_DIR ${CMAKE_BINARY_DIR}/cgal-data)
if(EXISTS ${CGAL_DATA_ARCHIVE} AND NOT EXISTS ${CGAL_DATA_DIR}/data/meshes)
  file(ARCHIVE_EXTRACT INPUT ${CGAL_DATA_ARCHIVE} DESTINATION ${CGAL_DATA_DIR} PATTERNS "data/meshes/*")
endif()

add_executable(oracle_tests oracle/exact_oracle.cpp oracle/real_meshes_test.cpp oracle/cgal_reader.cpp
                            oracle/readers_vs_cgal_test.cpp oracle/self_intersections_test.cpp oracle/nearest_double_test.cpp
                            oracle/union_oracle_test.cpp oracle/halfedge_mesh_test.cpp
                            oracle/contact_union_test.cpp)
target_include_directories(oracle_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(oracle_tests PRIVATE cutcell_lib CGAL::CGAL GTest::gtest_main)
target_compile_definitions(oracle_tests PRIVATE CUTCELL_CGAL_DATA="${CGAL_DATA_DIR}/data/meshes"
                                                CUTCELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(oracle_tests DISCOVERY_TIMEOUT 60 DISCOVERY_MODE PRE_TEST PROPERTIES LABELS oracle)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME cli COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.py $<TARGET_FILE:cutcell> ${PROJECT_SOURCE_DIR}
         ${CMAKE_BINARY_DIR}/check-images)
set_tests_properties(cli PROPERTIES LABELS cli TIMEOUT 600)

# The reference-volume suite over reference_models/ (label `reference`).
add_executable(reference_tests reference/reference_test.cpp)
target_include_directories(reference_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(reference_tests PRIVATE cutcell_lib GTest::gtest_main)
target_compile_definitions(reference_tests PRIVATE CUTCELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                   CUTCELL_CGAL_DATA="${CGAL_DATA_DIR}/data/meshes")
gtest_discover_tests(reference_tests DISCOVERY_TIMEOUT 60 DISCOVERY_MODE PRE_TEST PROPERTIES LABELS reference)
add_test(NAME bad_inputs COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_inputs_test.py $<TARGET_FILE:cutcell> ${PROJECT_SOURCE_DIR})
set_tests_properties(bad_inputs PROPERTIES LABELS "cli;badinput" TIMEOUT 600)
