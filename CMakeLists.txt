cmake_minimum_required(VERSION 3.22)
project(interpslam VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d video calib3d dnn)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Ceres 2 REQUIRED)

add_compile_options(-Wall -Wextra)

# Sanitizers for every project target (libraries, the CLI, tests, benchmarks): "address,undefined"
# or "thread" (empty: none). UB halts at its first report (-fno-sanitize-recover); frame pointers
# and line tables (-g1: function names, files and lines, no variables) give readable stacks.
# -O1 -g1 instead of -O2 -g: measured on 2 cores, geometry/two_view.cpp with address,undefined
# takes 180 s of CPU at -O2 -g and 98 s at -O1 -g1 (32 s without sanitizers), unit/eval_test.cpp
# 111 s and 51 s. `make test-asan` / `make test-tsan` build with it into build-asan/ and
# build-tsan/ (docs/testing.md).
set(INTERPSLAM_SANITIZE "" CACHE STRING "Sanitizers: address,undefined | thread (empty: none)")
if(INTERPSLAM_SANITIZE)
  string(REPLACE "," ";" interpslam_sanitizers "${INTERPSLAM_SANITIZE}")
  foreach(s ${interpslam_sanitizers})
    if(NOT s MATCHES "^(address|undefined|leak|thread)$")
      message(FATAL_ERROR "INTERPSLAM_SANITIZE: unknown sanitizer '${s}' (address, undefined, leak, thread)")
    endif()
  endforeach()
  if("thread" IN_LIST interpslam_sanitizers AND ("address" IN_LIST interpslam_sanitizers OR
                                                  "leak" IN_LIST interpslam_sanitizers))
    message(FATAL_ERROR "INTERPSLAM_SANITIZE: thread cannot be combined with address or leak")
  endif()
  set(interpslam_sanitize_flags -fsanitize=${INTERPSLAM_SANITIZE} -fno-omit-frame-pointer -O1 -g1)
  if("undefined" IN_LIST interpslam_sanitizers)
    list(APPEND interpslam_sanitize_flags -fno-sanitize-recover=all)
  endif()
  add_compile_options(${interpslam_sanitize_flags})
  add_link_options(-fsanitize=${INTERPSLAM_SANITIZE})
  message(STATUS "interpslam: sanitizers ${INTERPSLAM_SANITIZE}")
endif()
# libFuzzer (docs/testing.md "Fuzzing"; `make fuzz` builds into build-fuzz/ with clang and
# INTERPSLAM_SANITIZE=address,undefined): every module instrumented for coverage.
option(INTERPSLAM_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(INTERPSLAM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "INTERPSLAM_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# x86-64-v2 (SSE4.2 + POPCNT, every x86-64 CPU since 2009): the Hamming distance of ORB
# descriptors is a popcount, which baseline x86-64 turns into a slow library call.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=x86-64-v2 HAVE_MARCH_X86_64_V2)
  if(HAVE_MARCH_X86_64_V2)
    add_compile_options(-march=x86-64-v2)
  endif()
endif()

# One static library per concern (see docs/architecture.md); lower folders never include upper ones.
# Sources are globbed per folder (and the SUBDIRS named) so a new file needs no CMake edit (re-run
# cmake after adding one).
function(interpslam_module name)
  cmake_parse_arguments(M "" "" "DEPS;SUBDIRS" ${ARGN})
  set(patterns ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  foreach(sub ${M_SUBDIRS})
    list(APPEND patterns ${CMAKE_SOURCE_DIR}/src/${name}/${sub}/*.cpp)
  endforeach()
  file(GLOB srcs CONFIGURE_DEPENDS ${patterns})
  if(srcs)
    add_library(interpslam_${name} STATIC ${srcs})
  else()
    add_library(interpslam_${name} INTERFACE)
  endif()
  get_target_property(type interpslam_${name} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(interpslam_${name} INTERFACE ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(interpslam_${name} INTERFACE ${M_DEPS})
  else()
    target_include_directories(interpslam_${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(interpslam_${name} PUBLIC ${M_DEPS})
  endif()
endfunction()

interpslam_module(util DEPS opencv_core nlohmann_json::nlohmann_json Threads::Threads)
interpslam_module(geometry DEPS interpslam_util Eigen3::Eigen opencv_core opencv_calib3d)
interpslam_module(io DEPS interpslam_geometry opencv_imgcodecs opencv_imgproc)
interpslam_module(eval DEPS interpslam_io interpslam_geometry)
interpslam_module(synth DEPS interpslam_io interpslam_geometry TBB::tbb)
interpslam_module(features DEPS interpslam_geometry opencv_features2d opencv_imgproc TBB::tbb)
interpslam_module(vocabulary DEPS interpslam_features)
interpslam_module(map DEPS interpslam_features interpslam_geometry interpslam_vocabulary)
interpslam_module(optim DEPS interpslam_map Ceres::ceres)
interpslam_module(interpolation DEPS interpslam_geometry opencv_video opencv_dnn TBB::tbb)
interpslam_module(slam SUBDIRS tracking DEPS interpslam_optim interpslam_map interpslam_vocabulary interpslam_interpolation
                  interpslam_io)

# The library: every module up to slam.
add_library(interpslam INTERFACE)
target_link_libraries(interpslam INTERFACE interpslam_util interpslam_geometry interpslam_io
                      interpslam_eval interpslam_synth interpslam_features interpslam_vocabulary
                      interpslam_map interpslam_optim interpslam_interpolation interpslam_slam)

# Above the library, on the application side: the run loop of `interpslam run` and `demo` (dataset
# loop, --realtime pacing, progress, stats.json), and `compare` (runs as child processes, results).
interpslam_module(run DEPS interpslam_slam interpslam_io interpslam_eval interpslam_util)

file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/*.cpp)
add_executable(interpslam_cli ${app_srcs})
set_target_properties(interpslam_cli PROPERTIES OUTPUT_NAME interpslam)
target_link_libraries(interpslam_cli PRIVATE interpslam interpslam_run CLI11::CLI11)

# The libFuzzer targets (see INTERPSLAM_FUZZ above): one executable per target of
# tests/fuzz/fuzz_targets.hpp, linked with libFuzzer's main.
if(INTERPSLAM_FUZZ)
  foreach(t settings trajectory dataset vocabulary model)
    add_executable(fuzz_${t} ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzzer.cpp ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_targets.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE INTERPSLAM_FUZZ_TARGET="${t}")
    target_link_libraries(fuzz_${t} PRIVATE interpslam_io interpslam_vocabulary interpslam_interpolation)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()

option(INTERPSLAM_TESTS "Build tests" ON)
if(INTERPSLAM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

option(INTERPSLAM_BENCH "Build benchmarks" ON)
if(INTERPSLAM_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()

# Developers' local experiments (not in the repository): scratch/CMakeLists.txt, if present.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/scratch/CMakeLists.txt)
  add_subdirectory(scratch)
endif()
