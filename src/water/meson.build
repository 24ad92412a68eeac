# Stage 'water': virtual water, water particles and SPH (thesis 3.4-3.5).
water_cl_src = custom_target('water_cl_src',
  input: files('../../cl/water.cl'), output: 'water_cl_src.c',
  depend_files: files('../../cl/shared/water.h', '../../cl/shared/water_virtual.h',
                      '../../cl/shared/water_sph.h', '../../cl/shared/water_dfsph.h',
                      '../../cl/shared/water_coast.h',
                      '../../cl/shared/kfn.h'),
  command: [python, embed_py, '--name', 'thaw_water_cl_source',
            '-I', meson.project_source_root() / 'cl', '@INPUT@', '@OUTPUT@'])
thaw_water_lib = static_library('thaw_water',
  ['water.c', 'water_step.c', 'water_ref.c', 'water_dfsph.c', 'water_par.c', 'water_cl.c',
   'water_state.c', water_cl_src],
  include_directories: thaw_inc,
  dependencies: [thaw_common_dep, thaw_clctx_dep, thaw_voxel_dep, thaw_thermal_dep, m_dep,
                 threads_dep])
thaw_water_dep = declare_dependency(link_with: thaw_water_lib, include_directories: thaw_inc,
  dependencies: [thaw_common_dep, thaw_clctx_dep, thaw_voxel_dep, thaw_thermal_dep, m_dep,
                 threads_dep])
thaw_tests += [
  ['water_unit', files('../../tests/test_water.c'), 'unit', [thaw_water_dep], []],
  ['water_coast', files('../../tests/test_water_coast.c'), 'unit', [thaw_water_dep], []],
  ['water_cl', files('../../tests/test_water_cl.c'), 'cl', [thaw_water_dep], []],
  ['validation_water_conservation', files('../../tests/test_validation_water_conservation.c'),
   'validation', [thaw_water_dep], []],
  ['validation_water_dambreak', files('../../tests/test_validation_water_dambreak.c'),
   'validation', [thaw_water_dep], []],
  ['validation_water_hydrostatic', files('../../tests/test_validation_water_hydrostatic.c'),
   'validation', [thaw_water_dep], []],
  # the same tests of water.solver = dfsph (docs/water.md, DFSPH)
  ['validation_water_hydrostatic_dfsph',
   files('../../tests/test_validation_water_hydrostatic.c'), 'validation', [thaw_water_dep],
   ['dfsph']],
  ['validation_water_dambreak_dfsph', files('../../tests/test_validation_water_dambreak.c'),
   'validation', [thaw_water_dep], ['dfsph']],
  ['validation_water_conservation_dfsph',
   files('../../tests/test_validation_water_conservation.c'), 'validation', [thaw_water_dep],
   ['dfsph']],
  ['validation_water_tension_dfsph', files('../../tests/test_validation_water_tension.c'),
   'validation', [thaw_water_dep], ['dfsph']],
  ['validation_water_tension', files('../../tests/test_validation_water_tension.c'),
   'validation', [thaw_water_dep], []],
  ['validation_water_downhill', files('../../tests/test_validation_water_downhill.c'),
   'validation', [thaw_water_dep], []],
  ['validation_water_extremes', files('../../tests/test_validation_water_extremes.c'),
   'validation', [thaw_water_dep], []],
  ['validation_water_scene', files('../../tests/test_validation_water_scene.c'),
   'validation', [thaw_water_dep, thaw_scene_dep, thaw_import_dep], []],
  # Pressure, viscosity, Eq. 3.14 and the floor by hand; viscosity's size by a decaying vortex.
  ['reference_water', files('../../tests/test_reference_water.c'), 'unit', [thaw_water_dep], []],
]
# SPH step and neighbour-search time against particle count, C twin and CL:
# `thaw bench water`, or meson test --benchmark water_bench.  Not part of the
# stage: a library of its own, linked only by the bench executable and the CLI.
thaw_water_bench_lib = static_library('thaw_water_bench', 'water_bench.c',
  include_directories: thaw_inc, dependencies: [thaw_water_dep])
thaw_water_bench_dep = declare_dependency(link_with: thaw_water_bench_lib,
  include_directories: thaw_inc, dependencies: [thaw_water_dep])
water_bench = executable('water_bench', 'water_bench_main.c',
  include_directories: thaw_inc, dependencies: [thaw_water_bench_dep], build_by_default: false)
benchmark('water_bench', water_bench, timeout: 3600)
