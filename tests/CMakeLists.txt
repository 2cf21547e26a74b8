find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests: one executable per library stage, tests/unit/<stage>/*.cpp.
file(GLOB AUVSURVEY_UNIT_STAGES LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*)
foreach(stage_dir ${AUVSURVEY_UNIT_STAGES})
  if(IS_DIRECTORY ${stage_dir})
    get_filename_component(stage ${stage_dir} NAME)
    file(GLOB stage_sources CONFIGURE_DEPENDS ${stage_dir}/*.cpp)
    if(stage_sources)
      add_executable(unit_${stage} ${stage_sources})
      # A stage's tests link that stage (and what it depends on), plus the
      # reference libraries tests compare against.
      target_link_libraries(unit_${stage} PRIVATE auvsurvey_${stage} GTest::gtest GTest::gtest_main
                            auvsurvey_pcl auvsurvey_opencv auvsurvey_octomap)
      target_compile_definitions(unit_${stage} PRIVATE
        AUVSURVEY_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
        AUVSURVEY_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
        AUVSURVEY_TOOL_DIR="${PROJECT_BINARY_DIR}/bin")
      gtest_discover_tests(unit_${stage} TEST_PREFIX "unit/${stage}/" DISCOVERY_TIMEOUT 60)
    endif()
  endif()
endforeach()
# Raster I/O is its own library (lib/src/io/CMakeLists.txt); these tests read GeoTIFFs.
target_link_libraries(unit_io PRIVATE auvsurvey_raster)
target_link_libraries(unit_metrics PRIVATE auvsurvey_raster auvsurvey_metrics_output)
# The rendered chain's tests match cam-sim's pairs (sim links sensors privately).
target_link_libraries(unit_sim PRIVATE auvsurvey_sensors)

# Command-line cases: tests/cli/<tool>/<NNNN-name>/cmd (see tests/cli/README.md).
file(GLOB AUVSURVEY_CLI_CASES LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*/*)
foreach(case_dir ${AUVSURVEY_CLI_CASES})
  if(IS_DIRECTORY ${case_dir} AND EXISTS ${case_dir}/cmd)
    get_filename_component(case ${case_dir} NAME)
    get_filename_component(tool_dir ${case_dir} DIRECTORY)
    get_filename_component(tool ${tool_dir} NAME)
    add_test(NAME cli/${tool}/${case}
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/run-case.sh ${case_dir}
                        ${PROJECT_BINARY_DIR}/bin ${CMAKE_CURRENT_SOURCE_DIR}/data)
    set_tests_properties(cli/${tool}/${case} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
  endif()
endforeach()

# Malformed inputs (tests/malformed/README.md): the kept corpus of
# tests/data/malformed/<format>/ and a few generated variants of its seeds,
# through every tool that reads the format. `make -f Makefile.data malformed`
# runs the full-size suite.
add_executable(malform tools/malform.cpp)
set(AUVSURVEY_MALFORMED_VARIANTS 12 CACHE STRING "Generated variants per seed file in each malformed/* test")
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/malformed/readers.txt AUVSURVEY_MALFORMED_READERS REGEX "^[a-z]")
foreach(line ${AUVSURVEY_MALFORMED_READERS})
  string(REGEX MATCHALL "[^ ]+" words "${line}")
  list(GET words 0 format)
  list(GET words 1 tool)
  add_test(NAME malformed/${format}/${tool}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/malformed/replay.sh ${PROJECT_BINARY_DIR}/bin
                      ${CMAKE_CURRENT_SOURCE_DIR}/data ${format} ${tool} ${AUVSURVEY_MALFORMED_VARIANTS} 1)
  set_tests_properties(malformed/${format}/${tool} PROPERTIES TIMEOUT 600 LABELS malformed
                       ENVIRONMENT "AUVSURVEY_MALFORM=$<TARGET_FILE:malform>")
endforeach()

# Man pages: mandoc lint, and every option in a tool's --help is in its page.
find_program(MANDOC mandoc)
if(MANDOC)
  file(GLOB AUVSURVEY_MAN_PAGES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/man/man*/*.[157])
  add_test(NAME man/lint COMMAND ${MANDOC} -Tlint -Wwarning ${AUVSURVEY_MAN_PAGES})
endif()
add_test(NAME man/options COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/man-options.sh
         ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR}/man/man1 ${AUVSURVEY_TOOLS})
# One name, one unit and one default a quantity across every tool's --help.
add_test(NAME vocabulary COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/vocabulary.sh
         ${PROJECT_BINARY_DIR}/bin ${AUVSURVEY_TOOLS})

if(AUVSURVEY_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The synthetic terrain against real reef sites (Makefile.data
# terrain-realism runs it on several seeds): on one seed, every figure of the
# synthetic reef must lie in the real sites' range widened by 10 %, the sand
# at or below the smoothest real site. The real figures are computed from
# ../shared/data where it is, and read from their record otherwise.
add_executable(terrain_realism tools/terrain_realism.cpp)
target_link_libraries(terrain_realism PRIVATE auvsurvey auvsurvey_raster)
add_test(NAME terrain/realism
         COMMAND terrain_realism --shared ${PROJECT_SOURCE_DIR}/../shared/data
                 --real ${CMAKE_CURRENT_SOURCE_DIR}/data/terrain-realism/real-sites.csv --seeds 1 --check)
set_tests_properties(terrain/realism PROPERTIES TIMEOUT 300)

# The rendered stereo chain's depth error against the fast camera's error
# model (Makefile.data camera-noise; the figures are in cam-sim(1)).
add_executable(camera_noise tools/camera_noise.cpp)
target_link_libraries(camera_noise PRIVATE auvsurvey)

# Regenerates the PCD fixtures in tests/data (see tests/data/README.md).
add_executable(make_fixtures tools/make_fixtures.cpp)
target_link_libraries(make_fixtures PRIVATE auvsurvey_pcl)

# cmake --install gives tools, man pages, headers, libraries and a package
# config that another project finds with find_package(auvsurvey).
add_test(NAME install/find-package COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh
         ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install/find-package PROPERTIES TIMEOUT 600)
