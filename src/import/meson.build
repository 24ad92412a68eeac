# Stage 'import': model files (assimp) and generated shapes -> one world-space mesh.
thaw_import_lib = static_library('thaw_import', ['import.c', 'mesh.c', 'shapes.c', 'export.c'],
  include_directories: thaw_inc, dependencies: [thaw_common_dep, assimp_dep, m_dep])
thaw_import_dep = declare_dependency(link_with: thaw_import_lib, include_directories: thaw_inc,
  dependencies: [thaw_common_dep, assimp_dep, m_dep])
thaw_tests += [
  ['import', files('../../tests/test_import.c'), 'unit', [thaw_import_dep],
   [meson.project_source_root() / 'models']],
  # The non-manifold dragon is the test-only copy in tests/data.
  # Exports: meshes through assimp's exporters and back, particles as PLY.
  ['export', files('../../tests/test_export.c'), 'unit', [thaw_import_dep], []],
  ['import_nonmanifold', files('../../tests/test_import.c'), 'unit', [thaw_import_dep],
   ['nonmanifold']],
]

# The fuzz entry for the model loader (fuzz_model.c; seeds in
# tests/fuzz/model/): small meshes, a first byte naming the extension.
thaw_fuzz_targets += [['model', files('fuzz_model.c'), [thaw_import_dep], 8192]]
