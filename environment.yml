# Conda users: conda env create -f environment.yml && conda activate memrl-book
# Mirrors pyproject.toml (core + the book, test and mujoco extras); tests/test_environment_yml.py checks.
name: memrl-book
channels:
  - conda-forge
dependencies:
  - python>=3.10
  - pip
  - pip:
      - torch>=2.4,<3
      - gymnasium>=1.0,<2
      - numpy>=1.26,<3
      - matplotlib>=3.8,<4
      - ipywidgets>=8.1,<9
      - tqdm>=4.66,<5
      - jupyter-book>=1.0.4.post1,<2
      - jupytext>=1.16,<2
      - ipykernel>=6.29,<8
      - jupyterlab>=4,<5
      - pytest>=8,<10
      - pytest-xdist>=3.5,<4
      - nbval>=0.11,<0.12
      - pyyaml>=6,<7
      - playwright>=1.40,<2
      - ruff>=0.6,<1
      - tomli>=2; python_version < '3.11'
      - mujoco>=3.2,<5
      - imageio>=2.30,<3
      - -e .
