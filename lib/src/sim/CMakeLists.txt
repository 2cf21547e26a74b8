# The terrain stage is landing in parallel; until it does, the ray caster
# (which needs only the mesh struct) builds without it.
set(AUVSURVEY_SIM_TERRAIN "")
if(EXISTS ${PROJECT_SOURCE_DIR}/lib/src/terrain/CMakeLists.txt)
  set(AUVSURVEY_SIM_TERRAIN auvsurvey_terrain)
endif()
auvsurvey_add_stage(sim
  PUBLIC ${AUVSURVEY_SIM_TERRAIN} auvsurvey_map
  PRIVATE embree)
