# Software of every rule, for `snakemake --sdm conda` (optional: by default the rules run in the
# current Python environment, where `pip install -e ".[workflow]"` put bcm and its dependencies).
# Cached rules use cache: "omit-software", so the environment is not in the cache key; the
# python/numpy/numba versions are, as params.
channels: [conda-forge]
dependencies:
  - python=3.11
  - numpy>=1.26
  - scipy>=1.11
  - numba>=0.59
  - pandas>=2.1
  - pyarrow>=14
  - matplotlib>=3.8
  - seaborn>=0.13
  - pyyaml>=6
  - pip
  - pip:
      - -e ../..
