auvsurvey_add_stage(io
  PUBLIC auvsurvey_core Eigen3::Eigen
  PRIVATE auvsurvey_pcl GDAL::GDAL)
