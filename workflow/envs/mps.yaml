# Software of every rule (for --use-conda; the project's own runs use the .venv of the Makefile).
channels:
  - conda-forge
dependencies:
  - python=3.11
  - numpy>=1.26
  - numba>=0.59
  - scipy>=1.11
  - xarray>=2024.1
  - zarr>=3.0
  - matplotlib>=3.8
  - pyyaml>=6.0
  - jsonschema>=4.20
  - pandas>=2.1
