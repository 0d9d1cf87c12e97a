find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per label; test files are globbed (tests/unit/*_test.cpp etc.).
# INTERPSLAM_SOURCE_DIR / INTERPSLAM_SHARED_DIR / INTERPSLAM_CLI let tests find fixtures,
# ../shared/data and the command-line binary.
get_filename_component(shared_dir ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
foreach(label unit e2e realdata)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/*_test.cpp)
  if(NOT srcs)
    continue()
  endif()
  add_executable(${label}_tests ${srcs} ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp)
  target_include_directories(${label}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${label}_tests PRIVATE interpslam GTest::gtest GTest::gtest_main)
  target_compile_definitions(${label}_tests PRIVATE
    INTERPSLAM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    INTERPSLAM_SHARED_DIR="${shared_dir}"
    INTERPSLAM_CLI="$<TARGET_FILE:interpslam_cli>")
  add_dependencies(${label}_tests interpslam_cli)
  gtest_discover_tests(${label}_tests
    PROPERTIES LABELS ${label}
    DISCOVERY_TIMEOUT 60)
endforeach()
