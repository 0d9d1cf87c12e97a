find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test file: tests/<label>/<name>_test.cpp -> <label>_<name>, with CTest label
# <label> (unit, e2e, realdata). INTERPSLAM_SOURCE_DIR / INTERPSLAM_SHARED_DIR / INTERPSLAM_CLI let
# tests find fixtures, ../shared/data and the command-line binary.
get_filename_component(shared_dir ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
add_library(interpslam_test_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/slam_support.cpp ${CMAKE_CURRENT_SOURCE_DIR}/map_support.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_targets.cpp)
target_include_directories(interpslam_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(interpslam_test_support PUBLIC interpslam interpslam_run GTest::gtest)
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

# With INTERPSLAM_SANITIZE: per enabled sanitizer a program with a deliberate bug of its kind
# (tests/sanitizers/<kind>_check.cpp), label `sanitizer`. The test passes only when the sanitizer's
# own report appears, so a build whose sanitizer does not instrument (or whose runtime is missing)
# fails here instead of passing every other test silently.
if(INTERPSLAM_SANITIZE)
  set(expect_address "ERROR: AddressSanitizer: heap-buffer-overflow")
  set(expect_undefined "runtime error: signed integer overflow")
  set(expect_thread "WARNING: ThreadSanitizer: data race")
  foreach(kind ${interpslam_sanitizers})
    if(DEFINED expect_${kind})
      add_executable(sanitizer_check_${kind} ${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/${kind}_check.cpp)
      target_link_libraries(sanitizer_check_${kind} PRIVATE Threads::Threads)
      if(kind STREQUAL "address")
        # UBSan's object-size check would report this overflow first (and halt): leave it to ASan
        target_compile_options(sanitizer_check_${kind} PRIVATE -fno-sanitize=undefined)
      endif()
      add_test(NAME sanitizer_check_${kind} COMMAND sanitizer_check_${kind})
      set_tests_properties(sanitizer_check_${kind} PROPERTIES LABELS sanitizer TIMEOUT 60
                           PASS_REGULAR_EXPRESSION "${expect_${kind}}")
    endif()
  endforeach()
endif()
