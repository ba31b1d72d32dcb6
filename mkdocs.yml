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
  font: false  # no web fonts from a remote host: the system's fonts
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
  - Robust formulations: robust.md
  - Sensors and estimation: estimation.md
  - Sweeps: sweeps.md
  - Physics: physics.md
  - The paper: paper.md
  - Seakeeping: seakeeping.md
  - The container ship (4-DOF): son-nomoto.md
  - Write a controller: writing-a-controller.md
  - Deploy a controller: deploy.md
  - Tutorial: tutorial.ipynb
  - Glossary: glossary.md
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
      base_path: [!relative $config_dir]  # the repository root, from any directory
      check_paths: true
  - pymdownx.arithmatex:
      generic: true

# Equations: MathJax served from the site (tools/docs_hooks.py copies it), never a CDN.
extra_javascript:
  - javascripts/mathjax-config.js
  - assets/mathjax/MathJax.js

extra_css:
  - stylesheets/equations.css

hooks:
  - tools/docs_hooks.py

plugins:
  - search
  - mkdocs-jupyter:
      execute: false
      include_source: true
      include_requirejs: false  # require.js would come from a CDN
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
            filters: public  # what each module's __all__ exports: no internals, no dunders
            show_submodules: true
            show_source: false
            members_order: source
            heading_level: 2
            show_root_heading: false
            merge_init_into_class: true
