# GDAL brings about a hundred shared libraries, loaded at every start-up by
# whatever links it, so raster I/O is a library of its own: tools that never
# read or write a raster (oct-insert, plan-path, ...) start without GDAL.
auvsurvey_add_stage(io
  EXCLUDE raster.cpp raster_format.cpp raster_warp.cpp raster_vrt.cpp geodetic.cpp polygon_ogr.cpp vector_ogr.cpp
  PUBLIC auvsurvey_core Eigen3::Eigen
  PRIVATE ${LZF_LIBRARY})
# PROJ comes with libgdal-dev; geodetic.cpp solves geodesics with it.
find_package(PROJ REQUIRED CONFIG)
auvsurvey_add_stage(raster
  SOURCES raster.cpp raster_format.cpp raster_warp.cpp raster_vrt.cpp geodetic.cpp polygon_ogr.cpp vector_ogr.cpp
  PUBLIC auvsurvey_io
  PRIVATE GDAL::GDAL PROJ::proj)
