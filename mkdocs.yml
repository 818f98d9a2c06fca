# The documentation site: `pip install -e ".[docs]"`, then `mkdocs build --strict` (or
# `mkdocs serve`). The build is offline: the scenario list and the solver tables are generated
# from the code at build time (docs/hooks/generate.py), the full API page from the docstrings
# (mkdocstrings). docs/reference/ is committed Markdown, written by docs/generate_reference.py.
site_name: coopik
site_description: On-line joint trajectories for two cooperating robot arms.
site_dir: build/site  # /build/ is git-ignored
docs_dir: docs
exclude_docs: |
  hooks/
  generate_reference.py

nav:
  - Home and quick start: index.md
  - The method: method.md
  - Conventions: conventions.md
  - Scenario files: scenarios.md
  - Hard constraints: constraints.md
  - Solvers: solvers.md
  - The compiled step: fast.md
  - Physics check (MuJoCo): physics.md
  - Driving two arms: drive.md
  - Franka arms and franky-sim: franka.md
  - Sweeps: sweeps.md
  - Robots: robots.md
  - Outputs and exit codes: outputs.md
  - Benchmarks: benchmarks.md
  - Architecture: architecture.md
  - Reference:
      - Scenario files: reference/scenario.md
      - Command line: reference/cli.md
      - Python API: reference/api.md
      - Python API, full docstrings: api.md

theme:
  name: material
  font: false  # no web fonts: the built site works offline (math included, see below)
  features:
    - content.code.copy
    - navigation.sections
    - toc.follow

hooks:
  - docs/hooks/generate.py

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            docstring_options:
              # The direct solvers document two parameters in one entry ("penalty, eps: ..."),
              # which griffe's Google parser reports as an unknown parameter. The options apply
              # to the whole package (griffe parses it once).
              warn_unknown_params: false
              warn_missing_types: false
            docstring_section_style: list
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            filters: ["!^_"]
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences

# KaTeX renders the arithmatex spans in the browser, from files vendored under
# docs/javascripts/katex/ (npm katex@0.19.1: the minified script, auto-render, the stylesheet
# and the woff2 fonts; see SOURCE.txt there), so the built site shows the equations offline.
extra_css:
  - javascripts/katex/katex.min.css
extra_javascript:
  - javascripts/katex/katex.min.js
  - javascripts/katex/auto-render.min.js
  - javascripts/katex-init.js
