auvsurvey_add_stage(metrics
  PUBLIC auvsurvey_map
  PRIVATE auvsurvey_opencv)
