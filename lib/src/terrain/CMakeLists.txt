auvsurvey_add_stage(terrain
  PUBLIC auvsurvey_io
  PRIVATE auvsurvey_opencv)
