# Stage 'scene': scene files (format v1), the built-in default scene, and
# their tests.  default.json is embedded so the binary needs no data files.
scene_default_src = custom_target('scene_default_src',
  input: files('default.json'), output: 'scene_default_json.c',
  command: [python, embed_py, '--name', 'thaw_scene_default_json', '@INPUT@', '@OUTPUT@'])
# The key table takes the stages' defaults and limits from their headers,
# which name OpenCL types: their include paths, no link.
scene_stage_headers = opencl_dep.partial_dependency(compile_args: true, includes: true)
thaw_scene_lib = static_library('thaw_scene',
  ['scene.c', 'scene_apply.c', 'scene_keys.c', 'scene_locate.c', 'scene_set.c', scene_default_src],
  include_directories: thaw_inc,
  dependencies: [thaw_common_dep, json_dep, m_dep, scene_stage_headers])
thaw_scene_dep = declare_dependency(link_with: thaw_scene_lib, include_directories: thaw_inc,
  dependencies: [thaw_common_dep, json_dep, m_dep])
thaw_tests += [
  ['scene_unit', files('../../tests/test_scene.c'), 'unit', [thaw_scene_dep], []],
]

# The fuzz entry for the parser and --set (fuzz_scene.c; seeds in
# tests/fuzz/scene/): scenes are a few KiB.
thaw_fuzz_targets += [['scene', files('fuzz_scene.c'), [thaw_scene_dep], 8192]]
