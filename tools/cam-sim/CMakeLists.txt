auvsurvey_add_tool(cam-sim auvsurvey_sim)
