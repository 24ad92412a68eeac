project('thaw', 'c',
  version: '0.1.0',
  license: 'MIT',
  meson_version: '>= 1.0.0',
  default_options: ['c_std=c11', 'warning_level=2', 'buildtype=debugoptimized'])

cc = meson.get_compiler('c')
add_project_arguments('-D_POSIX_C_SOURCE=200809L', '-DTHAW_VERSION="' + meson.project_version() + '"',
  '-DCL_TARGET_OPENCL_VERSION=120', language: 'c')
add_project_arguments(cc.get_supported_arguments(['-Wno-unused-parameter', '-Wshadow', '-Wstrict-prototypes']), language: 'c')

m_dep = cc.find_library('m')
threads_dep = dependency('threads')
opencl_dep = dependency('OpenCL')
json_dep = dependency('json-c')
png_dep = dependency('libpng')
assimp_dep = dependency('assimp')
epoxy_dep = dependency('epoxy')
egl_dep = dependency('egl')

python = import('python').find_installation('python3')
embed_py = files('tools/embed.py')
thaw_inc = include_directories('include', 'cl')

# -Dfuzz=true (clang only): every library gets libFuzzer's coverage
# instrumentation, and tests/fuzz/meson.build links each fuzz entry into a
# fuzzer (docs/reliability.md, "Fuzzing").
thaw_fuzz = get_option('fuzz') and cc.get_id() == 'clang' and cc.links(
  'int LLVMFuzzerTestOneInput(const char *d, long n) { return 0; }',
  args: ['-fsanitize=fuzzer'], name: 'libFuzzer')
if get_option('fuzz') and not thaw_fuzz
  warning('-Dfuzz=true needs clang with libFuzzer (CC=clang, libclang-rt-14-dev): no fuzz targets')
endif
if thaw_fuzz
  add_project_arguments('-fsanitize=fuzzer-no-link', language: 'c')
  add_project_link_arguments('-fsanitize=fuzzer-no-link', language: 'c')
endif

# Stages in data-flow order; each defines thaw_<stage>_dep and appends its
# tests to thaw_tests = [[name, [sources], suite, [deps], [args]], ...].
# A stage that parses untrusted input appends its fuzz entry to
# thaw_fuzz_targets = [[name, [sources], [deps], max_len], ...]
# (tests/fuzz/meson.build).
thaw_tests = []
thaw_fuzz_targets = []
subdir('src/common')
subdir('src/clctx')
subdir('src/scene')
subdir('src/import')
subdir('src/voxel')
subdir('src/thermal')
subdir('src/water')
subdir('src/surface')
subdir('src/bvh')
subdir('src/trace')
subdir('src/image')
subdir('src/pipeline')
# The state-file reader's fuzz entry (src/pipeline/fuzz_state.c; seeds in
# tests/fuzz/state/: tiny runs' states, a first byte naming a mode).
thaw_fuzz_targets += [['state', files('src/pipeline/fuzz_state.c'), [thaw_pipeline_dep], 65536]]
subdir('src/cli')
# `meson install`: the command, its man page, and the shipped scenes with the
# models they name under <datadir>/thaw (docs/install.md).  A scene path that
# is not found as given is looked up there, found from the executable's own
# folder (so a copy installed with --destdir or moved as a tree still works),
# then at the configured absolute path.
thaw_datadir = get_option('prefix') / get_option('datadir') / 'thaw'
thaw_bindir = get_option('bindir')
thaw_data_rel = ''
if not thaw_bindir.startswith('/') and not get_option('datadir').startswith('/')
  foreach part : thaw_bindir.split('/')
    thaw_data_rel += '../'
  endforeach
  thaw_data_rel += get_option('datadir') / 'thaw'
endif
thaw_exe = executable('thaw', thaw_cli_src, include_directories: thaw_inc,
  dependencies: thaw_cli_deps, install: true,
  c_args: ['-DTHAW_DATADIR="' + thaw_datadir + '"', '-DTHAW_DATADIR_REL="' + thaw_data_rel + '"'])
install_man('docs/thaw.1')
install_subdir('scenes', install_dir: get_option('datadir') / 'thaw')
install_subdir('models', install_dir: get_option('datadir') / 'thaw')
subdir('tests')
