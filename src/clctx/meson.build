scan_cl_src = custom_target('scan_cl_src',
  input: files('../../cl/scan.cl'), output: 'scan_cl_src.c',
  depend_files: files('../../cl/shared/scan.h', '../../cl/shared/kfn.h'),
  command: [python, embed_py, '--name', 'thaw_scan_cl_source',
            '-I', meson.project_source_root() / 'cl', '@INPUT@', '@OUTPUT@'])
thaw_clctx_lib = static_library('thaw_clctx', ['clctx.c', 'scan.c', scan_cl_src],
  include_directories: thaw_inc, dependencies: [thaw_common_dep, opencl_dep])
thaw_clctx_dep = declare_dependency(link_with: thaw_clctx_lib,
  include_directories: thaw_inc, dependencies: [thaw_common_dep, opencl_dep])
thaw_tests += [
  ['scan_cl', files('../../tests/test_scan_cl.c'), 'cl', [thaw_clctx_dep], []],
]
