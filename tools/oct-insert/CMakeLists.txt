auvsurvey_add_tool(oct-insert auvsurvey_map)
