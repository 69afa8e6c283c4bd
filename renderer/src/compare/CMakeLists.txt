# Comparing images: RMSE and the other metrics, FLIP, silhouettes, the comparison still.
relief_layer(compare
  SOURCES flip.cpp metrics.cpp still.cpp
  LAYERS image core
  LIBRARIES OpenImageIO::OpenImageIO)
