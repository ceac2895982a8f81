# The documentation site over docs/ (docs/install.md, The documentation site):
#   pip install ".[docs]" && mkdocs build --strict      # into site/
# tests/repo/test_docs.py builds it with warnings as errors. The CLI reference and the
# environment cards are generated at build time (scripts/mkdocs_hooks.py); the API
# reference comes from the docstrings (mkdocstrings).
site_name: hopper_env
site_description: A Gymnasium environment of a planar pneumatic one-legged hopper (Harbick & Sukhatme, ICRA 2002)
# No repo_url: the project has no published repository address, so the header links to
# none, and links to files outside docs/ (README.md, results/, sources) name the file's
# path instead of linking to it (the hooks; a repo_url here would make them links).
docs_dir: docs
site_dir: site
# The hook script lives outside docs/ so that it is not published as a page's file.
hooks:
  - scripts/mkdocs_hooks.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [python]
          options:
            # The docstrings are Markdown (tables, ## sections), not Google or NumPy style.
            docstring_style: null
            show_root_heading: true
            show_source: false
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
validation:
  nav:
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: README.md
  - Install: install.md
  - Design:
      - Model: model.md
      - Model (3-D): model3d.md
      - Integrator: integrator.md
      - Environment: environment.md
      - Environment (3-D): environment3d.md
      - Baselines: baselines.md
      - Harness: harness.md
      - CI scoring: ci.md
      - Performance: performance.md
  - Environments:
      - PneumaticHopper-v0: envs/pneumatic-hopper-v0.md
      - PneumaticHopper-v1: envs/pneumatic-hopper-v1.md
      - PneumaticHopper3D-v1: envs/pneumatic-hopper3d-v1.md
  - Command line: cli.md
  - API reference:
      - hopper_env.env: api/env.md
      - hopper_env.vector: api/vector.md
      - hopper_env.baselines: api/baselines.md
      - hopper_env.bench.harness: api/harness.md
