auvsurvey_add_stage(io
  PUBLIC auvsurvey_core Eigen3::Eigen
  PRIVATE GDAL::GDAL ${LZF_LIBRARY})
