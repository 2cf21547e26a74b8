auvsurvey_add_stage(eval
  EXCLUDE poisson_worker.cpp
  PUBLIC auvsurvey_map auvsurvey_metrics
  PRIVATE auvsurvey_pcl auvsurvey_terrain CGAL::CGAL)

# CGAL's Poisson_reconstruction_function::Cell_hint::get() binds *nullptr to
# a reference before the hint's first set() (CGAL 5.5,
# Poisson_reconstruction_function.h:265; it makes an iterator from it and
# never reads it). UBSan's null check stops there, in a header we do not own,
# so that one check is off for the one file that instantiates it.
if(AUVSURVEY_SANITIZE MATCHES "undefined")
  set_source_files_properties(cgal.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=null)
endif()

# The worker process for PCL Poisson solves that run beside another one
# (pcl_poisson.hpp). It links PCL alone, so that it starts fast. The library
# finds it from its own file: build/lib -> build/libexec/auvsurvey, or the
# installed libdir -> libexecdir/auvsurvey.
file(RELATIVE_PATH worker_from_libdir ${CMAKE_INSTALL_FULL_LIBDIR} ${CMAKE_INSTALL_FULL_LIBEXECDIR}/auvsurvey)
set_source_files_properties(pcl_ops.cpp PROPERTIES
  COMPILE_DEFINITIONS AUVSURVEY_WORKER_FROM_LIBDIR="${worker_from_libdir}")
add_executable(auvsurvey-poisson poisson_worker.cpp)
target_link_libraries(auvsurvey-poisson PRIVATE auvsurvey_pcl)
target_compile_options(auvsurvey-poisson PRIVATE -Wall -Wextra)
set_target_properties(auvsurvey-poisson PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/libexec/auvsurvey)
install(TARGETS auvsurvey-poisson RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/auvsurvey)
add_dependencies(auvsurvey_eval auvsurvey-poisson)
