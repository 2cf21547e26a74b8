# libpng writes a texture written in bands row by row (banded.cpp); OpenCV
# encodes one held whole.
find_package(PNG REQUIRED)
auvsurvey_add_stage(terrain
  PUBLIC auvsurvey_raster
  PRIVATE auvsurvey_opencv PNG::PNG)
