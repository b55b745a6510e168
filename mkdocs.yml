site_name: wectune
site_description: Tune a wave energy converter's PTO to the estimated wave frequency, and compare frequency estimators on real buoy records.
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
exclude_docs: |
  _hooks/
  figures/*.py
hooks:
  - docs/_hooks/reference.py
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_if_no_docstring: false
nav:
  - Home: index.md
  - User guide: user-guide.md
  - Physics: physics.md
  - Architecture: architecture.md
  - Sweeps on a cluster: sweeps.md
  - Reference:
      - Configuration: reference/configuration.md
      - Estimators and controllers: reference/estimators.md
      - Command line: reference/cli.md
  - API reference:        # filled by docs/_hooks/reference.py: one page per subpackage
      - api/index.md
