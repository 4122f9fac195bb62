site_name: flexnet
site_description: Dynamics of precision flexure mechanisms — modes, transfer-function zeros and CNMP analysis from YAML
docs_dir: docs
site_dir: site
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
# Plain Markdown with extensions that ship with Python-Markdown (no network, no plugins).
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
  - admonition
  - attr_list
  - def_list
exclude_docs: |
  gen_reference.py
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorial: tutorial.md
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
      - Python API: api.md
