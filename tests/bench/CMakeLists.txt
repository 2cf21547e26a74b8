# Benchmarks: tests/bench/bench_*.cpp, each its own executable, never run by
# ctest (the machines are shared and noisy; benchmarks report ratios against a
# baseline run side by side in the same process). Run them by hand or through
# Makefile.data.
find_package(benchmark REQUIRED)
file(GLOB AUVSURVEY_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${AUVSURVEY_BENCHES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE auvsurvey benchmark::benchmark auvsurvey_pcl auvsurvey_opencv auvsurvey_octomap)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()

# Not a benchmark: the statistics of examples/experiments/prior-fidelity.sh
# (rank correlation, reef/sand AUC, error share), over the tools' outputs.
add_executable(prior_fidelity prior_fidelity.cpp)
target_link_libraries(prior_fidelity PRIVATE auvsurvey auvsurvey_raster)
set_target_properties(prior_fidelity PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
