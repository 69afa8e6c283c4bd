# Studies: a study file expanded into the runs of its axes, run (resumably) into results.csv,
# and charted by the chart script.
relief_layer(study
  SOURCES charts.cpp results_file.cpp runner.cpp study_job.cpp study_plan.cpp viewers.cpp
  LAYERS shard compare render scene image core)
