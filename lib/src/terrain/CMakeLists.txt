auvsurvey_add_stage(terrain
  PUBLIC auvsurvey_raster
  PRIVATE auvsurvey_opencv)
