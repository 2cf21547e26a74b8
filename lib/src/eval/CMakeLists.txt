auvsurvey_add_stage(eval
  PUBLIC auvsurvey_map
  PRIVATE auvsurvey_pcl CGAL::CGAL)
