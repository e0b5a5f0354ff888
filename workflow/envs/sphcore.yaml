# Conda environment of every rule (only used with --use-conda; the default is the project venv).
channels: [conda-forge]
dependencies:
  - python>=3.10
  - pip
  - pip:
      - -e ../..
