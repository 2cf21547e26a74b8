# The raster library (GDAL's OGR) reads --area-file's polygons and writes --path-geojson.
auvsurvey_add_tool(plan-path auvsurvey_planning auvsurvey_raster)
