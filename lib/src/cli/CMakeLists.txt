auvsurvey_add_stage(cli
  PUBLIC auvsurvey_map CLI11::CLI11)
