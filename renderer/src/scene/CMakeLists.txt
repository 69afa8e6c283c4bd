# The scene: JSON scenes and glTF assets loaded into meshes, instances, materials and lights;
# each relief method turned into materials (relief_methods, mesh normal maps); the surface of
# a mesh at a point.
# The default scene (scenes/default.json) is compiled in: `relief render` with no scene works
# from any folder and from an installed relief.
relief_layer(scene
  SOURCES gltf_loader.cpp mesh.cpp mesh_alpha.cpp mesh_normal_map.cpp procedural.cpp relief_methods.cpp
          resources.cpp scene_loader.cpp scene_request.cpp surface.cpp tangents.cpp
  LAYERS textures plugins image core
  LIBRARIES TinyGLTF::TinyGLTF OpenImageIO::OpenImageIO TBB::tbb)
target_include_directories(relief_scene PRIVATE /usr/include/stb)
include(${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake)
relief_embed_files(relief_scene scene_files FILES ${PROJECT_SOURCE_DIR}/scenes/default.json)
