find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test file: tests/<label>/<name>_test.cpp -> <label>_<name>, with CTest label
# <label> (unit, e2e, realdata). INTERPSLAM_SOURCE_DIR / INTERPSLAM_SHARED_DIR / INTERPSLAM_CLI let
# tests find fixtures, ../shared/data and the command-line binary.
get_filename_component(shared_dir ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
add_library(interpslam_test_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/slam_support.cpp)
target_include_directories(interpslam_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(interpslam_test_support PUBLIC interpslam GTest::gtest)
target_compile_definitions(interpslam_test_support PUBLIC
  INTERPSLAM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  INTERPSLAM_SHARED_DIR="${shared_dir}"
  INTERPSLAM_CLI="$<TARGET_FILE:interpslam_cli>")

foreach(label unit e2e realdata)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/*_test.cpp)
  foreach(src ${srcs})
    get_filename_component(name ${src} NAME_WE)
    string(REGEX REPLACE "_test$" "" name ${name})
    set(target ${label}_${name})
    add_executable(${target} ${src})
    target_link_libraries(${target} PRIVATE interpslam_test_support GTest::gtest_main)
    add_dependencies(${target} interpslam_cli)
    # a per-test limit: a deadlock (e.g. in a mapping thread) fails its test instead of hanging CI;
    # the longest test takes 2-4 minutes under ctest -j2
    gtest_discover_tests(${target}
      PROPERTIES LABELS ${label} TIMEOUT 900
      DISCOVERY_TIMEOUT 60)
  endforeach()
endforeach()
