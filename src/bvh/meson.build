# Stage 'bvh': LBVH over the triangle soup (thesis 4.1), C twin and OpenCL.
bvh_cl_src = custom_target('bvh_cl_src',
  input: files('../../cl/bvh.cl'), output: 'bvh_cl_src.c',
  # embed.py inlines these; without them an edit there would not re-embed.
  depend_files: files('../../cl/shared/bvh.h', '../../cl/shared/kfn.h'),
  command: [python, embed_py, '--name', 'thaw_bvh_cl_source',
            '-I', meson.project_source_root() / 'cl', '@INPUT@', '@OUTPUT@'])
thaw_bvh_lib = static_library('thaw_bvh', ['bvh_ref.c', 'bvh_cl.c', bvh_cl_src],
  include_directories: thaw_inc, dependencies: [thaw_common_dep, thaw_clctx_dep, m_dep])
thaw_bvh_dep = declare_dependency(link_with: thaw_bvh_lib, include_directories: thaw_inc,
  dependencies: [thaw_common_dep, thaw_clctx_dep, m_dep])
# bvh_unit is registered by src/trace: its hit queries run the tracer's own
# traversal and ray tests, so it links the trace stage.
thaw_tests += [
  ['bvh_cl', files('../../tests/test_bvh_cl.c'), 'cl', [thaw_bvh_dep], []],
]
# Build times C vs CL (docs/bvh.md): meson test --benchmark, or run directly.
bvh_bench = executable('bvh_bench', 'bvh_bench.c', dependencies: [thaw_bvh_dep])
benchmark('bvh_build', bvh_bench, args: ['10000', '100000', '1000000'], timeout: 600)
benchmark('bvh_build_spheres', bvh_bench, args: ['--spheres', '1000', '10000', '100000'],
  timeout: 600)
