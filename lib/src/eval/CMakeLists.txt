auvsurvey_add_stage(eval
  PUBLIC auvsurvey_map auvsurvey_metrics
  PRIVATE auvsurvey_pcl CGAL::CGAL)

# CGAL's Poisson_reconstruction_function::Cell_hint::get() binds *nullptr to
# a reference before the hint's first set() (CGAL 5.5,
# Poisson_reconstruction_function.h:265; it makes an iterator from it and
# never reads it). UBSan's null check stops there, in a header we do not own,
# so that one check is off for the one file that instantiates it.
if(AUVSURVEY_SANITIZE MATCHES "undefined")
  set_source_files_properties(cgal.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=null)
endif()
