file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE interpslam benchmark::benchmark benchmark::benchmark_main)
endforeach()

# not a Google Benchmark: a long run that samples resident memory and the map's size (docs/measurements.md "Long runs")
add_executable(long_run_memory ${CMAKE_CURRENT_SOURCE_DIR}/long_run_memory.cpp)
target_link_libraries(long_run_memory PRIVATE interpslam)

# not a Google Benchmark either: place recognition's precision and recall on unseen renders (docs/measurements.md "Place recognition")
add_executable(place_recognition ${CMAKE_CURRENT_SOURCE_DIR}/place_recognition.cpp)
target_link_libraries(place_recognition PRIVATE interpslam)
