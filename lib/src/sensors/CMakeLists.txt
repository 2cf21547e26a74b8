auvsurvey_add_stage(sensors
  PUBLIC auvsurvey_io
  PRIVATE auvsurvey_opencv auvsurvey_pcl)
