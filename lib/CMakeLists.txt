# The library does all the work; the tools are glue over it. It is built as
# one shared library per stage (lib/src/<stage>), each declaring what it
# depends on in lib/src/<stage>/CMakeLists.txt, so a tool links only the
# stages it uses and a change in one stage rebuilds only what depends on it.
# auvsurvey::auvsurvey is the whole library for users of the installed package.

configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/include/auvsurvey/version.hpp @ONLY)

set(AUVSURVEY_STAGES "" CACHE INTERNAL "")

# auvsurvey_add_stage(<stage> [SOURCES <files>...] [EXCLUDE <files>...]
#                     [PUBLIC <targets>...] [PRIVATE <targets>...])
# builds lib/src/<stage>/*.cpp (or the SOURCES given, less EXCLUDE) into
# auvsurvey_<stage>.
function(auvsurvey_add_stage stage)
  cmake_parse_arguments(ARG "" "" "SOURCES;EXCLUDE;PUBLIC;PRIVATE" ${ARGN})
  if(ARG_SOURCES)
    list(TRANSFORM ARG_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ OUTPUT_VARIABLE sources)
  else()
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  endif()
  foreach(file ${ARG_EXCLUDE})
    list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  endforeach()
  file(GLOB headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/include/auvsurvey/${stage}/*.hpp)
  set(target auvsurvey_${stage})
  add_library(${target} SHARED ${sources} ${headers})
  add_library(auvsurvey::${stage} ALIAS ${target})
  set_target_properties(${target} PROPERTIES
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}
    EXPORT_NAME ${stage}
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
    INSTALL_RPATH "$ORIGIN")
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/lib/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/lib/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  if(AUVSURVEY_SANITIZE)
    # A sanitized library needs its runtime first in every program that loads
    # it (a plain consumer of the installed package crashed at start-up).
    target_link_options(${target} INTERFACE -fsanitize=${AUVSURVEY_SANITIZE})
  endif()
  install(TARGETS ${target} EXPORT auvsurveyTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  set(AUVSURVEY_STAGES ${AUVSURVEY_STAGES} ${target} CACHE INTERNAL "")
endfunction()

# Third-party libraries as targets. Public headers expose Eigen, OctoMap and
# CLI11 only; PCL, CGAL, OpenCV, GDAL and Embree stay inside lib/src.
add_library(auvsurvey_octomap INTERFACE)
target_include_directories(auvsurvey_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(auvsurvey_octomap INTERFACE ${OCTOMAP_LIBRARIES})
add_library(auvsurvey_pcl INTERFACE)
target_include_directories(auvsurvey_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
target_link_libraries(auvsurvey_pcl INTERFACE ${PCL_LIBRARIES})
target_compile_definitions(auvsurvey_pcl INTERFACE ${PCL_DEFINITIONS})
add_library(auvsurvey_opencv INTERFACE)
target_include_directories(auvsurvey_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(auvsurvey_opencv INTERFACE ${OpenCV_LIBS})
install(TARGETS auvsurvey_octomap EXPORT auvsurveyTargets)

file(GLOB AUVSURVEY_STAGE_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
foreach(dir ${AUVSURVEY_STAGE_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

add_library(auvsurvey INTERFACE)
add_library(auvsurvey::auvsurvey ALIAS auvsurvey)
target_link_libraries(auvsurvey INTERFACE ${AUVSURVEY_STAGES})
install(TARGETS auvsurvey EXPORT auvsurveyTargets)

install(DIRECTORY include/auvsurvey DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/auvsurvey/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/auvsurvey)

include(CMakePackageConfigHelpers)
set(AUVSURVEY_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/auvsurvey)
install(EXPORT auvsurveyTargets NAMESPACE auvsurvey:: DESTINATION ${AUVSURVEY_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/auvsurveyConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/auvsurveyConfig.cmake
  INSTALL_DESTINATION ${AUVSURVEY_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/auvsurveyConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/auvsurveyConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/auvsurveyConfigVersion.cmake
        DESTINATION ${AUVSURVEY_CMAKE_DIR})
