auvsurvey_add_stage(planning
  PUBLIC auvsurvey_metrics auvsurvey_map auvsurvey_io Eigen3::Eigen)
