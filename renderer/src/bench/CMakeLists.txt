# `relief bench`: each method's cost relative to none, Embree's share of the time, the 2-thread
# speed-up and dicing's memory, as figures.
relief_layer(bench
  SOURCES bench.cpp
  LAYERS render scene core)
