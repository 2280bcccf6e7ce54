site_name: skyduel
site_description: Game-theoretic population training of agile quadrotor pursuers and evaders (PSRO, AMSPBH).
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.suggest

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            filters: public
            show_submodules: false
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            members_order: source
            docstring_style: google
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            heading_level: 2

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - The game: concepts/game.md
      - The empirical game: concepts/empirical-game.md
      - Meta-solvers: concepts/meta-solvers.md
      - Oracles: concepts/oracles.md
      - Exploitability and deployable agents: concepts/exploitability.md
      - The population run: concepts/population-run.md
      - Configs: concepts/configs.md
      - How the pieces fit: concepts/architecture.md
  - Tutorials:
      - PSRO on a matrix game and Kuhn poker: tutorials/psro-matrix-and-kuhn.md
      - Meta-solvers on the quadrotor game: tutorials/quadrotor-meta-solvers.md
      - A run's results in pandas: tutorials/results-in-pandas.md
      - Train, score and export a pursuer: tutorials/train-and-export.md
      - A simulated hardware trial: tutorials/hardware-trial.md
      - Your own meta-solver: tutorials/custom-meta-solver.md
      - Your own oracle: tutorials/custom-oracle.md
  - How-to guides:
      - Resume a run: how-to/resume.md
      - Sweeps on Ray: how-to/ray-sweeps.md
      - Use a GPU: how-to/gpu.md
      - Reproducibility: how-to/reproducibility.md
      - Fly Crazyflies: hardware.md
      - Fly the policy onboard: how-to/onboard.md
      - Ray clusters: distributed.md
  - API reference:
      - reference/index.md
      - skyduel.dynamics: reference/dynamics.md
      - skyduel.game: reference/game.md
      - skyduel.oracles: reference/oracles.md
      - skyduel.oracles.ppo: reference/ppo.md
      - skyduel.meta_solvers: reference/meta_solvers.md
      - skyduel.egta: reference/egta.md
      - skyduel.reports: reference/reports.md
      - skyduel.runner: reference/runner.md
      - skyduel.hardware: reference/hardware.md
      - skyduel.distributed: reference/distributed.md
      - skyduel.policy, skyduel.errors, skyduel.plugins: reference/core.md
