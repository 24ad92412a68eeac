# Every test comes from the stages' tables: [name, [sources], suite, [deps], [args]].
# A skip (exit 77) is a failure when -Dskip_is_failure=true (CI).
test_env = environment()
test_env.set('THAW_SOURCE_ROOT', meson.project_source_root())
test_env.set('THAW_BUILD_ROOT', meson.project_build_root())
if get_option('skip_is_failure')
  test_env.set('THAW_SKIP_IS_FAILURE', '1')
endif

# The CPU tracer (src/trace/trace_cpu.c) against the C twin: the trace_gl
# and trace_unit scenes, thread counts, instruction sets, edge inputs.
thaw_tests += [['trace_cpu', files('test_trace_cpu.c'), 'unit',
  [thaw_trace_dep, trace_fixture_dep], []]]

# Metaballs along a ray (cl/shared/metaball.h), C and OpenCL.  The CL test
# builds the embedded header with a kernel of its own.  The knob table of
# docs/metaball.md: meson test --benchmark metaball_knobs.
metaball_h_src = custom_target('metaball_h_src',
  input: files('../cl/shared/metaball.h'), output: 'metaball_h_src.c',
  depend_files: files('../cl/shared/kfn.h'),
  command: [python, embed_py, '--name', 'thaw_test_metaball_source',
            '-I', meson.project_source_root() / 'cl', '@INPUT@', '@OUTPUT@'])
thaw_tests += [
  ['metaball', files('test_metaball.c'), 'unit', [m_dep], []],
  ['metaball_cl', [files('test_metaball_cl.c'), metaball_h_src], 'cl',
   [thaw_clctx_dep, m_dep], []],
]
metaball_bench = executable('metaball_bench', files('test_metaball.c'),
  include_directories: [thaw_inc, include_directories('.')], dependencies: [m_dep])
benchmark('metaball_knobs', metaball_bench, args: ['--bench'], timeout: 600)

# No drop floats (issue 13, item 4): the cube and the bunny, small and hot,
# the water budget swept from 1 to 10^6 substeps a frame, both solvers, C and CL.
thaw_tests += [['water_float', files('test_water_float.c'), 'validation',
  [thaw_pipeline_dep], []]]

thaw_test_exes = {}
foreach t : thaw_tests
  exe = executable('test_' + t[0], t[1],
    include_directories: [thaw_inc, include_directories('.')],
    dependencies: t[3])
  test(t[0], exe, suite: t[2], args: t.length() > 4 ? t[4] : [],
    env: test_env, timeout: 600,
    workdir: meson.project_build_root(),
    should_fail: false)
  thaw_test_exes += {t[0]: exe}
endforeach

# Honest skips: with no OpenCL platform every test with a CL half exits 77
# (a failure under skip_is_failure), never 0 with the half dropped.
skip_checked = ['scan_cl', 'thermal_cl', 'water_cl', 'surface_cl', 'bvh_cl', 'validation_conduction',
  'validation_air', 'validation_ablation', 'validation_energy', 'validation_extremes',
  'validation_water_conservation', 'validation_water_conservation_dfsph', 'metaball_cl']
skip_exes = []
skip_paths = []
foreach n : skip_checked
  skip_exes += thaw_test_exes[n]
  skip_paths += thaw_test_exes[n].full_path()
endforeach
test('honest_skips', python, args: [files('skip_test.py')] + skip_paths, depends: skip_exes,
  suite: 'unit', env: test_env, timeout: 600, workdir: meson.project_build_root())

# The mutation check's fixed CI subset (tools/mutate/catalogue.json, "ci"):
# each mutation is applied to a scratch copy of the tree, built, and must
# fail the fast suite there (docs/testing.md).  The whole catalogue:
# tools/mutate/mutate.py.
test('mutation_ci', python,
  args: [meson.project_source_root() / 'tools/mutate/mutate.py', '--subset', 'ci'],
  suite: 'mutation', env: test_env, timeout: 3000, workdir: meson.project_build_root(),
  priority: 100)

# The command line: exit codes, one-line errors naming file and key path,
# outputs written whole or not at all, and check refusing what run refuses.
test('cli', python, args: [files('cli_test.py'), thaw_exe.full_path()],
  depends: thaw_exe, suite: 'unit', env: test_env, timeout: 600,
  workdir: meson.project_build_root())
# SIGKILL at random moments: stats.jsonl holds exactly the finished frames,
# whole lines, and no temporary file is left (issue 15).
test('kill', python, args: [files('kill_test.py'), thaw_exe.full_path()],
  depends: thaw_exe, suite: 'unit', env: test_env, timeout: 600,
  workdir: meson.project_build_root())
# SIGKILL at random moments, then --resume: frames and stats byte for byte
# the uninterrupted run's, on the C path and on OpenCL; foreign, old and
# corrupted states refused (issue 15).
test('resume', python, args: [files('resume_test.py'), thaw_exe.full_path()],
  depends: thaw_exe, suite: 'unit', env: test_env, timeout: 600,
  workdir: meson.project_build_root())
# Every scene key just outside its range, and at both ends of it: check and
# run refuse alike, and run writes nothing.
test('scene_limits', python, args: [files('scene_limits_test.py'), thaw_exe.full_path()],
  depends: thaw_exe, suite: 'unit', env: test_env, timeout: 600,
  workdir: meson.project_build_root())
# meson install into a scratch folder: the installed thaw finds its scenes
# and models under share/thaw from anywhere; the man page names every
# command, option and exit status (issue 16).
test('install', python, args: [files('install_test.py'), meson.project_build_root(),
  meson.project_source_root()], depends: thaw_exe, suite: 'unit', env: test_env,
  timeout: 300)

# Formatting: the tree as clang-format-14 writes it (.clang-format).
test('format', find_program('sh'), args: [files('format_test.sh')], suite: 'unit',
  env: test_env, timeout: 300)

# Fuzzing: each fuzz entry's corpus replay (suite unit) and the timed
# libFuzzer runs (suite fuzz); tests/fuzz/meson.build.
subdir('fuzz')
