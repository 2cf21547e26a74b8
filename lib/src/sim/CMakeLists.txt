auvsurvey_add_stage(sim
  PUBLIC auvsurvey_terrain auvsurvey_map
  PRIVATE embree auvsurvey_sensors)
