auvsurvey_add_stage(core)
