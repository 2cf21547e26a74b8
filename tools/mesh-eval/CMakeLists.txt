auvsurvey_add_tool(mesh-eval auvsurvey_eval)
