# Comparing images: RMSE and the other metrics, FLIP, silhouettes, the comparison still, and
# the compare job (`relief compare`: every method rendered and measured).
relief_layer(compare
  SOURCES compare_job.cpp flip.cpp metrics.cpp still.cpp
  LAYERS render scene image core
  LIBRARIES OpenImageIO::OpenImageIO)
