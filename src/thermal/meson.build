# Stage 'thermal': conduction, air, thermal photons and the phase change
# (thesis 3.2-3.3).
thermal_cl_src = custom_target('thermal_cl_src',
  input: files('../../cl/thermal.cl'), output: 'thermal_cl_src.c',
  depend_files: files('../../cl/shared/thermal.h', '../../cl/shared/photon.h',
                      '../../cl/shared/kfn.h'),
  command: [python, embed_py, '--name', 'thaw_thermal_cl_source',
            '-I', meson.project_source_root() / 'cl', '@INPUT@', '@OUTPUT@'])
thaw_thermal_lib = static_library('thaw_thermal',
  ['thermal.c', 'thermal_stencil.c', 'thermal_photon.c', 'thermal_ref.c', 'thermal_cl.c',
   'thermal_cl_step.c', 'thermal_state.c', thermal_cl_src],
  include_directories: thaw_inc, dependencies: [thaw_common_dep, thaw_clctx_dep, thaw_voxel_dep, m_dep])
thaw_thermal_dep = declare_dependency(link_with: thaw_thermal_lib, include_directories: thaw_inc,
  dependencies: [thaw_common_dep, thaw_clctx_dep, thaw_voxel_dep, m_dep])
thaw_tests += [
  ['thermal_unit', files('../../tests/test_thermal.c'), 'unit', [thaw_thermal_dep], []],
  ['thermal_heat_unit', files('../../tests/test_thermal_heat.c'), 'unit', [thaw_thermal_dep], []],
  ['thermal_cl', files('../../tests/test_thermal_cl.c'), 'cl', [thaw_thermal_dep], []],
  # Conduction, phase and source power against values worked out by hand.
  ['reference_thermal', files('../../tests/test_reference_thermal.c'), 'unit',
   [thaw_thermal_dep], []],
]
# Not part of the stage: the validation set-ups (closed-form slabs, blocks and
# ablation runs, thermal_validate.c) and `thaw bench thermal` (thermal_bench.c)
# are libraries of their own, linked only by the validation tests, the bench
# executable and the CLI.
thaw_thermal_validate_lib = static_library('thaw_thermal_validate',
  ['thermal_validate.c', 'thermal_validate_body.c'],
  include_directories: thaw_inc, dependencies: [thaw_thermal_dep])
thaw_thermal_validate_dep = declare_dependency(link_with: thaw_thermal_validate_lib,
  include_directories: thaw_inc, dependencies: [thaw_thermal_dep])
thaw_thermal_bench_lib = static_library('thaw_thermal_bench', 'thermal_bench.c',
  include_directories: thaw_inc, dependencies: [thaw_thermal_validate_dep])
thaw_thermal_bench_dep = declare_dependency(link_with: thaw_thermal_bench_lib,
  include_directories: thaw_inc, dependencies: [thaw_thermal_validate_dep])
# Physics against closed forms (docs/validation.md).
foreach v : ['conduction', 'air', 'ablation', 'energy', 'extremes']
  thaw_tests += [['validation_' + v, files('../../tests/test_validation_' + v + '.c'),
                  'validation', [thaw_thermal_validate_dep], []]]
endforeach
# Eq. 3.3's dA, melting bodies and shadows off the axes; the bunny needs the importer.
thaw_tests += [['validation_surface', files('../../tests/test_validation_surface.c'),
                'validation', [thaw_thermal_validate_dep, thaw_import_dep], []]]
# `thaw bench thermal` without the CLI: `meson test --benchmark thermal_bench`.
thermal_bench = executable('thermal_bench', 'thermal_bench_main.c',
  include_directories: thaw_inc, dependencies: [thaw_thermal_bench_dep], build_by_default: false)
benchmark('thermal_bench', thermal_bench, args: ['--quick'], timeout: 1800)
