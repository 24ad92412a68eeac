thaw_pipeline_lib = static_library('thaw_pipeline', ['run.c', 'settings.c', 'check.c', 'backend.c', 'share.c', 'stats.c', 'state.c'],
  include_directories: thaw_inc,
  dependencies: [thaw_scene_dep, thaw_import_dep, thaw_voxel_dep, thaw_thermal_dep, thaw_water_dep,
                 thaw_surface_dep, thaw_bvh_dep, thaw_image_dep, thaw_trace_dep, json_dep])
thaw_pipeline_dep = declare_dependency(link_with: thaw_pipeline_lib, include_directories: thaw_inc,
  dependencies: [thaw_scene_dep, thaw_import_dep, thaw_voxel_dep, thaw_thermal_dep, thaw_water_dep,
                 thaw_surface_dep, thaw_bvh_dep, thaw_image_dep, thaw_trace_dep, json_dep])
thaw_tests += [
  # output.mesh and output.particles from runs, read back by assimp.
  ['export_run', files('../../tests/test_export_run.c'), 'unit',
   [thaw_pipeline_dep, thaw_import_dep, json_dep], []],
  ['golden', files('../../tests/test_golden.c'), 'golden', [thaw_pipeline_dep, thaw_image_dep], []],
  # Simulated frames against colours and silhouettes worked out by hand.
  ['reference_frames', files('../../tests/test_reference_frames.c'), 'golden',
   [thaw_pipeline_dep, thaw_image_dep], []],
]
