# Stage 'surface': marching cubes over the ice field (thesis 3.6).
surface_cl_src = custom_target('surface_cl_src',
  input: files('../../cl/surface.cl'), output: 'surface_cl_src.c',
  depend_files: files('../../cl/shared/surface.h', '../../cl/shared/kfn.h'),
  command: [python, embed_py, '--name', 'thaw_surface_cl_source',
            '-I', meson.project_source_root() / 'cl', '@INPUT@', '@OUTPUT@'])
thaw_surface_lib = static_library('thaw_surface',
  ['mc_table.c', 'surface_setup.c', 'surface_ref.c', 'surface_cl.c', 'weld.c', surface_cl_src],
  include_directories: thaw_inc, dependencies: [thaw_common_dep, thaw_clctx_dep, thaw_voxel_dep])
thaw_surface_dep = declare_dependency(link_with: thaw_surface_lib, include_directories: thaw_inc,
  dependencies: [thaw_common_dep, thaw_clctx_dep, thaw_voxel_dep])
thaw_tests += [
  ['surface_unit', files('../../tests/test_surface.c'), 'unit', [thaw_surface_dep], []],
  ['surface_cl', files('../../tests/test_surface_cl.c'), 'cl', [thaw_surface_dep], []],
]
# Extract time, C twin vs OpenCL, for 32^3 and 64^3 lattices: meson test --benchmark.
benchmark('surface_bench', executable('bench_surface', 'bench_surface.c',
    dependencies: [thaw_surface_dep]), timeout: 600)
# Eqs. 3.16-3.19 against crossings worked out by hand.
thaw_tests += [['reference_surface', files('../../tests/test_reference_surface.c'), 'unit',
  [thaw_surface_dep], []]]
