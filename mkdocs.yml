site_name: flexnet
site_description: Dynamics of precision flexure mechanisms — modes, transfer-function zeros and CNMP analysis from YAML
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - toc.follow
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
  - admonition
  - attr_list
  - def_list
exclude_docs: |
  hooks.py
  griffe_roles.py
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
            extensions:
              - docs/griffe_roles.py:RstRoles
            filters: ["!^_"]
            members_order: source
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            show_if_no_docstring: false
            heading_level: 2
            separate_signature: true
            show_signature_annotations: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorial: tutorial.md
  - "Tutorial: from measurement to design": measurement-to-design.md
  - "Sizing: stresses, range, stiffness, buckling": statics.md
  - Theory:
      - Model and analysis: theory.md
      - Symbolic model: theory-symbolic.md
      - "CNMP zeros: cause, veering, control": cnmp-physics.md
  - Results:
      - Comparison with the paper: paper-comparison.md
      - Validation against beam FE: validation-fe.md
      - Beyond the paper: beyond-the-paper.md
      - Performance: performance.md
  - Reference:
      - Mechanism file: yaml-reference.md
      - Architecture: architecture.md
      - Python API:
          - api/index.md
          - api/format.md
          - api/model.md
          - api/analysis.md
          - api/studies.md
          - api/checks.md
          - api/paper.md
          - api/viz.md
          - api/cli.md
