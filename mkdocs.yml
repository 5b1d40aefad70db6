site_name: ergoloc
site_description: Ergodic active localization with sparse binary contact sensing
strict: true
theme:
  name: material
  font: false
  features:
    - navigation.sections
    - content.code.copy
exclude_docs: |
  *.py
hooks:
  - docs/_ext/api_pages.py
  - docs/_ext/references.py
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The method: method.md
  - Tutorials:
      - Localize your own layout: tutorials/own-layout.md
      - Cover any density with any robot: tutorials/coverage.md
      - Run on a Sphero or a ROS robot: tutorials/hardware.md
  - Gallery: gallery.md
  - Scenario files: reference/scenario.md
  - Command line: reference/cli.md
  - API reference:
      - ergoloc.grids: reference/api/grids.md
      - ergoloc.names: reference/api/names.md
      - ergoloc.validation: reference/api/validation.md
      - ergoloc.noise: reference/api/noise.md
      - ergoloc.ergodic: reference/api/ergodic.md
      - ergoloc.dynamics: reference/api/dynamics.md
      - ergoloc.world: reference/api/world.md
      - ergoloc.models: reference/api/models.md
      - ergoloc.localization: reference/api/localization.md
      - ergoloc.baselines: reference/api/baselines.md
      - ergoloc.viz: reference/api/viz.md
      - ergoloc.experiments: reference/api/experiments.md
      - ergoloc.envs: reference/api/envs.md
      - ergoloc.cli: reference/api/cli.md
  - Architecture: architecture.md
  - Design notes: design-notes.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            extensions:
              - docs/_ext/sphinx_roles.py:SphinxRoles
            show_source: false
            show_submodules: false
            show_if_no_docstring: true
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
