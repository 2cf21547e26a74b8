auvsurvey_add_stage(map
  PUBLIC auvsurvey_io auvsurvey_octomap)
