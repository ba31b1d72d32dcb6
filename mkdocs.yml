# The docs site: `pip install -e ".[docs]"`, then `mkdocs serve` (or `mkdocs build --strict`).
site_name: finroll
site_description: Ship roll stabilisation with active fins, one CasADi plant, many controllers
docs_dir: docs
site_dir: site
strict: true
validation:  # with strict, a page left out of the nav or a broken link fails the build
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

nav:
  - Home: index.md
  - How finroll is built: architecture.md
  - Scenarios: scenarios.md
  - Weights and effort knobs: weights.md
  - Controller variants: variants.md
  - Tuning at equal effort: tuning.md
  - Fin sizing: sizing.md
  - Sensors and estimation: estimation.md
  - Sweeps: sweeps.md
  - Physics: physics.md
  - The paper: paper.md
  - Seakeeping: seakeeping.md
  - The container ship (4-DOF): son-nomoto.md
  - Write a controller: writing-a-controller.md
  - Tutorial: tutorial.ipynb
  - Mutation testing: mutation-testing.md
  - API reference:
      - plant: api/plant.md
      - controllers: api/controllers.md
      - scenario: api/scenario.md
      - estimation: api/estimation.md
      - simulation: api/simulation.md
      - sweep: api/sweep.md
      - studies: api/studies.md
      - report: api/report.md
      - gym: api/gym.md
      - errors, checks, units, files: api/core.md

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocs-jupyter:
      execute: false
      include_source: true
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - griffe_sphinx  # the `#:` comments of module constants as their docstrings
              - tools/docs_roles.py:SphinxRoles:
                  documented: [finroll.plant, finroll.controllers, finroll.scenario,
                    finroll.estimation, finroll.simulation, finroll.sweep, finroll.studies,
                    finroll.report, finroll.gym, finroll.errors, finroll.validate,
                    finroll.fields, finroll.units, finroll.io, finroll.folders, finroll.paper]
            docstring_style: numpy
            show_submodules: true
            show_source: false
            members_order: source
            heading_level: 2
            show_root_heading: false
            merge_init_into_class: true
