# Writing grids (PNG through OpenCV's codecs, GeoTIFF through GDAL: about 140
# shared libraries together) is a library of its own, so that what only
# computes grids, such as the planners, starts without them.
auvsurvey_add_stage(metrics
  EXCLUDE grid_write.cpp grid_png.cpp grid_geotiff.cpp grid_tiles_write.cpp
  PUBLIC auvsurvey_map auvsurvey_io)
auvsurvey_add_stage(metrics_output
  SOURCES grid_write.cpp grid_png.cpp grid_geotiff.cpp grid_tiles_write.cpp
  PUBLIC auvsurvey_metrics
  PRIVATE auvsurvey_raster auvsurvey_opencv)
