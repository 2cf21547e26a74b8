auvsurvey_add_stage(planning
  PUBLIC auvsurvey_io Eigen3::Eigen)
