# Software of every rule (for --use-conda; the project's own runs use the .venv of the Makefile).
# Same packages and lower bounds as pyproject.toml (dependencies + the `pipeline` extra for the
# animations); tests/unit/test_lint.py checks that the two lists agree.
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
  - tqdm>=4.66
  - pyamg>=5.0
  - meshio>=5.3
  - pyevtk>=1.6
  - imageio-ffmpeg>=0.5
