# Studies: a study file expanded into the runs of its axes.
relief_layer(study
  SOURCES study_plan.cpp
  LAYERS scene core)
