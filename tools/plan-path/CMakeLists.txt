# The raster library (GDAL's OGR) writes --path-geojson.
auvsurvey_add_tool(plan-path auvsurvey_planning auvsurvey_raster)
