# Regression suites: cases, references, the statistics that judge a render against its
# reference, and the report.
relief_layer(regress
  SOURCES distributions.cpp reference.cpp report.cpp statistics.cpp suite.cpp
  LAYERS compare render scene image core)
