# A render in parts: shards and tiles, the Slurm submission, and merging partial images into
# the image a whole render gives.
relief_layer(shard
  SOURCES merge_files.cpp partial_image.cpp shards.cpp tiled_render.cpp
  LAYERS render image core)
