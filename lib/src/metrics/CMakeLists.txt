auvsurvey_add_stage(metrics
  PUBLIC auvsurvey_map auvsurvey_io
  PRIVATE auvsurvey_raster auvsurvey_opencv)
