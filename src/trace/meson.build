# Stage 'trace': sources, its library and its tests.  See src/common/meson.build.
# The GLSL tracer and its C twin share one library; the shader is embedded.
trace_comp_src = custom_target('trace_comp_src',
  input: files('../../shaders/trace.comp'), output: 'trace_comp_src.c',
  command: [python, embed_py, '--name', 'thaw_trace_comp_source', '@INPUT@', '@OUTPUT@'])
# The CPU tracer's walk (trace_cpu_kernel.c) is compiled once per
# instruction set; trace_cpu.c picks one at run time.  No -mfma: the walk
# must give the C twin's floats.
trace_cpu_args = []
trace_cpu_isas = [static_library('thaw_trace_cpu_portable', 'trace_cpu_kernel.c',
  c_args: ['-DTRACE_CPU_ISA=portable', '-Wno-psabi'], include_directories: thaw_inc,
  dependencies: [thaw_common_dep, m_dep])]
if host_machine.cpu_family() == 'x86_64' and cc.has_argument('-mavx2')
  trace_cpu_args += ['-DTHAW_TRACE_CPU_AVX2=1']
  trace_cpu_isas += [static_library('thaw_trace_cpu_avx2', 'trace_cpu_kernel.c',
    c_args: ['-DTRACE_CPU_ISA=avx2', '-mavx2', '-Wno-psabi'], include_directories: thaw_inc,
    dependencies: [thaw_common_dep, m_dep])]
endif
thaw_trace_lib = static_library('thaw_trace',
  ['glctx.c', 'trace_params.c', 'trace_ref.c', 'trace_gl.c', 'trace_cpu.c', trace_comp_src],
  c_args: trace_cpu_args, link_whole: trace_cpu_isas,
  include_directories: thaw_inc,
  dependencies: [thaw_common_dep, epoxy_dep, egl_dep, m_dep, threads_dep])
thaw_trace_dep = declare_dependency(link_with: thaw_trace_lib, include_directories: thaw_inc,
  dependencies: [thaw_common_dep, epoxy_dep, egl_dep, m_dep, threads_dep])
# Tests and the benchmark also see trace_fixture.h and trace_params.h; the
# fixture builds water LBVHs with the bvh stage, as the pipeline does.
trace_fixture_dep = declare_dependency(include_directories: include_directories('.'),
  dependencies: [thaw_bvh_dep])
thaw_tests += [
  ['trace_unit', files('../../tests/test_trace.c'), 'unit', [thaw_trace_dep, trace_fixture_dep], []],
  ['trace_gl', files('../../tests/test_trace_gl.c'), 'gl', [thaw_trace_dep, trace_fixture_dep], []],
]
# Water as metaballs in the host tracers (render.water = metaballs): the LBVH
# gather against brute force, discs, merging, Snell at water-ice, shadows.
thaw_tests += [['trace_metaball', files('../../tests/test_trace_metaball.c'), 'unit',
  [thaw_trace_dep, trace_fixture_dep, m_dep], []]]
thaw_tests += [['reference_trace', files('../../tests/test_reference_trace.c'), 'unit',
  [thaw_trace_dep, trace_fixture_dep], []]]
# The bvh stage's unit test: trees built by thaw_bvh_build*_ref, hits found by
# the C tracer's own walk (thaw_trace_ref_ray) against a walk that visits
# every primitive.
thaw_tests += [['bvh_unit', files('../../tests/test_bvh.c'), 'unit',
  [thaw_bvh_dep, thaw_trace_dep, trace_fixture_dep], []]]
trace_bench_exe = executable('bench_trace', files('../../tests/test_trace_gl.c'),
  include_directories: [thaw_inc, include_directories('../../tests')],
  dependencies: [thaw_trace_dep, trace_fixture_dep], build_by_default: false)
benchmark('trace_frame', trace_bench_exe, args: ['--bench'], timeout: 600)
# render.water = metaballs on GL, the C twin and the CPU tracer (docs/trace.md).
benchmark('trace_frame_metaballs', trace_bench_exe, args: ['--bench-metaballs'], timeout: 1800)
# Frame times and Mrays/s per ray kind of every tracer on the bunny:
# `thaw bench trace`, or meson test --benchmark trace_bench.  Not part of the
# stage: a library of its own, linked only by the bench program and the CLI.
thaw_trace_bench_lib = static_library('thaw_trace_bench', ['trace_bench.c', 'trace_dump.c'],
  include_directories: thaw_inc,
  dependencies: [thaw_trace_dep, thaw_scene_dep, thaw_import_dep, thaw_voxel_dep,
                 thaw_surface_dep, thaw_bvh_dep])
thaw_trace_bench_dep = declare_dependency(link_with: thaw_trace_bench_lib,
  include_directories: thaw_inc,
  dependencies: [thaw_trace_dep, thaw_scene_dep, thaw_import_dep, thaw_voxel_dep,
                 thaw_surface_dep, thaw_bvh_dep])
trace_bench = executable('trace_bench', 'trace_bench_main.c',
  include_directories: thaw_inc, dependencies: [thaw_trace_bench_dep], build_by_default: false)
benchmark('trace_bench', trace_bench, timeout: 3600,
  env: ['THAW_SOURCE_ROOT=' + meson.project_source_root()])
# The experiments behind docs/trace.md's "Why the ice looked like marble":
# ninja -C build src/trace/ice_look, then tools/ice_look.sh.
# The image stage comes later in meson.build, so its one source is compiled in.
executable('ice_look', ['ice_look.c', '../image/png.c'], include_directories: thaw_inc,
  dependencies: [thaw_trace_bench_dep, trace_fixture_dep, png_dep], build_by_default: false)
