# libFuzzer targets (README.md): one executable a reader, each from
# fuzz_readers.cpp with its own AUVSURVEY_FUZZ_<READER> definition.
set(AUVSURVEY_FUZZ_TARGETS
    pcd:auvsurvey_io map:auvsurvey_map mesh:auvsurvey_io raster:auvsurvey_raster csv:auvsurvey_planning
    calibration:auvsurvey_sensors image:auvsurvey_sensors imagelist:auvsurvey_sensors gsf:auvsurvey_io)
foreach(entry ${AUVSURVEY_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 reader)
  list(GET parts 1 library)
  string(TOUPPER ${reader} READER)
  add_executable(fuzz_${reader} fuzz_readers.cpp)
  target_compile_definitions(fuzz_${reader} PRIVATE AUVSURVEY_FUZZ_${READER})
  target_link_libraries(fuzz_${reader} PRIVATE ${library})
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
endforeach()
