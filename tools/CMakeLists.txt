# One executable per folder: tools/<tool>/main.cpp, with tools/<tool>/CMakeLists.txt
# calling auvsurvey_add_tool(<tool> <stage targets>...).
set(AUVSURVEY_TOOLS "" CACHE INTERNAL "")
function(auvsurvey_add_tool tool)
  add_executable(${tool} ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  target_link_libraries(${tool} PRIVATE ${ARGN} auvsurvey_cli)
  target_compile_options(${tool} PRIVATE -Wall -Wextra)
  set_target_properties(${tool} PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin
    INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  set(AUVSURVEY_TOOLS ${AUVSURVEY_TOOLS} ${tool} CACHE INTERNAL "")
endfunction()

file(GLOB AUVSURVEY_TOOL_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${AUVSURVEY_TOOL_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
