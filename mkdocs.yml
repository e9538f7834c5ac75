site_name: shapedesign
site_description: >-
  Input shapers and motion commands for flexible machines, designed by constrained optimisation
  and checked by an independent verifier.
copyright: Copyright &copy; 2026 the shapedesign authors (BSD-3-Clause)
docs_dir: docs
exclude_docs: |
  /_hooks.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default

hooks:
  - docs/_hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            heading_level: 2
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: false
      include_source: true
      cache: false              # nothing written into the checkout

markdown_extensions:
  - admonition
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.arithmatex:
      generic: true
  - tables
  - toc:
      permalink: true

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guides:
      - Design a shaper: guides/design-a-shaper.md
      - From a python-control model: guides/from-a-model.md
      - Several actuators: guides/multi-input.md
      - Tune a printer: guides/tune-a-printer.md
      - Tune in the browser: guides/tune-in-the-browser.md
      - Firmware releases: guides/firmware.md
      - Time-optimal commands: guides/time-optimal-commands.md
      - Feedforward: guides/feedforward.md
      - Real-time filters and C code: guides/realtime-and-c.md
      - Batch runs: guides/batch-runs.md
  - Reference:
      - Problem files (YAML): reference/yaml.md
      - Command line: reference/cli.md
  - Contributing: contributing.md
  # Filled in by docs/_hooks.py from the package and the notebooks folder.
  - API reference: []
  - Notebooks: []
